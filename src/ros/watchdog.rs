//! The DDS watchdog: a thread that checks every [`CHECK_INTERVAL`] that RustDDS's background
//! threads (the participant's event loop and discovery) still run. If one has ended, the node
//! can neither receive nor send anything any more: it says so on stderr and exits with status
//! [`EXIT_DDS_DEAD`] instead of running deaf (a supervisor such as `ros2 launch` with
//! `respawn`, or systemd, can then restart it). RustDDS 0.15.1 ended both threads on the
//! `EINTR` that `epoll_wait` returns after a stop and continue (`kill -STOP`/`-CONT`, Ctrl-Z
//! and `fg`): the vendored copy retries instead (docs/decisions/rustdds-patches.md, patch 1),
//! and this watchdog covers whatever else may end them.

use ros2_client::dds::rustdds::BackgroundThreadsProbe;
use std::time::Duration;

/// How often the watchdog looks at the DDS threads.
pub const CHECK_INTERVAL: Duration = Duration::from_millis(250);

/// The node's exit status when a DDS thread has ended (`EX_SOFTWARE` of sysexits.h).
pub const EXIT_DDS_DEAD: i32 = 70;

/// Starts the watchdog of `probe`'s participant for the node whose logger is `node`. It ends
/// by itself once the participant is dropped (at shutdown); it never keeps the participant
/// alive.
pub fn start(probe: BackgroundThreadsProbe, node: String) -> std::io::Result<()> {
    std::thread::Builder::new()
        .name("dds watchdog".into())
        .spawn(move || {
            if let Some(why) = watch(|| probe.stopped(), CHECK_INTERVAL) {
                eprintln!("[FATAL] [{node}]: {why}");
                std::process::exit(EXIT_DDS_DEAD);
            }
        })
        .map(|_| ())
}

/// Asks `stopped` every `interval` which DDS threads have ended, until one has (then returns
/// what to tell the user) or `stopped` says the participant is gone (`None`: returns `None`).
pub fn watch(
    stopped: impl Fn() -> Option<Vec<&'static str>>,
    interval: Duration,
) -> Option<String> {
    loop {
        std::thread::sleep(interval);
        let threads = stopped()?;
        if !threads.is_empty() {
            return Some(format!(
                "DDS is dead: the thread{} {} ended, so the node can no longer receive or \
                 send; exiting with status {EXIT_DDS_DEAD} rather than running deaf",
                if threads.len() == 1 { "" } else { "s" },
                threads.join(" and ")
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    #[test]
    fn a_dead_thread_is_reported_by_name_and_a_dropped_participant_ends_the_watch() {
        let calls = Cell::new(0);
        let why = watch(
            || {
                calls.set(calls.get() + 1);
                Some(if calls.get() < 3 {
                    vec![]
                } else {
                    vec!["RustDDS discovery"]
                })
            },
            Duration::from_millis(1),
        )
        .expect("a dead thread is reported");
        assert_eq!(calls.get(), 3, "reported at the first check that sees it");
        assert!(why.contains("thread RustDDS discovery ended"), "{why}");
        assert!(why.contains("status 70"), "{why}");
        let two = watch(
            || Some(vec!["RustDDS participant event loop", "RustDDS discovery"]),
            Duration::from_millis(1),
        )
        .unwrap();
        assert!(
            two.contains("threads RustDDS participant event loop and RustDDS discovery"),
            "{two}"
        );
        assert_eq!(watch(|| None, Duration::from_millis(1)), None);
    }
}
