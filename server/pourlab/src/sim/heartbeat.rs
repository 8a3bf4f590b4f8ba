//! When the sim thread's loop last went round: stamped every turn of the loop (paused or
//! running) and every frame check of a long `/api/sim/step`, read by `/healthz`. Owns the
//! stamp only.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// A loop silent for longer than this is stalled: `/healthz` answers 503. A turn waits at
/// most a quarter of this for inputs (`clock`), then steps.
pub const STALLED_AFTER: Duration = Duration::from_secs(1);

#[derive(Debug)]
pub struct Heartbeat {
    epoch: Instant,
    /// Microseconds from `epoch` to the last beat.
    last_us: AtomicU64,
}

impl Default for Heartbeat {
    fn default() -> Heartbeat {
        Heartbeat {
            epoch: Instant::now(),
            last_us: AtomicU64::new(0),
        }
    }
}

impl Heartbeat {
    pub fn beat(&self) {
        let us = self.epoch.elapsed().as_micros() as u64;
        self.last_us.store(us, Ordering::Relaxed);
    }

    /// How long since the last beat.
    pub fn silence(&self) -> Duration {
        let last = Duration::from_micros(self.last_us.load(Ordering::Relaxed));
        self.epoch.elapsed().saturating_sub(last)
    }
}
