//! The node's logger: `/rosout` and stderr.

use ros2_client::log::LogLevel;
use ros2_client::{NodeLoggingHandle, RosoutRaw};
use std::sync::Arc;

/// Logs to `/rosout` and to stderr (in the format of rcutils' console output).
#[derive(Clone)]
pub struct Log {
    pub(crate) handle: Arc<NodeLoggingHandle>,
    pub(crate) name: String,
}

impl Log {
    /// Logs `msg`; the `/rosout` record carries the file and line of the caller of
    /// [`Log::info`] / [`Log::warn`] / [`Log::error`] (`#[track_caller]`), as rcl's macros do.
    #[track_caller]
    fn log(&self, level: LogLevel, tag: &str, msg: &str) {
        let at = std::panic::Location::caller();
        let t = super::messages::Time::now();
        eprintln!(
            "[{tag}] [{}.{:09}] [{}]: {msg}",
            t.sec, t.nanosec, self.name
        );
        self.handle.rosout_raw(
            ros2_client::builtin_interfaces::Time::now(),
            level,
            &self.name,
            msg,
            at.file(),
            "",
            at.line(),
        );
    }
    /// INFO
    #[track_caller]
    pub fn info(&self, msg: &str) {
        self.log(LogLevel::Info, "INFO", msg)
    }
    /// WARN
    #[track_caller]
    pub fn warn(&self, msg: &str) {
        self.log(LogLevel::Warn, "WARN", msg)
    }
    /// ERROR
    #[track_caller]
    pub fn error(&self, msg: &str) {
        self.log(LogLevel::Error, "ERROR", msg)
    }
}
