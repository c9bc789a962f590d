//! Service replies bounded by construction: the largest reply the node sends
//! ([`MAX_SERVICE_REPLY_BYTES`]), how big a reply is on the wire ([`cdr_size`]), and the
//! refusal that replaces a reply that would be larger ([`Bounded`], [`bounded`]). Every service
//! the node serves goes through it: `~/get_orbit` (whose sample count is capped first, so that
//! an answer fits) and the six parameter services (`get_parameters` of 100 000 names is refused
//! with a reason instead of sending megabytes; a parameter set whose results could not fit is
//! refused before anything is applied, [`set_request_too_large`]).
//!
//! A ROS concern, not the core's: the cap is what one DDS reply should carry, set here at the
//! ROS edge.

use super::messages::GetOrbitResponse;
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::{
    DescribeParametersResponse, GetParameterTypesResponse, GetParametersResponse,
    ListParametersResponse, ListParametersResult, SetParametersAtomicallyResponse,
    SetParametersResponse,
};
use serde::Serialize;

/// Largest service reply (bytes of CDR, encapsulation header included): 4 MiB, so that one
/// `~/get_orbit` orbit at its most samples (`limits::MAX_SAMPLES` = 100 000, 40 bytes each)
/// fits whole; with several orbits at one speed the samples per orbit are capped to fit, and
/// the answer says so. Measured here (tests/dds_hardening.rs): a 1 MB answer reaches an rclpy
/// client in about 0.1 s, 4 MB in well under a second.
/// (RustDDS 0.15.1 corrupted every fragmented reply, which capped answers at 60 kB before the
/// vendored fix: docs/decisions/rustdds-patches.md, patch 3.)
pub const MAX_SERVICE_REPLY_BYTES: usize = 4 * 1024 * 1024;

/// Bytes `msg` takes on the wire as a DDS sample (CDR little endian with its 4-byte
/// encapsulation header); `usize::MAX` if it cannot be serialized.
pub fn cdr_size<T: Serialize>(msg: &T) -> usize {
    let mut bytes = Vec::new();
    match ros2_client::dds::rustdds::serialization::to_writer_with_rep_id(
        &mut bytes,
        msg,
        ros2_client::dds::rustdds::RepresentationIdentifier::CDR_LE,
    ) {
        Ok(()) => bytes.len(),
        Err(_) => usize::MAX,
    }
}

/// A service response that can say "refused: why" within a few hundred bytes.
pub trait Bounded: Serialize + Sized {
    /// The refusal sent instead of a reply that would be too large. Services whose response
    /// has a reason field carry `why` there; the others (`get_parameters`,
    /// `get_parameter_types`, `list_parameters`, `describe_parameters`) answer with no values,
    /// and the node logs `why` on `/rosout`.
    fn refusal(self, why: &str) -> Self;
}

/// `resp` if it fits in [`MAX_SERVICE_REPLY_BYTES`], else its refusal and why (to log).
pub fn bounded<R: Bounded>(resp: R, what: &str) -> (R, Option<String>) {
    let size = cdr_size(&resp);
    if size <= MAX_SERVICE_REPLY_BYTES {
        return (resp, None);
    }
    let why = format!(
        "{what} refused: the reply would be {size} bytes, over the {MAX_SERVICE_REPLY_BYTES}-byte \
         limit of one service reply; ask for less in one request"
    );
    (resp.refusal(&why), Some(why))
}

impl Bounded for GetParametersResponse {
    fn refusal(self, _why: &str) -> Self {
        Self { values: vec![] }
    }
}

impl Bounded for GetParameterTypesResponse {
    fn refusal(self, _why: &str) -> Self {
        Self { values: vec![] }
    }
}

impl Bounded for ListParametersResponse {
    fn refusal(self, _why: &str) -> Self {
        Self {
            result: ListParametersResult {
                names: vec![],
                prefixes: vec![],
            },
        }
    }
}

impl Bounded for DescribeParametersResponse {
    fn refusal(self, _why: &str) -> Self {
        Self { values: vec![] }
    }
}

impl Bounded for SetParametersResponse {
    fn refusal(self, why: &str) -> Self {
        Self {
            results: vec![raw::SetParametersResult {
                successful: false,
                reason: why.to_string(),
            }],
        }
    }
}

impl Bounded for SetParametersAtomicallyResponse {
    fn refusal(self, why: &str) -> Self {
        Self {
            result: raw::SetParametersResult {
                successful: false,
                reason: why.to_string(),
            },
        }
    }
}

impl Bounded for GetOrbitResponse {
    fn refusal(self, why: &str) -> Self {
        GetOrbitResponse::failure(self.parameters_revision, why)
    }
}

/// Most bytes one parameter's result can add to a `set_parameters` reply beyond its name and
/// value: the reasons the node gives name the parameter, echo the value at most once more and
/// state the rule, in well under 1 kB.
const RESULT_BOUND: usize = 1024;

/// Why a `set_parameters` / `set_parameters_atomically` request with `params` is refused
/// before anything is applied, if its reply could exceed [`MAX_SERVICE_REPLY_BYTES`] (each
/// result is bounded by twice its parameter's name and value plus `RESULT_BOUND`, 1 kB).
pub fn set_request_too_large(what: &str, params: &[raw::Parameter]) -> Option<String> {
    let bound: usize = params
        .iter()
        .map(|p| 2 * cdr_size(p).saturating_sub(4) + RESULT_BOUND)
        .fold(0, usize::saturating_add);
    (bound > MAX_SERVICE_REPLY_BYTES).then(|| {
        format!(
            "{what} refused, nothing changed: {} parameters in one request, whose results could \
             take {bound} bytes, over the {MAX_SERVICE_REPLY_BYTES}-byte limit of one service \
             reply; send fewer (or shorter) parameters per request",
            params.len()
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_too_large_reply_becomes_a_short_refusal_that_says_why() {
        let value = raw::ParameterValue::from(ros2_client::ParameterValue::NotSet);
        let small = GetParametersResponse {
            values: vec![value.clone(); 10],
        };
        let (r, why) = bounded(small, "get_parameters");
        assert_eq!((r.values.len(), why), (10, None));
        let n = MAX_SERVICE_REPLY_BYTES / 40;
        let big = GetParametersResponse {
            values: vec![value; n],
        };
        let size = cdr_size(&big);
        assert!(size > MAX_SERVICE_REPLY_BYTES, "{size}");
        let (r, why) = bounded(big, "get_parameters");
        assert!(r.values.is_empty());
        let why = why.unwrap();
        assert!(
            why.contains(&size.to_string()) && why.contains("limit"),
            "{why}"
        );
        let set = SetParametersResponse {
            results: vec![
                raw::SetParametersResult {
                    successful: true,
                    reason: "x".repeat(100),
                };
                MAX_SERVICE_REPLY_BYTES / 100
            ],
        };
        let (r, why) = bounded(set, "set_parameters");
        assert_eq!(r.results.len(), 1);
        assert!(!r.results[0].successful);
        assert_eq!(Some(r.results[0].reason.clone()), why);
        assert!(cdr_size(&r) < 1024);
    }

    #[test]
    fn a_set_request_is_refused_before_applying_when_its_results_could_not_fit() {
        let p = |name: String| raw::Parameter {
            name,
            value: raw::ParameterValue::from(ros2_client::ParameterValue::Double(1.0)),
        };
        let few: Vec<_> = (0..1500).map(|i| p(format!("unknown_{i}"))).collect();
        assert_eq!(set_request_too_large("set_parameters", &few), None);
        assert_eq!(
            set_request_too_large("set_parameters", &[p("n".repeat(70_000))]),
            None
        );
        let many: Vec<_> = (0..5000).map(|i| p(format!("unknown_{i}"))).collect();
        let why = set_request_too_large("set_parameters", &many).unwrap();
        assert!(
            why.contains("5000 parameters") && why.contains("nothing changed"),
            "{why}"
        );
    }
}
