//! Property tests: no parameter file, command-line value or parameter set makes the parsing,
//! the validation or the Hopf analysis panic; whatever is accepted is analysed consistently.

use hopf_wheelset::config::{Config, PARAMS};
use hopf_wheelset::hopf::analyse;
use hopf_wheelset::params_file::{apply, parse_ros_params, ParamValue};
use proptest::prelude::*;

fn scalar() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:?}")),
        any::<i64>().prop_map(|v| v.to_string()),
        Just(".nan".to_string()),
        Just("-.inf".to_string()),
        Just("true".to_string()),
        Just("~".to_string()),
        "[a-z ]{0,8}",
        Just("[1, 2]".to_string()),
        Just("{a: 1}".to_string()),
    ]
}

fn name() -> impl Strategy<Value = String> {
    prop_oneof![
        proptest::sample::select(
            PARAMS
                .iter()
                .map(|p| p.name.to_string())
                .collect::<Vec<_>>()
        ),
        "[a-z_]{1,12}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn anchors_and_aliases_are_expanded_within_the_bound_or_refused_fast(
        levels in 1usize..30,
        fanout in 1usize..12,
        nested in 0usize..80,
    ) {
        // level i lists `fanout` aliases of level i-1: fanout^levels nodes once expanded
        let mut text = String::from("/**:\n  ros__parameters:\n    l0: &l0 [x]\n");
        for i in 1..levels {
            let items = vec![format!("*l{}", i - 1); fanout].join(", ");
            text += &format!("    l{i}: &l{i} [{items}]\n");
        }
        text += &format!("    deep: {}{}\n", "[".repeat(nested), "]".repeat(nested));
        let t = std::time::Instant::now();
        let r = parse_ros_params(&text, "/", "hopf_wheelset");
        prop_assert!(t.elapsed() < std::time::Duration::from_secs(1), "{:?}", t.elapsed());
        let expanded = (0..levels as u32).map(|i| (fanout as f64).powi(i as i32)).sum::<f64>();
        if expanded > 2.0 * hopf_wheelset::params_file::MAX_NODES as f64 || nested > 64 {
            prop_assert!(r.is_err());
        }
    }

    #[test]
    fn arbitrary_text_never_panics_the_parser(text in "\\PC{0,200}") {
        let _ = parse_ros_params(&text, "/", "hopf_wheelset");
        let _ = ParamValue::parse_scalar(&text);
    }

    #[test]
    fn ros_shaped_yaml_is_parsed_applied_and_validated_without_panic(
        key in prop_oneof![Just("hopf_wheelset".to_string()), Just("/**".to_string()), "[a-z/]{1,10}"],
        entries in proptest::collection::vec((name(), scalar()), 0..8),
        nested in any::<bool>(),
    ) {
        let mut text = format!("{key}:\n  ros__parameters:\n");
        for (n, v) in &entries {
            if nested {
                text += &format!("    group:\n      {n}: {v}\n");
            } else {
                text += &format!("    {n}: {v}\n");
            }
        }
        if let Ok(vals) = parse_ros_params(&text, "/", "hopf_wheelset") {
            let mut c = Config::default();
            for (n, v) in &vals {
                let before = c;
                if apply(&mut c, n, v).is_err() {
                    // compared as text: NaN != NaN under PartialEq
                    prop_assert_eq!(format!("{before:?}"), format!("{c:?}"), "a refused value changed the configuration");
                }
            }
            let _ = c.validate();
        }
    }

    #[test]
    fn any_parameter_values_are_refused_or_analysed_consistently(
        idx in proptest::collection::vec(0usize..13, 1..4),
        vals in proptest::collection::vec(
            prop_oneof![any::<f64>(), -1e6f64..1e6, 0.0f64..10.0, Just(0.0), Just(f64::NAN)],
            4,
        ),
    ) {
        let mut c = Config::default();
        for (i, v) in idx.iter().zip(&vals) {
            c.set(PARAMS[*i].name, *v).unwrap();
        }
        match c.validate() {
            Err(e) => {
                prop_assert!(!e.parameter.is_empty() && !e.rule.to_string().is_empty());
                prop_assert!(analyse(&c.wheelset).is_err());
            }
            Ok(()) => {
                if let Ok(h) = analyse(&c.wheelset) {
                    prop_assert!(h.beta > 0.0 && h.gamma0 > 0.0 && h.critical_speed > 0.0);
                    let a0 = c.wheelset.linear_matrix(h.gamma0).map(|x| num_complex::Complex64::new(x, 0.0));
                    let r = a0 * h.c - h.c * num_complex::Complex64::new(0.0, h.beta);
                    prop_assert!(r.norm() <= 1e-8 * a0.norm() * h.c.norm(), "eigen-residual {}", r.norm());
                }
            }
        }
    }

    #[test]
    fn perturbed_paper_parameters_are_analysed_and_swept_without_panic(
        factors in proptest::collection::vec(-2.0f64..2.0, 8),
    ) {
        let mut c = Config::default();
        for (k, name) in ["a", "h1", "h3", "p1", "p3", "rho", "sigma", "k"].iter().enumerate() {
            let v = c.get(name).unwrap() * 10f64.powf(factors[k] / 2.0);
            c.set(name, if *name == "p3" { 100.0 * factors[k] } else { v }).unwrap();
        }
        c.branch.epsilon_points = 3;
        c.branch.epsilon_max = 0.3;
        if c.validate().is_ok() {
            match analyse(&c.wheelset) {
                Ok(h) => {
                    let a0 = c.wheelset.linear_matrix(h.gamma0).map(|x| num_complex::Complex64::new(x, 0.0));
                    let r = a0 * h.c - h.c * num_complex::Complex64::new(0.0, h.beta);
                    prop_assert!(r.norm() <= 1e-8 * a0.norm() * h.c.norm());
                    // a sweep either converges or says where it stopped; it never panics
                    let b = hopf_wheelset::weber::sweep(&c.wheelset, &h, &c.branch, ());
                    if let Ok(b) = b {
                        prop_assert!(b.points.iter().all(|p| p.converged));
                        prop_assert!(b.points.len() == 3 || b.stopped.is_some());
                    }
                }
                Err(e) => prop_assert!(!e.to_string().is_empty()),
            }
        }
    }
}
