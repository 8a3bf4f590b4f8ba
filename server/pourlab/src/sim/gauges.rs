//! The per-second gauges of the fixed-rate loop (`clock`): steps per second, the mean step
//! time and frame ticks per second over the last second, which are also the server's own rates
//! on the wire (`wire::ServerRates`), and the once-a-second heartbeat they go out with. Owns
//! the counting window; writes only those gauges.

use std::time::{Duration, Instant};

use crate::metrics::{Metrics, set_f64};
use crate::wire::ServerRates;

/// Steps, step time and frame ticks over the current second, and the last second's rates.
pub(super) struct StepGauges {
    start: Instant,
    steps: u64,
    nanos: u64,
    ticks: u64,
    rates: ServerRates,
    /// A second has passed since the last heartbeat frame.
    heartbeat_due: bool,
}

impl StepGauges {
    pub fn starting(start: Instant) -> StepGauges {
        StepGauges {
            start,
            steps: 0,
            nanos: 0,
            ticks: 0,
            rates: ServerRates::default(),
            heartbeat_due: false,
        }
    }

    pub fn add_step(&mut self, nanos: u64) {
        self.steps += 1;
        self.nanos += nanos;
    }

    pub fn add_tick(&mut self) {
        self.ticks += 1;
    }

    /// The last full second's rates (`None` during the first second: measuring).
    pub fn rates(&self) -> ServerRates {
        self.rates
    }

    /// True once a second: the frame about to be published carries the heartbeat.
    pub fn take_heartbeat(&mut self) -> bool {
        std::mem::take(&mut self.heartbeat_due)
    }

    /// Once a second has passed: sets the gauges and rates and starts a new second.
    pub fn update(&mut self, now: Instant, metrics: &Metrics) {
        let elapsed = now - self.start;
        if elapsed < Duration::from_secs(1) {
            return;
        }
        let seconds = elapsed.as_secs_f64();
        let steps_per_second = self.steps as f64 / seconds;
        set_f64(&metrics.steps_per_second, steps_per_second);
        let mean = if self.steps > 0 {
            self.nanos as f64 * 1e-9 / self.steps as f64
        } else {
            0.0
        };
        set_f64(&metrics.step_seconds_recent, mean);
        let rates = ServerRates {
            steps_per_second: Some(steps_per_second),
            frames_per_second: Some(self.ticks as f64 / seconds),
        };
        *self = StepGauges {
            rates,
            heartbeat_due: true,
            ..StepGauges::starting(now)
        };
    }
}
