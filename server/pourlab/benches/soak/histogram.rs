//! A lock-free histogram of durations that every client records into and the sampler empties.

use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::time::Duration;

/// Durations in 0.1 ms buckets up to 2 s (the last bucket holds everything longer), read
/// and emptied once per interval.
pub struct Histogram {
    buckets: Vec<AtomicU64>,
    max_us: AtomicU64,
}

const BUCKET_US: u64 = 100;
const BUCKETS: usize = 20_000;

impl Histogram {
    pub fn new() -> Histogram {
        Histogram {
            buckets: (0..BUCKETS).map(|_| AtomicU64::new(0)).collect(),
            max_us: AtomicU64::new(0),
        }
    }

    pub fn record(&self, d: Duration) {
        let us = d.as_micros() as u64;
        let i = ((us / BUCKET_US) as usize).min(BUCKETS - 1);
        self.buckets[i].fetch_add(1, Relaxed);
        self.max_us.fetch_max(us, Relaxed);
    }

    /// (count, p50 ms, p99 ms, max ms) since the last call, which empties it.
    pub fn take(&self) -> (u64, f64, f64, f64) {
        let counts: Vec<u64> = self.buckets.iter().map(|b| b.swap(0, Relaxed)).collect();
        let max = self.max_us.swap(0, Relaxed) as f64 / 1e3;
        let n: u64 = counts.iter().sum();
        let quantile = |q: f64| {
            let rank = (q * n as f64).ceil().max(1.0) as u64;
            let mut seen = 0;
            for (i, c) in counts.iter().enumerate() {
                seen += c;
                if seen >= rank {
                    // The bucket's upper edge: never reads better than it was.
                    return ((i as u64 + 1) * BUCKET_US) as f64 / 1e3;
                }
            }
            f64::NAN
        };
        if n == 0 {
            return (0, f64::NAN, f64::NAN, f64::NAN);
        }
        (n, quantile(0.5), quantile(0.99), max)
    }
}
