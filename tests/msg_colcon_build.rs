//! `msg/` is a ROS 2 interface package that `colcon build` accepts, as a user builds it
//! (docs/ros.md, "Build the messages"): colcon from PyPI (`scripts/setup-peer.sh` installs it
//! into `.peer/venv`) against the Jazzy wheels, in a fresh workspace with `msg/` linked into
//! `src/`. The generated Python package is then imported through colcon's own
//! `install/setup.bash`, and every message and service has exactly the fields of its `.msg` /
//! `.srv` file, in order.

mod common;

use std::path::Path;
use std::process::Command;

/// Field names of a `.msg` file (or one part of a `.srv`), in order: not comments, not
/// constants (`TYPE NAME=VALUE`).
fn fields(text: &str) -> Vec<String> {
    text.lines()
        .map(|l| l.split('#').next().unwrap_or_default().trim())
        .filter(|l| !l.is_empty() && !l.contains('='))
        .filter_map(|l| l.split_whitespace().nth(1).map(str::to_string))
        .collect()
}

#[test]
fn colcon_builds_the_interface_package_and_python_sees_every_field() {
    let root = common::root();
    let venv = root.join(".peer/venv");
    if !venv.join("bin/colcon").exists() {
        let why = format!(
            "{} missing: run scripts/setup-peer.sh",
            venv.join("bin/colcon").display()
        );
        if std::env::var("CI").as_deref() == Ok("true") {
            panic!("colcon build test cannot run under CI=true: {why}");
        }
        common::loud(&format!("SKIPPED colcon build test: {why}"));
        return;
    }
    // a fresh workspace, as in docs/ros.md: src/hopf_wheelset_msgs -> msg/
    let ws = root.join(format!("target/colcon-ws-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&ws);
    std::fs::create_dir_all(ws.join("src")).unwrap();
    std::os::unix::fs::symlink(root.join("msg"), ws.join("src/hopf_wheelset_msgs")).unwrap();
    let path = format!(
        "{}:{}",
        venv.join("bin").display(),
        std::env::var("PATH").unwrap_or_default()
    );
    // only the Jazzy wheels underneath (not .peer/install, where setup-peer.sh built msg/ too)
    let out = Command::new(venv.join("bin/colcon"))
        .args([
            "build",
            "--packages-select",
            "hopf_wheelset_msgs",
            "--event-handlers",
            "console_direct-",
        ])
        .current_dir(&ws)
        .env("PATH", &path)
        .env("AMENT_PREFIX_PATH", &venv)
        .env("CMAKE_PREFIX_PATH", &venv)
        .env_remove("PYTHONPATH")
        .env_remove("COLCON_PREFIX_PATH")
        .output()
        .unwrap();
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "colcon build failed:\n{log}");
    assert!(log.contains("1 package finished"), "{log}");
    let share = ws.join("install/hopf_wheelset_msgs/share/hopf_wheelset_msgs");
    // every interface, from the source package
    let mut want: Vec<(String, Vec<String>)> = Vec::new();
    for sub in ["msg", "srv"] {
        let mut files: Vec<_> = std::fs::read_dir(root.join("msg").join(sub))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        for f in files {
            let name = f.file_stem().unwrap().to_string_lossy().to_string();
            let text = std::fs::read_to_string(&f).unwrap();
            assert!(
                share.join(sub).join(format!("{name}.idl")).exists(),
                "colcon installed no {sub}/{name}.idl"
            );
            if sub == "msg" {
                want.push((format!("msg.{name}"), fields(&text)));
            } else {
                let (req, res) = text.split_once("\n---").expect("a .srv has ---");
                want.push((format!("srv.{name}.Request"), fields(req)));
                want.push((format!("srv.{name}.Response"), fields(res)));
            }
        }
    }
    // import through colcon's setup.bash (what `source install/setup.bash` gives a user)
    let script = r#"
import importlib, json, sys
import hopf_wheelset_msgs
out = {'_file': hopf_wheelset_msgs.__file__}
for spec in sys.argv[1:]:
    kind, rest = spec.split('.', 1)
    mod = importlib.import_module('hopf_wheelset_msgs.' + kind)
    obj = mod
    for part in rest.split('.'):
        obj = getattr(obj, part)
    out[spec] = list(obj.get_fields_and_field_types().keys())
print(json.dumps(out))
"#;
    let specs: Vec<&str> = want.iter().map(|(s, _)| s.as_str()).collect();
    let out = Command::new("bash")
        .arg("-c")
        .arg(format!(
            ". install/setup.bash && exec python -c \"$0\" {}",
            specs.join(" ")
        ))
        .arg(script)
        .current_dir(&ws)
        .env("PATH", &path)
        .env("AMENT_PREFIX_PATH", &venv)
        .env_remove("PYTHONPATH")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "import after `. install/setup.bash` failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // the package colcon just built, not the one setup-peer.sh built
    let file = got["_file"].as_str().unwrap_or_default();
    assert!(
        Path::new(file).starts_with(ws.join("install")),
        "imported from {file}"
    );
    for (spec, names) in &want {
        let have: Vec<String> = got[spec]
            .as_array()
            .unwrap_or_else(|| panic!("{spec} not importable"))
            .iter()
            .map(|v| v.as_str().unwrap().to_string())
            .collect();
        assert_eq!(
            &have, names,
            "{spec}: fields in Python vs the interface file"
        );
    }
    // the RIHS01 type hashes the node announces equal those rosidl computed for this build
    let checked = check_type_hashes(&share);
    assert!(checked >= 12, "only {checked} type hashes checked");
    std::fs::remove_dir_all(&ws).unwrap();
}

/// Compares every `type_hashes` entry of the `*.json` files rosidl wrote under `share` (msg/ and
/// srv/: the package's own types and the types they reference) with
/// `hopf_wheelset::ros::type_hash::rihs01`; returns how many distinct types were compared.
fn check_type_hashes(share: &Path) -> usize {
    let mut seen = std::collections::BTreeMap::new();
    for sub in ["msg", "srv"] {
        let dir = share.join(sub);
        let Ok(rd) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in rd {
            let path = e.unwrap().path();
            if path.extension().and_then(|x| x.to_str()) != Some("json") {
                continue;
            }
            let json: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
            for h in json["type_hashes"].as_array().unwrap() {
                let name = h["type_name"].as_str().unwrap().to_string();
                let want = h["hash_string"].as_str().unwrap().to_string();
                let got = hopf_wheelset::ros::type_hash::rihs01(&name)
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
                assert_eq!(got, want, "{name} (from {})", path.display());
                seen.insert(name, want);
            }
        }
    }
    for t in [
        "HopfPoint",
        "Branch",
        "ContinuedBranch",
        "TimeSeries",
        "BranchPoint",
    ] {
        assert!(
            seen.contains_key(&format!("hopf_wheelset_msgs/msg/{t}")),
            "no hash of {t} in {}",
            share.display()
        );
    }
    assert!(seen.contains_key("hopf_wheelset_msgs/srv/GetOrbit"));
    seen.len()
}

#[test]
fn type_hashes_equal_rosidls_for_the_peer_build_of_msg() {
    // the same rosidl generators, run by scripts/setup-peer.sh with plain CMake (seconds, where
    // the colcon test above takes minutes)
    let share = common::root().join(".peer/install/share/hopf_wheelset_msgs");
    if !share.exists() {
        let why = format!("{} missing: run scripts/setup-peer.sh", share.display());
        if std::env::var("CI").as_deref() == Ok("true") {
            panic!("{why}");
        }
        common::loud(&format!("SKIPPED type hashes: {why}"));
        return;
    }
    let n = check_type_hashes(&share);
    assert!(n >= 12, "only {n} type hashes checked");
}

#[test]
fn standard_type_hashes_are_jazzys() {
    let venv = common::root().join(".peer/venv");
    if !venv.join("share/rcl_interfaces").exists() {
        let why = "the Jazzy wheels (.peer/venv) are missing: run scripts/setup-peer.sh";
        if std::env::var("CI").as_deref() == Ok("true") {
            panic!("{why}");
        }
        common::loud(&format!("SKIPPED standard type hashes: {why}"));
        return;
    }
    for (name, hash) in hopf_wheelset::ros::type_hash::STANDARD {
        let (pkg, rest) = name.split_once('/').unwrap();
        let path = venv.join("share").join(pkg).join(format!("{rest}.json"));
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
        )
        .unwrap();
        assert_eq!(json["type_hashes"][0]["type_name"].as_str(), Some(*name));
        assert_eq!(
            json["type_hashes"][0]["hash_string"].as_str(),
            Some(*hash),
            "{name}"
        );
    }
}
