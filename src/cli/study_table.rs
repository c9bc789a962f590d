//! A study's result table as Parquet (`results.parquet`), written deterministically: one row
//! group, rows in point order, no compression, no timestamps, the writer's fixed `created_by`
//! and the spec's hash as key-value metadata. The same rows of the same spec give the same
//! bytes, which is what makes `study merge` of shards equal a single run, byte for byte.
//!
//! Columns: `index` (INT64); one DOUBLE per varied parameter under its own name; `failure`
//! (why the point failed, else null); `linear_speed_m_s` and `linear_speed_error_m_s`;
//! `nonlinear_speed_m_s`, `nonlinear_speed_error_m_s`, `nonlinear_from`; `bistable_from_m_s`,
//! `bistable_to_m_s`; `regime_at_<V>_m_s` per operating speed; `fold_speed_m_s`,
//! `fold_speed_error_m_s`, `fold_lateral_amplitude_m`, `fold_lateral_amplitude_error_m`,
//! `fold_period_s`, `fold_period_error_s`; `branch_end`. Every result column is nullable (null
//! where the point failed or has no such value). Values carry the digits their error
//! estimates support, as `critical-speeds --json` gives them.

use crate::study::evaluate::{Results, Row};
use crate::study::Spec;
use parquet::basic::{ConvertedType, Repetition, Type as Physical};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use std::sync::Arc;

/// One column's data.
enum Data {
    Int(Vec<i64>),
    Real(Vec<f64>),
    OptReal(Vec<Option<f64>>),
    OptText(Vec<Option<String>>),
}

/// The column of `f` over the successful rows (null where a row failed or `f` gives none).
fn real(rows: &[Row], f: impl Fn(&Results) -> Option<f64>) -> Data {
    Data::OptReal(
        rows.iter()
            .map(|r| r.outcome.as_ref().ok().and_then(&f))
            .collect(),
    )
}

fn text(rows: &[Row], f: impl Fn(&Results) -> Option<String>) -> Data {
    Data::OptText(
        rows.iter()
            .map(|r| r.outcome.as_ref().ok().and_then(&f))
            .collect(),
    )
}

/// The columns of `rows` (sorted by index) for `spec`, in table order.
fn columns(spec: &Spec, rows: &[Row]) -> Vec<(String, Data)> {
    let mut c: Vec<(String, Data)> = vec![(
        "index".into(),
        Data::Int(rows.iter().map(|r| r.index as i64).collect()),
    )];
    for (k, name) in spec.names().iter().enumerate() {
        c.push((
            name.to_string(),
            Data::Real(rows.iter().map(|r| r.values[k]).collect()),
        ));
    }
    c.push((
        "failure".into(),
        Data::OptText(
            rows.iter()
                .map(|r| r.outcome.as_ref().err().cloned())
                .collect(),
        ),
    ));
    c.push((
        "linear_speed_m_s".into(),
        real(rows, |r| Some(r.linear.value)),
    ));
    c.push((
        "linear_speed_error_m_s".into(),
        real(rows, |r| Some(r.linear.error)),
    ));
    c.push(("nonlinear_speed_m_s".into(), real(rows, |r| r.nonlinear)));
    c.push((
        "nonlinear_speed_error_m_s".into(),
        real(rows, |r| r.nonlinear_error),
    ));
    c.push((
        "nonlinear_from".into(),
        text(rows, |r| Some(r.nonlinear_from.clone())),
    ));
    c.push((
        "bistable_from_m_s".into(),
        real(rows, |r| r.bistable_range.map(|b| b[0])),
    ));
    c.push((
        "bistable_to_m_s".into(),
        real(rows, |r| r.bistable_range.map(|b| b[1])),
    ));
    for (k, v) in spec.operating_speeds.iter().enumerate() {
        c.push((
            format!("regime_at_{v}_m_s"),
            text(rows, |r| r.regimes.get(k).cloned()),
        ));
    }
    type Pick = fn(&crate::study::evaluate::Fold) -> f64;
    let fold: [(&str, Pick); 6] = [
        ("fold_speed_m_s", |f| f.speed.value),
        ("fold_speed_error_m_s", |f| f.speed.error),
        ("fold_lateral_amplitude_m", |f| f.lateral_amplitude_m.value),
        ("fold_lateral_amplitude_error_m", |f| {
            f.lateral_amplitude_m.error
        }),
        ("fold_period_s", |f| f.period.value),
        ("fold_period_error_s", |f| f.period.error),
    ];
    for (name, pick) in fold {
        c.push((name.into(), real(rows, |r| r.fold.as_ref().map(pick))));
    }
    c.push(("branch_end".into(), text(rows, |r| Some(r.end.clone()))));
    c
}

fn field(name: &str, d: &Data) -> parquet::errors::Result<Type> {
    let (physical, rep) = match d {
        Data::Int(_) => (Physical::INT64, Repetition::REQUIRED),
        Data::Real(_) => (Physical::DOUBLE, Repetition::REQUIRED),
        Data::OptReal(_) => (Physical::DOUBLE, Repetition::OPTIONAL),
        Data::OptText(_) => (Physical::BYTE_ARRAY, Repetition::OPTIONAL),
    };
    let b = Type::primitive_type_builder(name, physical).with_repetition(rep);
    match d {
        Data::OptText(_) => b.with_converted_type(ConvertedType::UTF8).build(),
        _ => b.build(),
    }
}

/// Definition levels and the present values of a nullable column.
fn present<T: Clone>(v: &[Option<T>]) -> (Vec<i16>, Vec<T>) {
    let def = v.iter().map(|x| i16::from(x.is_some())).collect();
    (def, v.iter().flatten().cloned().collect())
}

/// The Parquet file of `rows` (sorted by index) for `spec` with hash `hash`, as bytes.
pub fn parquet_bytes(spec: &Spec, hash: &str, rows: &[Row]) -> Result<Vec<u8>, String> {
    write(spec, hash, rows).map_err(|e| format!("writing the Parquet table: {e}"))
}

fn write(spec: &Spec, hash: &str, rows: &[Row]) -> parquet::errors::Result<Vec<u8>> {
    let cols = columns(spec, rows);
    let fields = cols
        .iter()
        .map(|(n, d)| field(n, d).map(Arc::new))
        .collect::<parquet::errors::Result<Vec<_>>>()?;
    let schema = Arc::new(
        Type::group_type_builder("hopf_wheelset_study")
            .with_fields(fields)
            .build()?,
    );
    let props = WriterProperties::builder()
        .set_created_by(format!(
            "hopf-wheelset {} (parquet-rs)",
            env!("CARGO_PKG_VERSION")
        ))
        .set_key_value_metadata(Some(vec![KeyValue::new(
            "hopf_wheelset_study_spec_hash".to_string(),
            hash.to_string(),
        )]))
        .build();
    let mut buf = Vec::new();
    let mut w = SerializedFileWriter::new(&mut buf, schema, Arc::new(props))?;
    let mut rg = w.next_row_group()?;
    let mut it = cols.iter();
    while let Some(mut col) = rg.next_column()? {
        let (_, d) = it.next().expect("one column per field");
        match d {
            Data::Int(v) => {
                col.typed::<Int64Type>().write_batch(v, None, None)?;
            }
            Data::Real(v) => {
                col.typed::<DoubleType>().write_batch(v, None, None)?;
            }
            Data::OptReal(v) => {
                let (def, vals) = present(v);
                col.typed::<DoubleType>()
                    .write_batch(&vals, Some(&def), None)?;
            }
            Data::OptText(v) => {
                let (def, vals) = present(v);
                let vals: Vec<ByteArray> = vals
                    .into_iter()
                    .map(|s| ByteArray::from(s.into_bytes()))
                    .collect();
                col.typed::<ByteArrayType>()
                    .write_batch(&vals, Some(&def), None)?;
            }
        }
        col.close()?;
    }
    rg.close()?;
    w.close()?;
    Ok(buf)
}
