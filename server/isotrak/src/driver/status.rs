//! What the driver tells the outside world: its state and counters, behind a shared handle
//! a server can read at any time without waiting on the serial thread.

use std::fmt;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Instant;

/// Why the driver is not streaming.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ErrorReason {
    /// The port could not be opened (missing, busy, ...).
    Open(String),
    /// No status record came back after `c`, CR `c` and ^Y.
    NoStatus,
    /// Writing a command failed.
    Write(String),
    /// Reading failed: the device vanished or the line broke.
    Read(String),
    /// No record for the silence timeout.
    Silent,
}

impl fmt::Display for ErrorReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ErrorReason::Open(e) => write!(f, "cannot open port: {e}"),
            ErrorReason::NoStatus => write!(f, "tracker did not answer the status request"),
            ErrorReason::Write(e) => write!(f, "write failed: {e}"),
            ErrorReason::Read(e) => write!(f, "read failed: {e}"),
            ErrorReason::Silent => write!(f, "no record within the silence timeout"),
        }
    }
}

/// The driver's state.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum State {
    /// Not connected (before the first open, and after `stop`).
    Disconnected,
    /// Port open; stopping output, checking status, configuring.
    Initialising,
    /// Records are arriving.
    Streaming,
    /// The last attempt failed; the driver waits out its back-off and tries again.
    Error(ErrorReason),
}

/// A copy of the driver's state and counters at one moment.
#[derive(Clone, Debug, PartialEq)]
pub struct DriverStatus {
    pub state: State,
    /// When `state` last changed.
    pub since: Instant,
    /// Data records decoded (delivered or dropped).
    pub records: u64,
    /// Bytes the decoder skipped.
    pub garbage_bytes: u64,
    /// Headers that did not lead to a valid record.
    pub bad_records: u64,
    /// Successful reopens after the first open.
    pub reconnects: u64,
    /// Samples dropped because the consumer's channel was full.
    pub dropped: u64,
    /// Records per second over the last second (all stations).
    pub rate_hz: f64,
}

impl DriverStatus {
    /// Decoder errors of both kinds.
    pub fn errors(&self) -> u64 {
        self.garbage_bytes + self.bad_records
    }
}

/// Shared, cheaply cloned view of a driver's status.
#[derive(Clone, Debug)]
pub struct StatusHandle(Arc<Mutex<DriverStatus>>);

impl StatusHandle {
    pub(crate) fn new() -> Self {
        StatusHandle(Arc::new(Mutex::new(DriverStatus {
            state: State::Disconnected,
            since: Instant::now(),
            records: 0,
            garbage_bytes: 0,
            bad_records: 0,
            reconnects: 0,
            dropped: 0,
            rate_hz: 0.0,
        })))
    }

    /// The current status (the lock is held only for a copy).
    pub fn get(&self) -> DriverStatus {
        self.lock().clone()
    }

    pub(crate) fn lock(&self) -> MutexGuard<'_, DriverStatus> {
        // A panic while holding this lock cannot leave counters inconsistent in a way that
        // matters, so a poisoned lock is simply used.
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }

    pub(crate) fn set_state(&self, state: State) {
        let mut s = self.lock();
        if s.state != state {
            s.state = state;
            s.since = Instant::now();
        }
    }
}
