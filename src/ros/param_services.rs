//! The six `rcl_interfaces` parameter services (`~/get_parameters`, `~/get_parameter_types`,
//! `~/set_parameters`, `~/set_parameters_atomically`, `~/list_parameters`,
//! `~/describe_parameters`), served by the node itself instead of ros2-client's spinner.
//!
//! Why: ros2-client answers `describe_parameters` with placeholders ("description missing"),
//! and its `set_parameters_atomically` checks each value against the old set, so values that
//! are only valid together (`p3` with `h3`, eq. 53) cannot be set at all. Here descriptors
//! carry the unit, meaning and range of each parameter, and an atomic set is checked as a
//! whole ([`Bridge::apply_all`]). Requests are taken out of the DDS reader the moment they arrive
//! and answered in arrival order, as for `~/get_orbit` (RustDDS drops samples a reader leaves
//! untaken, see `node::receive_requests`, provided through [`Serve`]). Measured against 20 rclpy clients
//! calling `get_parameters` 30 times each at once: with the clients' default depth 10 about 1 %
//! of calls go unanswered with these services and with ros2-client's alike (a client-side
//! limit, docs/ros.md), with depth 100 none. Values still live in ros2-client's parameter store
//! (the node's local `get_parameter` / `set_parameter`), which runs the [`Bridge`] validator and
//! set action and publishes `/parameter_events`. A string sent for a double in exponent form
//! (`1e-11`, what `ros2 param load` sends for such a double) is taken as that double before it
//! reaches the store ([`exponent_string_as_double`]).

use super::params::{exponent_string_as_double, Bridge};
use super::replies::{self, Bounded};
use crate::config::{self, ParamKind};
use crate::params_file::USE_SIM_TIME;
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::{
    DescribeParametersRequest, DescribeParametersResponse, GetParameterTypesRequest,
    GetParameterTypesResponse, GetParametersRequest, GetParametersResponse, ListParametersRequest,
    ListParametersResponse, ListParametersResult, SetParametersAtomicallyResponse,
    SetParametersRequest, SetParametersResponse,
};
use ros2_client::ServiceTypeName;
use ros2_client::{Message, Node, Parameter, ParameterValue, QosProfile, Server, ServiceMapping};
use std::sync::{Arc, Mutex, MutexGuard};

/// How the node serves one service: takes its requests out of the DDS reader as they arrive
/// and answers each with `answer`, in arrival order. The node provides it (its request drain),
/// so that these services depend on nothing of the node but this.
pub trait Serve {
    /// Serves `server` (`what` names it in the log) with `answer`, each reply bounded
    /// ([`replies::bounded`]: too large, it becomes a refusal that says why).
    fn serve<Req, Resp>(
        &self,
        server: Server<Req, Resp>,
        what: &'static str,
        answer: impl Fn(Req) -> Resp + Send + 'static,
    ) where
        Req: Message + Send + Sync + 'static,
        Resp: Message + Bounded + Send + Sync + 'static,
        Server<Req, Resp>: Send + Sync;
}

/// Told what to log as a warning (the node's `/rosout` and stderr).
pub type Warn = Arc<dyn Fn(&str) + Send + Sync>;

/// The six servers, created before the node is shared.
pub struct ParamServers {
    get: Server<GetParametersRequest, GetParametersResponse>,
    get_types: Server<GetParameterTypesRequest, GetParameterTypesResponse>,
    set: Server<SetParametersRequest, SetParametersResponse>,
    set_atomically: Server<SetParametersRequest, SetParametersAtomicallyResponse>,
    list: Server<ListParametersRequest, ListParametersResponse>,
    describe: Server<DescribeParametersRequest, DescribeParametersResponse>,
}

/// Creates the six servers `~/get_parameters` … (`/ns/node/get_parameters`, remapped as rcl
/// remaps them) named through `names`, with rmw_fastrtps' service mapping, the node's request
/// QoS `qos` and reply QoS `reply_qos`.
pub fn create(
    node: &mut Node,
    names: &super::names::Resolver,
    qos: QosProfile,
    reply_qos: QosProfile,
) -> Result<ParamServers, String> {
    macro_rules! server {
        ($name:literal, $ty:literal) => {{
            let name = names
                .service_name(concat!("~/", $name))
                .map_err(|e| e.to_string())?;
            node.create_server(
                ServiceMapping::Enhanced,
                &name,
                &ServiceTypeName::new("rcl_interfaces", $ty),
                qos.clone(),
                reply_qos.clone(),
            )
            .map_err(|e| format!("service {}: {e:?}", $name))?
        }};
    }
    Ok(ParamServers {
        get: server!("get_parameters", "GetParameters"),
        get_types: server!("get_parameter_types", "GetParameterTypes"),
        set: server!("set_parameters", "SetParameters"),
        set_atomically: server!("set_parameters_atomically", "SetParametersAtomically"),
        list: server!("list_parameters", "ListParameters"),
        describe: server!("describe_parameters", "DescribeParameters"),
    })
}

/// The `ParameterType` code of a value.
fn type_code(v: &ParameterValue) -> u8 {
    raw::ParameterValue::from(v.clone()).ptype
}

/// What `ros2 param describe` shows for `name`: type, unit and meaning, the rule, and the range
/// of a count.
pub fn descriptor(name: &str) -> raw::ParameterDescriptor {
    let mut d = raw::ParameterDescriptor {
        name: name.to_string(),
        r#type: raw::ParameterType::NOT_SET,
        description: "unknown parameter: this node does not have it".into(),
        additional_constraints: String::new(),
        read_only: true,
        dynamic_typing: false,
        floating_point_range: vec![],
        integer_range: vec![],
    };
    if name == USE_SIM_TIME {
        d.r#type = raw::ParameterType::BOOL;
        d.description = "ROS time source: true stamps the published messages with the simulated time of /clock (subscribed only then), false with the system time; read at start-up only (-p use_sim_time:=true), a later change to the other value is refused".into();
        d.read_only = false;
        return d;
    }
    let Some(spec) = config::spec(name) else {
        return d;
    };
    d.read_only = false;
    let unit = if spec.unit == "1" {
        "dimensionless".to_string()
    } else {
        spec.unit.to_string()
    };
    // the rule in the description itself (`ros2 param describe` prints it first), the unit last
    let mut rule = spec.rule.describe(spec.unit);
    let tags = config::SetRule::tags_of(name);
    if !tags.is_empty() {
        rule += &format!(", and the whole-set rules of {}", tags.join(", "));
    }
    d.description = format!("{}; must be {rule} [{unit}]", spec.description);
    let whole = "checked with the whole parameter set, which must be valid and have a Hopf point \
                 (README: Limits and errors); a refused change keeps the last valid results";
    match spec.kind {
        ParamKind::Double => {
            d.r#type = raw::ParameterType::DOUBLE;
            d.additional_constraints = format!("a finite double; {whole}");
        }
        ParamKind::Integer => {
            d.r#type = raw::ParameterType::INTEGER;
            if let Some((lo, hi)) = config::integer_range(name) {
                d.integer_range = vec![raw::IntegerRange {
                    from_value: lo as i64,
                    to_value: hi as i64,
                    step: 1,
                }];
                d.additional_constraints = format!("an integer in {lo}..={hi}; {whole}");
            }
        }
    }
    d
}

/// Answers `ListParameters` as rclcpp does for names without `.` separators: every name when no
/// prefix is given, else the names equal to a prefix or below it (`prefix.` …).
fn list(names: &[String], req: &ListParametersRequest) -> ListParametersResult {
    let names = names
        .iter()
        .filter(|n| {
            req.prefixes.is_empty()
                || req.prefixes.iter().any(|p| {
                    n.as_str() == p
                        || n.strip_prefix(p.as_str())
                            .is_some_and(|r| r.starts_with('.'))
                })
        })
        .cloned()
        .collect();
    ListParametersResult {
        names,
        prefixes: vec![],
    }
}

/// Holds the parameter services' one lock (a panic elsewhere does not poison it for good).
fn lock(m: &Mutex<()>) -> MutexGuard<'_, ()> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// `set_parameters`: each value on its own, through the store (whose validator is the bridge).
fn set_each(node: &Node, warn: &Warn, req: SetParametersRequest) -> SetParametersResponse {
    if let Some(why) = replies::set_request_too_large("set_parameters", &req.parameter) {
        warn(&why);
        return SetParametersResponse { results: vec![] }.refusal(&why);
    }
    SetParametersResponse {
        results: req
            .parameter
            .into_iter()
            .map(|p| {
                if let Some(reason) = unknown_type(&p) {
                    warn(&format!("parameter change refused: {reason}"));
                    return raw::SetParametersResult {
                        successful: false,
                        reason,
                    };
                }
                let Parameter { name, value } = Parameter::from(p);
                let value = match exponent_string_as_double(&name, value) {
                    Ok(v) => v,
                    Err(reason) => {
                        warn(&format!("parameter change refused: {reason}"));
                        return raw::SetParametersResult {
                            successful: false,
                            reason,
                        };
                    }
                };
                if let Some(reason) = super::sim_time::refuse_change(node, &name, &value) {
                    return raw::SetParametersResult {
                        successful: false,
                        reason,
                    };
                }
                match node.set_parameter(&name, value) {
                    Ok(()) => raw::SetParametersResult {
                        successful: true,
                        reason: String::new(),
                    },
                    Err(reason) => raw::SetParametersResult {
                        successful: false,
                        reason,
                    },
                }
            })
            .collect(),
    }
}

/// Largest type code of `rcl_interfaces/msg/ParameterType` (`PARAMETER_STRING_ARRAY`).
const LAST_TYPE_CODE: u8 = raw::ParameterType::STRING_ARRAY;

/// The refusal of a value whose type code `rcl_interfaces/msg/ParameterType` does not have
/// (0–9): ros2-client reads such a value as NOT_SET, which would be refused as "cannot be
/// undeclared", naming a rule the request did not break. The name is cut as in log lines.
fn unknown_type(p: &raw::Parameter) -> Option<String> {
    (p.value.ptype > LAST_TYPE_CODE).then(|| {
        format!(
            "parameter `{}`: type code {} is not a parameter type (rcl_interfaces/msg/ParameterType has 0 to {LAST_TYPE_CODE})",
            super::log::clip(&p.name),
            p.value.ptype
        )
    })
}

/// `set_parameters_atomically`: the whole set checked once by the bridge, then stored.
fn set_atomically(
    node: &Node,
    bridge: &Bridge,
    warn: &Warn,
    req: SetParametersRequest,
) -> SetParametersAtomicallyResponse {
    if let Some(why) = replies::set_request_too_large("set_parameters_atomically", &req.parameter) {
        warn(&why);
        return SetParametersAtomicallyResponse {
            result: raw::SetParametersResult {
                successful: false,
                reason: String::new(),
            },
        }
        .refusal(&why);
    }
    if let Some(why) = req.parameter.iter().find_map(unknown_type) {
        warn(&format!("atomic parameter change refused: {why}"));
        return SetParametersAtomicallyResponse {
            result: raw::SetParametersResult {
                successful: false,
                reason: why,
            },
        };
    }
    // a name given twice: the last value wins (as in rclcpp), stored once
    let mut changes: Vec<(String, ParameterValue)> = Vec::new();
    for p in req.parameter {
        let Parameter { name, value } = Parameter::from(p);
        let value = match exponent_string_as_double(&name, value) {
            Ok(v) => v,
            Err(why) => {
                warn(&format!("atomic parameter change refused: {why}"));
                return SetParametersAtomicallyResponse {
                    result: raw::SetParametersResult {
                        successful: false,
                        reason: why,
                    },
                };
            }
        };
        changes.retain(|(n, _)| *n != name);
        changes.push((name, value));
    }
    // the values reach the store (and /parameter_events) one by one, after the whole set was
    // checked; the one lock keeps every other request out meanwhile
    // names echoed in the refusal, cut in the log line (a request may carry megabytes)
    let long_names: Vec<String> = changes
        .iter()
        .map(|(n, _)| n)
        .filter(|n| n.len() > super::log::MAX_ECHO_BYTES)
        .cloned()
        .collect();
    let fixed = changes
        .iter()
        .find_map(|(n, v)| super::sim_time::refuse_change(node, n, v));
    let result = fixed
        .map_or_else(|| bridge.apply_all(&changes), Err)
        .and_then(|()| {
            // the bridge holds the new set already: storing each value changes nothing more
            for (name, value) in changes {
                node.set_parameter(&name, value)
                    .map_err(|e| format!("`{name}` accepted in the set but not stored: {e}"))?;
            }
            Ok(())
        });
    if let Err(e) = &result {
        let names: Vec<&str> = long_names.iter().map(String::as_str).collect();
        warn(&format!(
            "atomic parameter change refused: {}",
            super::log::clip_in(e, &names)
        ));
    }
    SetParametersAtomicallyResponse {
        result: raw::SetParametersResult {
            successful: result.is_ok(),
            reason: result.err().unwrap_or_default(),
        },
    }
}

/// Starts serving the six services of `servers` from `node`'s parameter store, through `serve`;
/// refused atomic sets are told to `warn`.
pub fn spawn(
    servers: ParamServers,
    node: Arc<Node>,
    bridge: Arc<Bridge>,
    warn: Warn,
    serve: &impl Serve,
) {
    // One lock for every set and get: ros2-client's spinner answered one request at a time;
    // these services are tasks of their own, so without it two sets could interleave (the
    // bridge and the store each taking one of two values) and a get could see half of an
    // atomic set.
    let one_at_a_time = Arc::new(Mutex::new(()));
    let (n, m) = (Arc::clone(&node), Arc::clone(&one_at_a_time));
    serve.serve(servers.get, "get_parameters", move |req| {
        let _one = lock(&m);
        GetParametersResponse {
            values: req
                .names
                .iter()
                .map(|name| {
                    raw::ParameterValue::from(
                        n.get_parameter(name).unwrap_or(ParameterValue::NotSet),
                    )
                })
                .collect(),
        }
    });
    let n = Arc::clone(&node);
    serve.serve(servers.get_types, "get_parameter_types", move |req| {
        GetParameterTypesResponse {
            values: req
                .names
                .iter()
                .map(|name| {
                    n.get_parameter(name)
                        .map_or(raw::ParameterType::NOT_SET, |v| type_code(&v))
                })
                .collect(),
        }
    });
    let (n, m, w) = (
        Arc::clone(&node),
        Arc::clone(&one_at_a_time),
        Arc::clone(&warn),
    );
    serve.serve(servers.set, "set_parameters", move |req| {
        let _one = lock(&m);
        set_each(&n, &w, req)
    });
    let (n, b, m) = (
        Arc::clone(&node),
        Arc::clone(&bridge),
        Arc::clone(&one_at_a_time),
    );
    serve.serve(
        servers.set_atomically,
        "set_parameters_atomically",
        move |req| {
            let _one = lock(&m);
            set_atomically(&n, &b, &warn, req)
        },
    );
    let n = Arc::clone(&node);
    serve.serve(servers.list, "list_parameters", move |req| {
        let mut names = n.list_parameters();
        names.sort();
        ListParametersResponse {
            result: list(&names, &req),
        }
    });
    serve.serve(servers.describe, "describe_parameters", move |req| {
        DescribeParametersResponse {
            values: req.names.iter().map(|name| descriptor(name)).collect(),
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PARAMS;

    #[test]
    fn every_parameter_is_described_with_its_type_unit_and_range() {
        for p in PARAMS {
            let d = descriptor(p.name);
            assert!(!d.read_only, "{}", p.name);
            assert!(d.description.contains(p.description), "{}", p.name);
            match p.kind {
                ParamKind::Double => assert_eq!(d.r#type, raw::ParameterType::DOUBLE),
                ParamKind::Integer => {
                    assert_eq!(d.r#type, raw::ParameterType::INTEGER);
                    let (lo, hi) = config::integer_range(p.name).unwrap();
                    assert_eq!(d.integer_range.len(), 1);
                    assert_eq!(
                        (d.integer_range[0].from_value, d.integer_range[0].to_value),
                        (lo as i64, hi as i64)
                    );
                }
            }
        }
        assert!(descriptor("mass").description.contains("[kg]"));
        assert_eq!(
            descriptor("mass").description,
            "wheelset mass m; must be > 0 kg, and the whole-set rules of speed scale [kg]"
        );
        assert_eq!(
            descriptor("epsilon_points").description,
            "number of epsilon values in the sweep; must be an integer from 1 to 10000 [dimensionless]"
        );
        assert!(descriptor("h3").description.contains("[s^-2]"));
        assert!(descriptor("rho").description.contains("[dimensionless]"));
        assert_eq!(descriptor("use_sim_time").r#type, raw::ParameterType::BOOL);
        assert_eq!(descriptor("nope").r#type, raw::ParameterType::NOT_SET);
    }

    #[test]
    fn list_follows_rclcpp_for_undotted_names() {
        let names: Vec<String> = ["h1", "h3", "mass", "use_sim_time"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let all = list(
            &names,
            &ListParametersRequest {
                prefixes: vec![],
                depth: 0,
            },
        );
        assert_eq!(all.names, names);
        let one = list(
            &names,
            &ListParametersRequest {
                prefixes: vec!["h3".into()],
                depth: 0,
            },
        );
        assert_eq!(one.names, vec!["h3".to_string()]);
        let none = list(
            &names,
            &ListParametersRequest {
                prefixes: vec!["h".into()],
                depth: 0,
            },
        );
        assert!(none.names.is_empty());
    }
}
