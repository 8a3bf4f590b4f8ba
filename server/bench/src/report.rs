//! What a run measured (a volume trace and its wall time), the three figures drawn from it
//! (cost of a simulated second, error, time to settle), and the markdown table.

/// How long a volume must stay in its settling band, at the end of a run, to count as settled.
pub const SETTLED_FOR_S: f64 = 0.5;

/// One system at one setting on one scene.
#[derive(Clone, Debug)]
pub struct Run {
    pub scene: &'static str,
    pub system: &'static str,
    pub setting: String,
    /// Wall seconds per simulated second: stepping only, scene building excluded.
    pub cost: f64,
    /// The error in mL, and as a percentage of the scene's reference volume.
    pub error_ml: f64,
    pub error_pct: f64,
    /// Seconds after the driving stopped until the volume stayed in its settling band;
    /// `None` when it was still moving at the end of the run.
    pub settle_s: Option<f64>,
    pub note: String,
}

/// Volume against time, sampled every few steps, with the wall time the stepping took.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    pub times: Vec<f64>,
    pub volumes_ml: Vec<f64>,
    pub wall_s: f64,
    pub simulated_s: f64,
}

impl Trace {
    pub fn push(&mut self, t: f64, volume_ml: f64) {
        self.times.push(t);
        self.volumes_ml.push(volume_ml);
    }

    pub fn cost(&self) -> f64 {
        self.wall_s / self.simulated_s
    }

    pub fn last_ml(&self) -> f64 {
        self.volumes_ml.last().copied().unwrap_or(0.0)
    }

    /// The largest |V(t) - reference(t)| over the samples.
    pub fn max_error_ml(&self, reference: impl Fn(f64) -> f64) -> f64 {
        self.times
            .iter()
            .zip(&self.volumes_ml)
            .map(|(&t, &v)| (v - reference(t)).abs())
            .fold(0.0, f64::max)
    }

    /// Seconds after `driven_until` until the volume stays within `band_ml` of its final value.
    /// A run whose volume left that band in its last `SETTLED_FOR_S` has not settled: a slow
    /// drain would otherwise pass for settled just before the end.
    pub fn settle_s(&self, driven_until: f64, band_ml: f64) -> Option<f64> {
        let last = self.last_ml();
        let end = self.times.last().copied().unwrap_or(0.0);
        let last_out = self
            .times
            .iter()
            .zip(&self.volumes_ml)
            .filter(|&(_, &v)| (v - last).abs() > band_ml)
            .map(|(&t, _)| t)
            .fold(f64::NEG_INFINITY, f64::max);
        if last_out > end - SETTLED_FOR_S + 1e-9 {
            return None;
        }
        Some((last_out - driven_until).max(0.0))
    }
}

fn format_settle(settle: Option<f64>) -> String {
    match settle {
        Some(s) => format!("{s:.2}"),
        None => "not settled".into(),
    }
}

/// The table printed at the end and checked into `docs/benchmarks.md`.
pub fn markdown_table(runs: &[Run]) -> String {
    let mut out = String::from(
        "| # | scene | system | setting | wall s per simulated s | error mL | error % | settles after (s) | note |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for (i, run) in runs.iter().enumerate() {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {:.2e} | {:.2} | {:.3} | {} | {} |\n",
            i + 1,
            run.scene,
            run.system,
            run.setting,
            run.cost,
            run.error_ml,
            run.error_pct,
            format_settle(run.settle_s),
            run.note
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(volumes: &[f64]) -> Trace {
        let mut trace = Trace::default();
        for (i, &v) in volumes.iter().enumerate() {
            trace.push(i as f64 * 0.1, v);
        }
        trace
    }

    #[test]
    fn settling_is_measured_from_the_end_of_driving() {
        let t = trace(&[10.0, 8.0, 5.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0]);
        // Last sample outside ±0.5 of 1.0 is at t = 0.3; driving ended at 0.1.
        let settle = t.settle_s(0.1, 0.5).unwrap();
        assert!((settle - 0.2).abs() < 1e-12);
        assert_eq!(t.settle_s(0.5, 0.5), Some(0.0));
        assert_eq!(trace(&[1.0, 1.0, 1.0, 5.0, 1.0]).settle_s(0.0, 0.5), None);
        // Out of the band 0.4 s before the end: within the last SETTLED_FOR_S.
        let late = trace(&[1.0, 1.0, 1.0, 1.0, 5.0, 1.0, 1.0, 1.0, 1.0]);
        assert_eq!(late.settle_s(0.0, 0.5), None);
    }
}
