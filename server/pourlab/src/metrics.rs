//! Counters and gauges shared by the sim thread and the sockets, rendered in the Prometheus
//! text format at `GET /metrics`. Owns the numbers only: everyone else just bumps them.

use std::fmt::Write;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

#[derive(Debug, Default)]
pub struct Metrics {
    pub steps_total: AtomicU64,
    /// Summed wall time of `World::step` (ns).
    pub step_nanos_total: AtomicU64,
    /// Steps the fixed-rate loop skipped because it was too far behind (bounded catch-up).
    pub steps_dropped_total: AtomicU64,
    /// Steps per second and mean step time over the last second, as f64 bits.
    pub steps_per_second: AtomicU64,
    pub step_seconds_recent: AtomicU64,
    pub frames_published_total: AtomicU64,
    pub frames_sent_total: AtomicU64,
    /// Frames a client never received because a newer one replaced it (latest wins).
    pub frames_dropped_total: AtomicU64,
    /// Full frames (every particle in flight) sent to new or lagging clients.
    pub frames_resync_total: AtomicU64,
    pub bytes_out_total: AtomicU64,
    pub clients: AtomicU64,
    pub controllers: AtomicU64,
    /// Sockets closed for breaking a limit (clients, message size, rate, too slow).
    pub clients_refused_total: AtomicU64,
    pub inputs_refused_busy_total: AtomicU64,
    /// Tracker samples applied by the sim thread.
    pub tracker_samples_applied_total: AtomicU64,
    /// From the driver's read of a record to the first world step that moves towards it.
    pub tracker_latency: Histogram,
    /// Tracker samples for a container the scene does not have, that is fixed, or that
    /// follows another station.
    pub tracker_samples_unbound_total: AtomicU64,
    /// Tracker samples whose calibrated target was not a finite pose (dropped).
    pub tracker_samples_not_finite_total: AtomicU64,
    /// Recorded inputs the world refused during a replay (each is also logged).
    pub replay_inputs_refused_total: AtomicU64,
    /// 1 while a scene is being built (one at a time), else 0.
    pub scene_build_running: AtomicU64,
    /// Scene builds refused because another was running.
    pub scene_builds_refused_busy_total: AtomicU64,
}

/// Upper bounds (s) of the latency histogram's buckets; one more bucket takes the rest.
pub const LATENCY_BUCKETS_S: [f64; 12] = [
    50e-6, 100e-6, 200e-6, 500e-6, 1e-3, 2e-3, 5e-3, 10e-3, 20e-3, 50e-3, 100e-3, 1.0,
];

/// A Prometheus histogram of durations, bumped with atomics only.
#[derive(Debug, Default)]
pub struct Histogram {
    buckets: [AtomicU64; LATENCY_BUCKETS_S.len() + 1],
    count: AtomicU64,
    sum_nanos: AtomicU64,
    max_nanos: AtomicU64,
}

impl Histogram {
    pub fn observe(&self, d: std::time::Duration) {
        let s = d.as_secs_f64();
        let i = LATENCY_BUCKETS_S
            .iter()
            .position(|&b| s <= b)
            .unwrap_or(LATENCY_BUCKETS_S.len());
        self.buckets[i].fetch_add(1, Relaxed);
        let nanos = d.as_nanos() as u64;
        self.count.fetch_add(1, Relaxed);
        self.sum_nanos.fetch_add(nanos, Relaxed);
        self.max_nanos.fetch_max(nanos, Relaxed);
    }

    pub fn count(&self) -> u64 {
        self.count.load(Relaxed)
    }

    /// Mean and longest, in seconds (0 before the first observation).
    pub fn mean_and_max_s(&self) -> (f64, f64) {
        let n = self.count();
        let mean = if n > 0 {
            self.sum_nanos.load(Relaxed) as f64 * 1e-9 / n as f64
        } else {
            0.0
        };
        (mean, self.max_nanos.load(Relaxed) as f64 * 1e-9)
    }

    fn render(&self, out: &mut String, name: &str, help: &str) {
        let _ = writeln!(out, "# HELP {name} {help}\n# TYPE {name} histogram");
        let mut cumulative = 0;
        for (i, b) in self.buckets.iter().enumerate() {
            cumulative += b.load(Relaxed);
            match LATENCY_BUCKETS_S.get(i) {
                Some(le) => {
                    let _ = writeln!(out, "{name}_bucket{{le=\"{le}\"}} {cumulative}");
                }
                None => {
                    let _ = writeln!(out, "{name}_bucket{{le=\"+Inf\"}} {cumulative}");
                }
            }
        }
        let _ = writeln!(
            out,
            "{name}_sum {}\n{name}_count {}",
            self.sum_nanos.load(Relaxed) as f64 * 1e-9,
            self.count()
        );
    }
}

pub fn set_f64(cell: &AtomicU64, v: f64) {
    cell.store(v.to_bits(), Relaxed);
}

fn get_f64(cell: &AtomicU64) -> f64 {
    f64::from_bits(cell.load(Relaxed))
}

impl Metrics {
    pub fn render(&self) -> String {
        let mut out = String::new();
        let mut line = |name: &str, kind: &str, help: &str, value: f64| {
            let _ = writeln!(
                out,
                "# HELP {name} {help}\n# TYPE {name} {kind}\n{name} {value}"
            );
        };
        let c = |a: &AtomicU64| a.load(Relaxed) as f64;
        line(
            "pourlab_steps_total",
            "counter",
            "World steps run.",
            c(&self.steps_total),
        );
        line(
            "pourlab_step_seconds_total",
            "counter",
            "Wall time spent in World::step.",
            c(&self.step_nanos_total) * 1e-9,
        );
        line(
            "pourlab_step_seconds",
            "gauge",
            "Mean wall time of one step over the last second.",
            get_f64(&self.step_seconds_recent),
        );
        line(
            "pourlab_steps_per_second",
            "gauge",
            "Steps run in the last second.",
            get_f64(&self.steps_per_second),
        );
        line(
            "pourlab_steps_dropped_total",
            "counter",
            "Steps skipped by the bounded catch-up when the loop fell behind.",
            c(&self.steps_dropped_total),
        );
        line(
            "pourlab_frames_published_total",
            "counter",
            "Frames encoded by the sim thread.",
            c(&self.frames_published_total),
        );
        line(
            "pourlab_frames_sent_total",
            "counter",
            "Frames sent to clients.",
            c(&self.frames_sent_total),
        );
        line(
            "pourlab_frames_dropped_total",
            "counter",
            "Frames clients skipped because a newer one replaced them.",
            c(&self.frames_dropped_total),
        );
        line(
            "pourlab_frames_resync_total",
            "counter",
            "Full frames sent to new or lagging clients.",
            c(&self.frames_resync_total),
        );
        line(
            "pourlab_bytes_out_total",
            "counter",
            "WebSocket bytes sent.",
            c(&self.bytes_out_total),
        );
        line(
            "pourlab_clients",
            "gauge",
            "Connected WebSocket clients.",
            c(&self.clients),
        );
        line(
            "pourlab_controllers",
            "gauge",
            "Connected controllers.",
            c(&self.controllers),
        );
        line(
            "pourlab_clients_refused_total",
            "counter",
            "Sockets closed for breaking a limit.",
            c(&self.clients_refused_total),
        );
        line(
            "pourlab_inputs_refused_busy_total",
            "counter",
            "Inputs refused because the sim input queue was full.",
            c(&self.inputs_refused_busy_total),
        );
        line(
            "pourlab_tracker_samples_applied_total",
            "counter",
            "Tracker samples applied to the world.",
            c(&self.tracker_samples_applied_total),
        );
        line(
            "pourlab_tracker_samples_unbound_total",
            "counter",
            "Tracker samples for a container the scene lacks, cannot move or another station moves.",
            c(&self.tracker_samples_unbound_total),
        );
        line(
            "pourlab_tracker_samples_not_finite_total",
            "counter",
            "Tracker samples dropped because their calibrated target was not a finite pose.",
            c(&self.tracker_samples_not_finite_total),
        );
        line(
            "pourlab_replay_inputs_refused_total",
            "counter",
            "Recorded inputs the world refused during a replay: it may differ from the session.",
            c(&self.replay_inputs_refused_total),
        );
        line(
            "pourlab_scene_build_running",
            "gauge",
            "1 while a scene is being built (one at a time).",
            c(&self.scene_build_running),
        );
        line(
            "pourlab_scene_builds_refused_busy_total",
            "counter",
            "Scene builds refused (503 busy) because another was running.",
            c(&self.scene_builds_refused_busy_total),
        );
        self.tracker_latency.render(
            &mut out,
            "pourlab_tracker_latency_seconds",
            "From the driver's read of a tracker record to the first world step moving to it.",
        );
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn the_latency_histogram_counts_cumulatively() {
        let h = Histogram::default();
        for us in [30, 70, 70, 900, 5_000_000] {
            h.observe(Duration::from_micros(us));
        }
        let mut out = String::new();
        h.render(&mut out, "x", "help");
        assert!(out.contains("x_bucket{le=\"0.00005\"} 1\n"), "{out}");
        assert!(out.contains("x_bucket{le=\"0.0001\"} 3\n"), "{out}");
        assert!(out.contains("x_bucket{le=\"0.001\"} 4\n"), "{out}");
        assert!(out.contains("x_bucket{le=\"1\"} 4\n"), "{out}");
        assert!(out.contains("x_bucket{le=\"+Inf\"} 5\n"), "{out}");
        assert!(out.contains("x_count 5\n"), "{out}");
        let (mean, max) = h.mean_and_max_s();
        assert!(
            (max - 5.0).abs() < 1e-9 && (mean - 1.000_214).abs() < 1e-6,
            "{mean} {max}"
        );
    }
}
