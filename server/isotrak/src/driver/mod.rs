//! The serial driver: a `std::thread` that owns the port, brings the tracker up, streams
//! samples through a bounded channel with their receive time, watches for silence and
//! reconnects with back-off. The caller gets a [`Driver`] (stop and status) and a
//! `Receiver` of [`TimedSample`]s; it never waits on the serial line.
//!
//! ```no_run
//! use isotrak::driver::{Driver, DriverConfig};
//! let (driver, samples) = Driver::start(DriverConfig::new("/dev/ttyUSB0")).unwrap();
//! for s in samples.try_iter() {
//!     println!("{:?} {:?}", s.received, s.sample.position_m);
//! }
//! println!("{:?}", driver.status().state);
//! driver.stop();
//! ```

mod config;
mod session;
mod status;
mod worker;

use std::fmt;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, sync_channel};
use std::thread::JoinHandle;
use std::time::Instant;

pub use config::{ConfigError, DriverConfig, FlowControl, Mode};
pub use status::{DriverStatus, ErrorReason, State, StatusHandle};

use crate::codec::Sample;

/// A sample and the moment the read that completed it returned.
#[derive(Clone, Debug, PartialEq)]
pub struct TimedSample {
    pub received: Instant,
    pub sample: Sample,
}

/// Why a driver did not start.
#[derive(Debug)]
pub enum StartError {
    Config(ConfigError),
    Spawn(std::io::Error),
}

impl fmt::Display for StartError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StartError::Config(e) => write!(f, "invalid tracker config: {e}"),
            StartError::Spawn(e) => write!(f, "cannot start tracker thread: {e}"),
        }
    }
}

impl std::error::Error for StartError {}

/// A running driver; dropping it stops it too.
pub struct Driver {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    status: StatusHandle,
}

impl Driver {
    /// Validates `config` and starts the thread; it connects (and reconnects) on its own.
    pub fn start(config: DriverConfig) -> Result<(Driver, Receiver<TimedSample>), StartError> {
        config.validate().map_err(StartError::Config)?;
        let (tx, rx) = sync_channel(config.channel_capacity);
        let stop = Arc::new(AtomicBool::new(false));
        let status = StatusHandle::new();
        let ctx = session::Ctx {
            stop: stop.clone(),
            status: status.clone(),
            tx,
        };
        let thread = std::thread::Builder::new()
            .name("isotrak".into())
            .spawn(move || worker::run(config, ctx))
            .map_err(StartError::Spawn)?;
        Ok((
            Driver {
                stop,
                thread: Some(thread),
                status,
            },
            rx,
        ))
    }

    /// The current state and counters.
    pub fn status(&self) -> DriverStatus {
        self.status.get()
    }

    /// A handle to read the status from elsewhere (e.g. an HTTP handler).
    pub fn handle(&self) -> StatusHandle {
        self.status.clone()
    }

    /// Stops the thread and waits for it: at most about one read timeout plus one write.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            // A panicked driver thread has nothing left to clean up.
            let _ = t.join();
        }
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        self.shutdown();
    }
}
