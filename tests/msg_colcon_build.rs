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
    std::fs::remove_dir_all(&ws).unwrap();
}
