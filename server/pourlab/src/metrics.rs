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
    /// Tracker samples applied by the sim thread, and their delay from the driver's read.
    pub tracker_samples_applied_total: AtomicU64,
    pub tracker_latency_nanos_total: AtomicU64,
    pub tracker_latency_nanos_max: AtomicU64,
    /// Tracker samples for a container the scene does not have (or that is fixed).
    pub tracker_samples_unbound_total: AtomicU64,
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
            "pourlab_tracker_latency_seconds_total",
            "counter",
            "Summed delay from the driver's read to the sim thread applying the sample.",
            c(&self.tracker_latency_nanos_total) * 1e-9,
        );
        line(
            "pourlab_tracker_latency_seconds_max",
            "gauge",
            "Longest delay from the driver's read to the sim thread applying a sample.",
            c(&self.tracker_latency_nanos_max) * 1e-9,
        );
        line(
            "pourlab_tracker_samples_unbound_total",
            "counter",
            "Tracker samples for a container the scene lacks or cannot move.",
            c(&self.tracker_samples_unbound_total),
        );
        out
    }
}
