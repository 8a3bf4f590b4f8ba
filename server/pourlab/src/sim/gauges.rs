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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_are_measuring_for_the_first_second_then_come_with_a_heartbeat() {
        let start = Instant::now();
        let metrics = Metrics::default();
        let mut g = StepGauges::starting(start);
        for _ in 0..3 {
            g.add_step(1000);
        }
        g.add_tick();
        g.add_tick();
        g.update(start + Duration::from_millis(500), &metrics);
        assert_eq!(g.rates(), ServerRates::default(), "measuring");
        assert!(!g.take_heartbeat());
        g.update(start + Duration::from_secs(2), &metrics);
        assert_eq!(
            g.rates(),
            ServerRates {
                steps_per_second: Some(1.5),
                frames_per_second: Some(1.0),
            }
        );
        assert!(g.take_heartbeat());
        assert!(!g.take_heartbeat(), "once a second");
        g.update(start + Duration::from_secs(3), &metrics);
        assert_eq!(g.rates().steps_per_second, Some(0.0), "no steps: paused");
    }
}
