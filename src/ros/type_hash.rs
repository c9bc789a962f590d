//! RIHS01 type hashes of the node's interfaces, computed as rosidl computes them
//! (`rosidl_generator_type_description`, ROS 2 Jazzy), and the endpoint USER_DATA that announces
//! them the way rmw_fastrtps does (`typehash=RIHS01_<hex>;`).
//!
//! A type's hash is the SHA-256 of a canonical JSON text of its *full type description*: the
//! type's own fields (name; type id, capacity, string capacity, nested type name) followed by the
//! descriptions of every type it references, directly or not, sorted by name; default values
//! and constants are not part of it. For the interface package `msg/` the descriptions are built
//! here from the `.msg`/`.srv` files themselves (compiled in), so an edited file changes the
//! hash as rosidl's would; `tests/type_hash.rs` checks every hash against the JSON files rosidl
//! writes when colcon builds `msg/`. The few message types of other packages that ours use
//! (`std_msgs/Header`, `builtin_interfaces/Time`, `service_msgs/ServiceEventInfo`) are written
//! here as their Jazzy `.msg` text. The standard types the node also uses on the graph
//! (`/rosout`, `/parameter_events`, the parameter services, ...) are Jazzy's published hashes,
//! checked by the same test against the installed wheels' JSON files.

use std::collections::BTreeMap;
use std::fmt::Write as _;

/// One field of a type description (`type_description_interfaces/Field` without the default
/// value, which the hash leaves out).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    /// Field name.
    pub name: String,
    /// `FieldType.type_id` (e.g. 11 = double, 17 = string, 1 = nested type, +48 array, +96
    /// bounded sequence, +144 unbounded sequence).
    pub type_id: u8,
    /// Array size or sequence bound (0: none).
    pub capacity: u64,
    /// Bound of a bounded string (0: none).
    pub string_capacity: u64,
    /// `pkg/msg/Type` of a nested type, else empty.
    pub nested_type_name: String,
}

/// An individual type description: the type's name and its fields (not the referenced types).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TypeDescription {
    /// `pkg/msg/Type` (or `pkg/srv/Type`, `pkg/srv/Type_Request`, ...).
    pub type_name: String,
    /// The fields, in order.
    pub fields: Vec<Field>,
}

/// The interface package's files, compiled in.
const OWN: &[(&str, &str)] = &[
    ("BautinPoint", include_str!("../../msg/msg/BautinPoint.msg")),
    ("Branch", include_str!("../../msg/msg/Branch.msg")),
    ("BranchPoint", include_str!("../../msg/msg/BranchPoint.msg")),
    ("Chart", include_str!("../../msg/msg/Chart.msg")),
    ("ChartPoint", include_str!("../../msg/msg/ChartPoint.msg")),
    ("Complex", include_str!("../../msg/msg/Complex.msg")),
    (
        "ContinuationPoint",
        include_str!("../../msg/msg/ContinuationPoint.msg"),
    ),
    (
        "ContinuedBranch",
        include_str!("../../msg/msg/ContinuedBranch.msg"),
    ),
    (
        "FoldCurvePoint",
        include_str!("../../msg/msg/FoldCurvePoint.msg"),
    ),
    (
        "HopfCurvePoint",
        include_str!("../../msg/msg/HopfCurvePoint.msg"),
    ),
    ("HopfPoint", include_str!("../../msg/msg/HopfPoint.msg")),
    ("Orbit", include_str!("../../msg/msg/Orbit.msg")),
    (
        "ResultStatus",
        include_str!("../../msg/msg/ResultStatus.msg"),
    ),
    ("Sample", include_str!("../../msg/msg/Sample.msg")),
    (
        "SpecialPoint",
        include_str!("../../msg/msg/SpecialPoint.msg"),
    ),
    ("TimeSeries", include_str!("../../msg/msg/TimeSeries.msg")),
    (
        "CriticalSpeeds",
        include_str!("../../msg/msg/CriticalSpeeds.msg"),
    ),
    (
        "HuntingState",
        include_str!("../../msg/msg/HuntingState.msg"),
    ),
    (
        "LocatedPoint",
        include_str!("../../msg/msg/LocatedPoint.msg"),
    ),
];
const OWN_SRV: &[(&str, &str)] = &[("GetOrbit", include_str!("../../msg/srv/GetOrbit.srv"))];
const OWN_ACTION: &[(&str, &str)] = &[(
    "StabilityChart",
    include_str!("../../msg/action/StabilityChart.action"),
)];
const PACKAGE: &str = super::messages::PACKAGE;

/// Jazzy's `.msg` text of the other packages' types that ours reference.
const STD: &[(&str, &str)] = &[
    ("builtin_interfaces/msg/Time", "int32 sec\nuint32 nanosec\n"),
    (
        "std_msgs/msg/Header",
        "builtin_interfaces/Time stamp\nstring frame_id\n",
    ),
    ("unique_identifier_msgs/msg/UUID", "uint8[16] uuid\n"),
    (
        "service_msgs/msg/ServiceEventInfo",
        "uint8 REQUEST_SENT = 0\nuint8 REQUEST_RECEIVED = 1\nuint8 RESPONSE_SENT = 2\n\
         uint8 RESPONSE_RECEIVED = 3\nuint8 event_type\nbuiltin_interfaces/Time stamp\n\
         char[16] client_gid\nint64 sequence_number\n",
    ),
];

/// Jazzy's RIHS01 hashes of the standard types the node uses on the graph (as rosidl wrote them
/// into the `share/<pkg>/{msg,srv}/*.json` of the Jazzy packages; `tests/type_hash.rs` checks
/// each against the installed wheels).
pub const STANDARD: &[(&str, &str)] = &[
    (
        "std_msgs/msg/Float64",
        "RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a",
    ),
    (
        "nav_msgs/msg/Odometry",
        "RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0",
    ),
    (
        "diagnostic_msgs/msg/DiagnosticArray",
        "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e",
    ),
    (
        "rcl_interfaces/msg/Log",
        "RIHS01_e28ce254ca8abc06abf92773b74602cdbf116ed34fbaf294fb9f81da9f318eac",
    ),
    (
        "rcl_interfaces/msg/ParameterEvent",
        "RIHS01_043e627780fcad87a22d225bc2a037361dba713fca6a6b9f4b869a5aa0393204",
    ),
    (
        "rmw_dds_common/msg/ParticipantEntitiesInfo",
        "RIHS01_91a0593bacdcc50ea9bdcf849a938b128412cc1ea821245c663bcd26f83c295e",
    ),
    (
        "rosgraph_msgs/msg/Clock",
        "RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564",
    ),
    (
        "rcl_interfaces/srv/DescribeParameters",
        "RIHS01_845b484d71eb0673dae682f2e3ba3c4851a65a3dcfb97bddd82c5b57e91e4cff",
    ),
    (
        "rcl_interfaces/srv/GetParameterTypes",
        "RIHS01_da199c878688b3e530bdfe3ca8f74cb9fa0c303101e980a9e8f260e25e1c80ca",
    ),
    (
        "rcl_interfaces/srv/GetParameters",
        "RIHS01_bf9803d5c74cf989a5de3e0c2e99444599a627c7ff75f97b8c05b01003675cbc",
    ),
    (
        "rcl_interfaces/srv/ListParameters",
        "RIHS01_3e6062bfbb27bfb8730d4cef2558221f51a11646d78e7bb30a1e83afac3aad9d",
    ),
    (
        "rcl_interfaces/srv/SetParameters",
        "RIHS01_56eed9a67e169f9cb6c1f987bc88f868c14a8fc9f743a263bc734c154015d7e0",
    ),
    (
        "rcl_interfaces/srv/SetParametersAtomically",
        "RIHS01_0e192ef259c07fc3c07a13191d27002222e65e00ccec653ca05e856f79285fcd",
    ),
];

/// The ROS 2 `.msg` field type `ty` (`float64`, `string<=8`, `Complex[4]`, `std_msgs/Header`,
/// `Sample[]`, `Orbit[<=1]`) of package `pkg` as a [`Field`] named `name`.
fn field(name: &str, ty: &str, pkg: &str) -> Result<Field, String> {
    let (base, offset, capacity) = match ty.find('[') {
        None => (ty, 0u8, 0u64),
        Some(i) => {
            let inner = ty[i + 1..]
                .strip_suffix(']')
                .ok_or_else(|| format!("field `{name}`: bad array type `{ty}`"))?;
            let n = |s: &str| {
                s.parse::<u64>()
                    .map_err(|_| format!("field `{name}`: bad array size in `{ty}`"))
            };
            match inner {
                "" => (&ty[..i], 144, 0),
                s if s.starts_with("<=") => (&ty[..i], 96, n(&s[2..])?),
                s => (&ty[..i], 48, n(s)?),
            }
        }
    };
    let mut nested = String::new();
    let (id, string_capacity) = if let Some(bound) = base.strip_prefix("string<=") {
        (
            21,
            bound
                .parse()
                .map_err(|_| format!("bad string bound `{ty}`"))?,
        )
    } else if let Some(bound) = base.strip_prefix("wstring<=") {
        (
            22,
            bound
                .parse()
                .map_err(|_| format!("bad string bound `{ty}`"))?,
        )
    } else {
        let id = match base {
            "bool" => 15,
            "byte" => 16,
            // ROS 2 maps the .msg `char` to uint8
            "char" | "uint8" => 3,
            "int8" => 2,
            "int16" => 4,
            "uint16" => 5,
            "int32" => 6,
            "uint32" => 7,
            "int64" => 8,
            "uint64" => 9,
            "float32" => 10,
            "float64" => 11,
            "string" => 17,
            "wstring" => 18,
            _ => {
                nested = match base.split_once('/') {
                    Some((p, t)) => format!("{p}/msg/{t}"),
                    None => format!("{pkg}/msg/{base}"),
                };
                1
            }
        };
        (id, 0)
    };
    Ok(Field {
        name: name.to_string(),
        type_id: id + offset,
        capacity,
        string_capacity,
        nested_type_name: nested,
    })
}

/// The fields of a `.msg` text (or one part of a `.srv`) of package `pkg`: comments, blank
/// lines and constants (`TYPE NAME=VALUE`) left out, default values ignored.
pub fn parse_fields(text: &str, pkg: &str) -> Result<Vec<Field>, String> {
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or_default().trim();
        if line.is_empty() {
            continue;
        }
        let (ty, rest) = line
            .split_once(char::is_whitespace)
            .ok_or_else(|| format!("cannot read the field line `{line}`"))?;
        let rest = rest.trim_start();
        let end = rest
            .find(|c: char| c.is_whitespace() || c == '=')
            .unwrap_or(rest.len());
        let name = &rest[..end];
        // a constant: `uint8 NAME=1` or `uint8 NAME = 1` (a field's default: `int32 x 5`)
        if rest[end..].trim_start().starts_with('=') {
            continue;
        }
        out.push(field(name, ty, pkg)?);
    }
    Ok(out)
}

/// Every individual description the node's interfaces need: the interface package's types
/// (from the compiled-in files) and the few other types they reference, by name.
pub fn individual_descriptions() -> Result<BTreeMap<String, TypeDescription>, String> {
    let mut all = BTreeMap::new();
    let mut add = |type_name: String, fields: Vec<Field>| {
        all.insert(type_name.clone(), TypeDescription { type_name, fields });
    };
    for (name, text) in STD {
        let pkg = name.split('/').next().unwrap_or_default();
        add(name.to_string(), parse_fields(text, pkg)?);
    }
    for (name, text) in OWN {
        let fields = parse_fields(text, PACKAGE).map_err(|e| format!("msg/msg/{name}.msg: {e}"))?;
        add(format!("{PACKAGE}/msg/{name}"), fields);
    }
    for (name, text) in OWN_SRV {
        let (req, res) = text
            .split_once("\n---")
            .ok_or_else(|| format!("msg/srv/{name}.srv has no `---`"))?;
        let parse =
            |t: &str| parse_fields(t, PACKAGE).map_err(|e| format!("msg/srv/{name}.srv: {e}"));
        for d in service(&format!("{PACKAGE}/srv/{name}"), parse(req)?, parse(res)?) {
            add(d.type_name, d.fields);
        }
    }
    for (name, text) in OWN_ACTION {
        for d in action(name, text)? {
            add(d.type_name, d.fields);
        }
    }
    Ok(all)
}

/// A field of nested type `type_name` (`type_id` 1 plain, 97 `[<=1]`).
fn nested(field_name: &str, type_name: &str, type_id: u8, capacity: u64) -> Field {
    Field {
        name: field_name.to_string(),
        type_id,
        capacity,
        string_capacity: 0,
        nested_type_name: type_name.to_string(),
    }
}

/// The descriptions rosidl makes for a service `base` (`pkg/srv/Name`, or
/// `pkg/action/Name_SendGoal`): its request and response, the event message and the service type.
fn service(base: &str, req: Vec<Field>, res: Vec<Field>) -> Vec<TypeDescription> {
    let d = |type_name: String, fields| TypeDescription { type_name, fields };
    vec![
        d(format!("{base}_Request"), req),
        d(format!("{base}_Response"), res),
        d(
            format!("{base}_Event"),
            vec![
                nested("info", "service_msgs/msg/ServiceEventInfo", 1, 0),
                nested("request", &format!("{base}_Request"), 97, 1),
                nested("response", &format!("{base}_Response"), 97, 1),
            ],
        ),
        d(
            base.to_string(),
            vec![
                nested("request_message", &format!("{base}_Request"), 1, 0),
                nested("response_message", &format!("{base}_Response"), 1, 0),
                nested("event_message", &format!("{base}_Event"), 1, 0),
            ],
        ),
    ]
}

/// The descriptions rosidl makes for the action `name` (`.action` text `text`): goal, result
/// and feedback, the SendGoal and GetResult services, the feedback message and the action type
/// (`rosidl_generator_type_description.add_action`; the services' fields as
/// `rosidl_parser.definition.Action` defines them).
fn action(name: &str, text: &str) -> Result<Vec<TypeDescription>, String> {
    let parts: Vec<&str> = text.split("\n---").collect();
    let [goal, result, feedback] = parts[..] else {
        return Err(format!("msg/action/{name}.action: not three parts"));
    };
    let parse =
        |t: &str| parse_fields(t, PACKAGE).map_err(|e| format!("msg/action/{name}.action: {e}"));
    let base = format!("{PACKAGE}/action/{name}");
    let t = |suffix: &str| format!("{base}_{suffix}");
    let uuid = || nested("goal_id", "unique_identifier_msgs/msg/UUID", 1, 0);
    let d = |type_name: String, fields| TypeDescription { type_name, fields };
    let mut out = vec![
        d(t("Goal"), parse(goal)?),
        d(t("Result"), parse(result)?),
        d(t("Feedback"), parse(feedback)?),
        d(
            t("FeedbackMessage"),
            vec![uuid(), nested("feedback", &t("Feedback"), 1, 0)],
        ),
        d(
            base.clone(),
            vec![
                nested("goal", &t("Goal"), 1, 0),
                nested("result", &t("Result"), 1, 0),
                nested("feedback", &t("Feedback"), 1, 0),
                nested("send_goal_service", &t("SendGoal"), 1, 0),
                nested("get_result_service", &t("GetResult"), 1, 0),
                nested("feedback_message", &t("FeedbackMessage"), 1, 0),
            ],
        ),
    ];
    let plain = |n: &str, type_id: u8| Field {
        name: n.to_string(),
        type_id,
        capacity: 0,
        string_capacity: 0,
        nested_type_name: String::new(),
    };
    out.extend(service(
        &t("SendGoal"),
        vec![uuid(), nested("goal", &t("Goal"), 1, 0)],
        vec![
            plain("accepted", 15),
            nested("stamp", "builtin_interfaces/msg/Time", 1, 0),
        ],
    ));
    out.extend(service(
        &t("GetResult"),
        vec![uuid()],
        vec![plain("status", 2), nested("result", &t("Result"), 1, 0)],
    ));
    Ok(out)
}

fn json_str(out: &mut String, s: &str) {
    // json.dumps(ensure_ascii=True) of the ASCII names used here: only `"` and `\` need escaping
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_ascii() && !c.is_ascii_control() => out.push(c),
            c => {
                let mut buf = [0u16; 2];
                for u in c.encode_utf16(&mut buf) {
                    let _ = write!(out, "\\u{u:04x}");
                }
            }
        }
    }
    out.push('"');
}

fn json_description(out: &mut String, d: &TypeDescription) {
    out.push_str("{\"type_name\": ");
    json_str(out, &d.type_name);
    out.push_str(", \"fields\": [");
    for (i, f) in d.fields.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        out.push_str("{\"name\": ");
        json_str(out, &f.name);
        let _ = write!(
            out,
            ", \"type\": {{\"type_id\": {}, \"capacity\": {}, \"string_capacity\": {}, \"nested_type_name\": ",
            f.type_id, f.capacity, f.string_capacity
        );
        json_str(out, &f.nested_type_name);
        out.push_str("}}");
    }
    out.push_str("]}");
}

/// The canonical JSON text rosidl hashes for `type_name` (its full description without default
/// values, `json.dumps` with `', '` and `': '` separators), from the descriptions `all`.
pub fn hashable_json(
    type_name: &str,
    all: &BTreeMap<String, TypeDescription>,
) -> Result<String, String> {
    let top = all
        .get(type_name)
        .ok_or_else(|| format!("no type description of `{type_name}`"))?;
    let mut refs = std::collections::BTreeSet::new();
    let mut queue: Vec<&str> = top
        .fields
        .iter()
        .map(|f| f.nested_type_name.as_str())
        .collect();
    while let Some(t) = queue.pop() {
        if t.is_empty() || !refs.insert(t.to_string()) {
            continue;
        }
        let d = all
            .get(t)
            .ok_or_else(|| format!("`{type_name}` references `{t}`, which is not described"))?;
        queue.extend(d.fields.iter().map(|f| f.nested_type_name.as_str()));
    }
    let mut out = String::from("{\"type_description\": ");
    json_description(&mut out, top);
    out.push_str(", \"referenced_type_descriptions\": [");
    for (i, r) in refs.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        json_description(&mut out, &all[r]);
    }
    out.push_str("]}");
    Ok(out)
}

/// `RIHS01_<sha256 hex>` of `type_name` (`pkg/msg/Type`, `pkg/srv/Type` or `pkg/action/Type`, and
/// their parts), for the interface
/// package's types (computed from its files) and the standard types of [`STANDARD`].
pub fn rihs01(type_name: &str) -> Result<String, String> {
    if let Some((_, h)) = STANDARD.iter().find(|(n, _)| *n == type_name) {
        return Ok(h.to_string());
    }
    let json = hashable_json(type_name, &individual_descriptions()?)?;
    let mut hex = String::from("RIHS01_");
    for b in sha256(json.as_bytes()) {
        let _ = write!(hex, "{b:02x}");
    }
    Ok(hex)
}

/// What the node's ros2-client context announces for every endpoint it creates
/// (`ContextOptions::type_hashes`, vendored ros2-client patch 1): the [`rihs01`] hash of the
/// endpoint's interface type (`pkg/msg/Type`, or for both endpoints of a service
/// `pkg/srv/Service`), computed once per type; `None` (no hash announced) for a type this
/// module does not know.
pub fn announcer() -> ros2_client::dds::TypeHashes {
    let known: std::sync::Mutex<BTreeMap<String, Option<String>>> = Default::default();
    std::sync::Arc::new(move |interface: &str| {
        let mut known = known.lock().unwrap_or_else(|p| p.into_inner());
        known
            .entry(interface.to_string())
            .or_insert_with(|| rihs01(interface).ok())
            .clone()
    })
}

/// The endpoint USER_DATA that announces `hash` as rmw_fastrtps does
/// (`rmw_dds_common::encode_type_hash_for_user_data_qos`): `typehash=RIHS01_<hex>;`.
pub fn user_data(hash: &str) -> Vec<u8> {
    format!("typehash={hash};").into_bytes()
}

/// SHA-256 (FIPS 180-4) of `data`.
pub fn sha256(data: &[u8]) -> [u8; 32] {
    const K: [u32; 64] = [
        0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4,
        0xab1c5ed5, 0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe,
        0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f,
        0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7,
        0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc,
        0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b,
        0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116,
        0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
        0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7,
        0xc67178f2,
    ];
    let mut h: [u32; 8] = [
        0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab,
        0x5be0cd19,
    ];
    let mut msg = data.to_vec();
    msg.push(0x80);
    while msg.len() % 64 != 56 {
        msg.push(0);
    }
    msg.extend_from_slice(&((data.len() as u64).wrapping_mul(8)).to_be_bytes());
    for block in msg.chunks_exact(64) {
        let mut w = [0u32; 64];
        for (i, c) in block.chunks_exact(4).enumerate() {
            w[i] = u32::from_be_bytes([c[0], c[1], c[2], c[3]]);
        }
        for i in 16..64 {
            let s0 = w[i - 15].rotate_right(7) ^ w[i - 15].rotate_right(18) ^ (w[i - 15] >> 3);
            let s1 = w[i - 2].rotate_right(17) ^ w[i - 2].rotate_right(19) ^ (w[i - 2] >> 10);
            w[i] = w[i - 16]
                .wrapping_add(s0)
                .wrapping_add(w[i - 7])
                .wrapping_add(s1);
        }
        let mut v = h;
        for i in 0..64 {
            let s1 = v[4].rotate_right(6) ^ v[4].rotate_right(11) ^ v[4].rotate_right(25);
            let ch = (v[4] & v[5]) ^ (!v[4] & v[6]);
            let t1 = v[7]
                .wrapping_add(s1)
                .wrapping_add(ch)
                .wrapping_add(K[i])
                .wrapping_add(w[i]);
            let s0 = v[0].rotate_right(2) ^ v[0].rotate_right(13) ^ v[0].rotate_right(22);
            let maj = (v[0] & v[1]) ^ (v[0] & v[2]) ^ (v[1] & v[2]);
            let t2 = s0.wrapping_add(maj);
            v = [
                t1.wrapping_add(t2),
                v[0],
                v[1],
                v[2],
                v[3].wrapping_add(t1),
                v[4],
                v[5],
                v[6],
            ];
        }
        for (a, b) in h.iter_mut().zip(v) {
            *a = a.wrapping_add(b);
        }
    }
    let mut out = [0u8; 32];
    for (i, x) in h.iter().enumerate() {
        out[4 * i..4 * i + 4].copy_from_slice(&x.to_be_bytes());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex(b: [u8; 32]) -> String {
        b.iter().map(|x| format!("{x:02x}")).collect()
    }

    #[test]
    fn sha256_matches_the_fips_180_examples() {
        assert_eq!(
            hex(sha256(b"")),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
        assert_eq!(
            hex(sha256(b"abc")),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            hex(sha256(
                b"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"
            )),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"
        );
    }

    #[test]
    fn field_types_map_as_rosidl_maps_them() {
        let f = |t: &str| {
            let x = field("x", t, "p").unwrap();
            (x.type_id, x.capacity, x.string_capacity, x.nested_type_name)
        };
        assert_eq!(f("float64"), (11, 0, 0, String::new()));
        assert_eq!(f("float64[4]"), (59, 4, 0, String::new()));
        assert_eq!(f("string[]"), (161, 0, 0, String::new()));
        assert_eq!(f("string<=8"), (21, 0, 8, String::new()));
        assert_eq!(f("char[16]"), (51, 16, 0, String::new()));
        assert_eq!(f("Complex[4]"), (49, 4, 0, "p/msg/Complex".into()));
        assert_eq!(
            f("std_msgs/Header"),
            (1, 0, 0, "std_msgs/msg/Header".into())
        );
        assert_eq!(f("Orbit[<=3]"), (97, 3, 0, "p/msg/Orbit".into()));
    }

    #[test]
    fn constants_and_comments_are_not_fields() {
        let f = parse_fields(
            "# c\nuint8 A=1\nuint8 B = 2\nstring S=\"a=b\"\nint32 x 5  # default\nstring y\n",
            "p",
        )
        .unwrap();
        let names: Vec<&str> = f.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["x", "y"]);
    }

    #[test]
    fn the_user_data_is_rmw_fastrtps_format() {
        assert_eq!(user_data("RIHS01_ab"), b"typehash=RIHS01_ab;".to_vec());
    }
}
