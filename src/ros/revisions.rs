//! Which parameter revision an answer belongs to, when a newer one is being computed.

use super::messages::GetOrbitResponse;

/// Marks a `~/get_orbit` answer computed from revision `resp.parameters_revision` while
/// revision `latest` (the newest accepted) may still be computing: `latest_revision` is set, and
/// if it is newer than the answer's, `message` starts by saying so. The node answers at once
/// from the last finished continued branch rather than wait for the new one (which can take
/// seconds, e.g. with a large `steps_per_period`): the caller sees both revisions and can call
/// again after `~/hopf_point` of `latest` shows the continued branch valid.
pub fn mark_pending(mut resp: GetOrbitResponse, latest: u32) -> GetOrbitResponse {
    let rev = resp.parameters_revision;
    resp.latest_revision = latest.max(rev);
    if latest > rev {
        resp.message = format!(
            "parameter revision {latest} is being computed; this answer is from revision {rev}: {}",
            resp.message
        );
    }
    resp
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_answer_from_an_older_revision_says_so() {
        let r = mark_pending(GetOrbitResponse::failure(3, "x"), 5);
        assert_eq!((r.parameters_revision, r.latest_revision), (3, 5));
        assert!(
            r.message.starts_with(
                "parameter revision 5 is being computed; this answer is from revision 3"
            ),
            "{}",
            r.message
        );
        let r = mark_pending(GetOrbitResponse::failure(5, "x"), 5);
        assert_eq!((r.latest_revision, r.message.as_str()), (5, "x"));
    }
}
