//! `msg/` and `src/ros/messages.rs` must agree field for field: CDR is positional, so a field
//! renamed, retyped, added or moved on one side only breaks every subscriber silently. This test
//! parses every `.msg`/`.srv` of the interface package and checks each against the serde layout
//! of its Rust struct, recorded by serialising an example value with a serializer that notes
//! names and types instead of bytes.
#![cfg(feature = "ros")]

use hopf_wheelset::ros::messages::{self as m};
use hopf_wheelset::ros::monitor_msgs as mm;
use serde::ser::{self, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

// ---------------------------------------------------------------- the Rust side: a layout recorder

#[derive(Debug, Clone, PartialEq)]
enum Ty {
    Prim(&'static str),
    Struct(String, Vec<(String, Ty)>),
    Seq(Box<Ty>),
    Array(usize, Box<Ty>),
}

impl Ty {
    /// The type as a `.msg` file writes it (package prefix of this package dropped).
    fn msg_name(&self) -> String {
        match self {
            Ty::Prim(p) => p.to_string(),
            Ty::Struct(n, _) => n.clone(),
            Ty::Seq(t) => format!("{}[]", t.msg_name()),
            Ty::Array(n, t) => format!("{}[{n}]", t.msg_name()),
        }
    }
}

#[derive(Debug)]
struct Err(String);
impl fmt::Display for Err {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for Err {}
impl ser::Error for Err {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Err(msg.to_string())
    }
}

struct Rec;
struct Elems(Vec<Ty>, bool);
struct Fields(String, Vec<(String, Ty)>);

fn unsupported<T>(what: &str) -> Result<T, Err> {
    Result::Err(Err(format!("{what} has no ROS 2 message equivalent")))
}

fn element_type(elems: &[Ty]) -> Result<Ty, Err> {
    let first = elems
        .first()
        .ok_or_else(|| Err("the example needs at least one element in every sequence".into()))?;
    if elems.iter().any(|e| e != first) {
        return Result::Err(Err("a sequence with elements of different layouts".into()));
    }
    Ok(first.clone())
}

impl ser::Serializer for Rec {
    type Ok = Ty;
    type Error = Err;
    type SerializeSeq = Elems;
    type SerializeTuple = Elems;
    type SerializeTupleStruct = ser::Impossible<Ty, Err>;
    type SerializeTupleVariant = ser::Impossible<Ty, Err>;
    type SerializeMap = ser::Impossible<Ty, Err>;
    type SerializeStruct = Fields;
    type SerializeStructVariant = ser::Impossible<Ty, Err>;
    fn serialize_bool(self, _: bool) -> Result<Ty, Err> {
        Ok(Ty::Prim("bool"))
    }
    fn serialize_i8(self, _: i8) -> Result<Ty, Err> {
        Ok(Ty::Prim("int8"))
    }
    fn serialize_i16(self, _: i16) -> Result<Ty, Err> {
        Ok(Ty::Prim("int16"))
    }
    fn serialize_i32(self, _: i32) -> Result<Ty, Err> {
        Ok(Ty::Prim("int32"))
    }
    fn serialize_i64(self, _: i64) -> Result<Ty, Err> {
        Ok(Ty::Prim("int64"))
    }
    fn serialize_u8(self, _: u8) -> Result<Ty, Err> {
        Ok(Ty::Prim("uint8"))
    }
    fn serialize_u16(self, _: u16) -> Result<Ty, Err> {
        Ok(Ty::Prim("uint16"))
    }
    fn serialize_u32(self, _: u32) -> Result<Ty, Err> {
        Ok(Ty::Prim("uint32"))
    }
    fn serialize_u64(self, _: u64) -> Result<Ty, Err> {
        Ok(Ty::Prim("uint64"))
    }
    fn serialize_f32(self, _: f32) -> Result<Ty, Err> {
        Ok(Ty::Prim("float32"))
    }
    fn serialize_f64(self, _: f64) -> Result<Ty, Err> {
        Ok(Ty::Prim("float64"))
    }
    fn serialize_char(self, _: char) -> Result<Ty, Err> {
        unsupported("char")
    }
    fn serialize_str(self, _: &str) -> Result<Ty, Err> {
        Ok(Ty::Prim("string"))
    }
    fn serialize_bytes(self, _: &[u8]) -> Result<Ty, Err> {
        unsupported("bytes")
    }
    fn serialize_none(self) -> Result<Ty, Err> {
        unsupported("Option")
    }
    fn serialize_some<T: ?Sized + Serialize>(self, _: &T) -> Result<Ty, Err> {
        unsupported("Option")
    }
    fn serialize_unit(self) -> Result<Ty, Err> {
        unsupported("()")
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<Ty, Err> {
        unsupported("a unit struct")
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> Result<Ty, Err> {
        unsupported("an enum")
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<Ty, Err> {
        v.serialize(Rec)
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> Result<Ty, Err> {
        unsupported("an enum")
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Elems, Err> {
        Ok(Elems(Vec::new(), false))
    }
    fn serialize_tuple(self, _: usize) -> Result<Elems, Err> {
        Ok(Elems(Vec::new(), true))
    }
    fn serialize_tuple_struct(
        self,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleStruct, Err> {
        unsupported("a tuple struct")
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, Err> {
        unsupported("an enum")
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, Err> {
        unsupported("a map")
    }
    fn serialize_struct(self, name: &'static str, _: usize) -> Result<Fields, Err> {
        Ok(Fields(name.to_string(), Vec::new()))
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, Err> {
        unsupported("an enum")
    }
}

impl ser::SerializeSeq for Elems {
    type Ok = Ty;
    type Error = Err;
    fn serialize_element<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), Err> {
        self.0.push(v.serialize(Rec)?);
        Ok(())
    }
    fn end(self) -> Result<Ty, Err> {
        Ok(Ty::Seq(Box::new(element_type(&self.0)?)))
    }
}

impl ser::SerializeTuple for Elems {
    type Ok = Ty;
    type Error = Err;
    fn serialize_element<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), Err> {
        self.0.push(v.serialize(Rec)?);
        Ok(())
    }
    fn end(self) -> Result<Ty, Err> {
        assert!(self.1);
        Ok(Ty::Array(self.0.len(), Box::new(element_type(&self.0)?)))
    }
}

impl ser::SerializeStruct for Fields {
    type Ok = Ty;
    type Error = Err;
    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        v: &T,
    ) -> Result<(), Err> {
        self.1.push((key.to_string(), v.serialize(Rec)?));
        Ok(())
    }
    fn end(self) -> Result<Ty, Err> {
        Ok(Ty::Struct(self.0, self.1))
    }
}

fn layout<T: Serialize>(v: &T) -> Ty {
    v.serialize(Rec).expect("layout")
}

// ---------------------------------------------------------------- the .msg side

const PKG: &str = "hopf_wheelset_msgs";

#[derive(Debug, Default)]
struct MsgDef {
    fields: Vec<(String, String)>,
    constants: Vec<(String, String, String)>,
}

/// Parses a `.msg` (or one half of a `.srv`): `TYPE NAME [DEFAULT]` fields and
/// `TYPE NAME = VALUE` constants, `#` comments.
fn parse_msg(text: &str) -> MsgDef {
    let mut d = MsgDef::default();
    for line in text.lines() {
        let line = line.split('#').next().unwrap().trim();
        if line.is_empty() {
            continue;
        }
        if let Some((lhs, value)) = line.split_once('=') {
            let mut it = lhs.split_whitespace();
            let (ty, name) = (it.next().unwrap(), it.next().unwrap());
            d.constants
                .push((ty.into(), name.into(), value.trim().to_string()));
            continue;
        }
        let mut it = line.split_whitespace();
        let ty = it.next().unwrap();
        let name = it
            .next()
            .unwrap_or_else(|| panic!("no field name in `{line}`"));
        let ty = ty.strip_prefix(&format!("{PKG}/")).unwrap_or(ty);
        d.fields.push((ty.to_string(), name.to_string()));
    }
    d
}

fn msg_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("msg")
}

/// Every message and service half of the package, by ROS type name (`HopfPoint`,
/// `GetOrbit_Request`, …).
fn definitions() -> BTreeMap<String, MsgDef> {
    let mut out = BTreeMap::new();
    for sub in ["msg", "srv"] {
        for e in std::fs::read_dir(msg_dir().join(sub)).unwrap() {
            let path = e.unwrap().path();
            let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
            let text = std::fs::read_to_string(&path).unwrap();
            match path.extension().and_then(|x| x.to_str()) {
                Some("msg") => {
                    out.insert(stem, parse_msg(&text));
                }
                Some("srv") => {
                    let (rq, rs) = text
                        .split_once("\n---")
                        .unwrap_or_else(|| panic!("{} has no ---", path.display()));
                    out.insert(format!("{stem}_Request"), parse_msg(rq));
                    out.insert(format!("{stem}_Response"), parse_msg(rs));
                }
                _ => {}
            }
        }
    }
    out
}

/// Layouts of the ROS types this package uses from elsewhere.
fn foreign(name: &str) -> Option<Vec<(&'static str, &'static str)>> {
    match name {
        "std_msgs/Header" => Some(vec![
            ("builtin_interfaces/Time", "stamp"),
            ("string", "frame_id"),
        ]),
        "builtin_interfaces/Time" => Some(vec![("int32", "sec"), ("uint32", "nanosec")]),
        _ => None,
    }
}

/// Checks `ty` (a recorded struct) against its definition, then every nested struct against its
/// own; returns the names checked.
fn check(ty: &Ty, defs: &BTreeMap<String, MsgDef>, checked: &mut Vec<String>) {
    let Ty::Struct(name, fields) = ty else {
        panic!("not a struct: {ty:?}")
    };
    let expected: Vec<(String, String)> = if let Some(f) = foreign(name) {
        f.iter()
            .map(|(t, n)| (t.to_string(), n.to_string()))
            .collect()
    } else {
        defs.get(name)
            .unwrap_or_else(|| panic!("Rust struct renamed `{name}` has no msg/ file"))
            .fields
            .clone()
    };
    let got: Vec<(String, String)> = fields
        .iter()
        .map(|(n, t)| (t.msg_name(), n.clone()))
        .collect();
    assert_eq!(
        got, expected,
        "`{name}`: Rust fields (type, name) in order vs the .msg"
    );
    checked.push(name.clone());
    for (_, t) in fields {
        let mut t = t;
        while let Ty::Seq(inner) | Ty::Array(_, inner) = t {
            t = inner;
        }
        if let Ty::Struct(..) = t {
            check(t, defs, checked);
        }
    }
}

fn examples() -> Vec<Ty> {
    let mut hopf = m::HopfPoint::default();
    hopf.parameter_names.push(String::new());
    hopf.parameter_values.push(0.0);
    let mut branch = m::Branch {
        hopf: hopf.clone(),
        ..Default::default()
    };
    branch.points.push(m::BranchPoint::default());
    let ts = m::TimeSeries {
        samples: vec![m::Sample::default()],
        ..Default::default()
    };
    let orbit = m::Orbit {
        samples: vec![m::Sample::default()],
        ..Default::default()
    };
    let mut resp = m::GetOrbitResponse::failure(0, "");
    resp.orbits.push(orbit.clone());
    let continued = m::ContinuedBranch {
        hopf: hopf.clone(),
        points: vec![m::ContinuationPoint::default()],
        special_points: vec![m::SpecialPoint::default()],
        ..Default::default()
    };
    let critical = mm::CriticalSpeeds {
        special_points: vec![mm::LocatedPoint::default()],
        ..Default::default()
    };
    vec![
        layout(&critical),
        layout(&mm::LocatedPoint::default()),
        layout(&mm::HuntingState::default()),
        layout(&continued),
        layout(&m::ContinuationPoint::default()),
        layout(&m::SpecialPoint::default()),
        layout(&hopf),
        layout(&m::BranchPoint::default()),
        layout(&branch),
        layout(&ts),
        layout(&m::Sample::default()),
        layout(&m::Complex::default()),
        layout(&orbit),
        layout(&m::GetOrbitRequest::default()),
        layout(&resp),
    ]
}

#[test]
fn rust_messages_match_the_msg_files_field_for_field() {
    let defs = definitions();
    let mut checked = Vec::new();
    for ty in examples() {
        check(&ty, &defs, &mut checked);
    }
    for name in defs.keys() {
        assert!(
            checked.contains(name),
            "msg/ defines `{name}` but no Rust struct mirrors it"
        );
    }
}

#[test]
fn the_recorder_sees_a_moved_or_retyped_field() {
    // guard against a recorder that would accept anything
    #[derive(serde::Serialize)]
    #[serde(rename = "Complex")]
    struct Swapped {
        im: f64,
        re: f64,
    }
    #[derive(serde::Serialize)]
    #[serde(rename = "Complex")]
    struct Retyped {
        re: f32,
        im: f64,
    }
    let defs = definitions();
    for ty in [
        layout(&Swapped { im: 0.0, re: 0.0 }),
        layout(&Retyped { re: 0.0, im: 0.0 }),
    ] {
        let r = std::panic::catch_unwind(|| check(&ty, &defs, &mut Vec::new()));
        assert!(r.is_err(), "{ty:?} should not match Complex.msg");
    }
}

#[test]
fn the_interface_package_lists_every_file_it_has() {
    let cmake = std::fs::read_to_string(msg_dir().join("CMakeLists.txt")).unwrap();
    for sub in ["msg", "srv"] {
        for e in std::fs::read_dir(msg_dir().join(sub)).unwrap() {
            let f = e.unwrap().file_name().into_string().unwrap();
            assert!(
                cmake.contains(&format!("\"{sub}/{f}\"")),
                "{sub}/{f} is not in rosidl_generate_interfaces"
            );
        }
    }
    let xml = std::fs::read_to_string(msg_dir().join("package.xml")).unwrap();
    assert!(xml.contains(&format!("<name>{}</name>", m::PACKAGE)));
}
