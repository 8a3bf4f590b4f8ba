//! Smoothing a tracked pose at the world's rate: samples come at tens of Hz with jitter, the
//! world steps at 1 kHz. Every step the pose moves a fixed fraction of the way to the latest
//! sample (first-order low-pass, time constant `tau`): position by linear interpolation,
//! orientation by slerp. A new sample never makes the pose jump, and a step moves at most
//! `alpha` of the distance left. Pure arithmetic in step time, so a replay repeats it exactly.

use liquid::Pose;

/// Time constant of the default smoothing: 40 ms lag on a steady motion, noise above ~4 Hz
/// damped (hand motion when pouring is slower than that).
pub const DEFAULT_TAU_S: f64 = 0.040;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Smoother {
    pose: Pose,
    target: Pose,
    alpha: f64,
}

impl Smoother {
    /// Starts at `from` (where the container is) heading for `target`; `tau_s` = 0 follows
    /// samples as they come.
    pub fn new(from: Pose, target: Pose, tau_s: f64, dt_s: f64) -> Smoother {
        let alpha = if tau_s > 0.0 {
            1.0 - (-dt_s / tau_s).exp()
        } else {
            1.0
        };
        Smoother {
            pose: from,
            target,
            alpha,
        }
    }

    pub fn set_target(&mut self, target: Pose) {
        self.target = target;
    }

    /// The fraction of the remaining distance one step covers.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// One world step: the pose to set.
    pub fn advance(&mut self) -> Pose {
        let a = self.alpha;
        self.pose = Pose::new(
            self.pose.position.lerp(self.target.position, a),
            self.pose
                .orientation
                .slerp(self.target.orientation, a)
                .normalize(),
        );
        self.pose
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DQuat, DVec3};

    /// A small deterministic generator (no dependency): uniform in [-1, 1].
    struct Noise(u64);
    impl Noise {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    fn jittery(noise: &mut Noise) -> Pose {
        let p = DVec3::new(0.15, 0.1, 0.0)
            + 0.005 * DVec3::new(noise.next(), noise.next(), noise.next());
        let q = DQuat::from_rotation_x(0.05 * noise.next())
            * DQuat::from_rotation_z(0.05 * noise.next());
        Pose::new(p, q)
    }

    /// 60 Hz samples with ±5 mm and ±3° of jitter into a 1 kHz world: each step moves the
    /// pose by no more than `alpha` of the jitter's span, and the pose's spread is a small
    /// part of the samples' spread.
    #[test]
    fn jittery_samples_give_a_bounded_change_per_step_and_a_calmer_pose() {
        let mut noise = Noise(0x9e37_79b9_7f4a_7c15);
        let dt = 0.001;
        let first = jittery(&mut noise);
        let mut s = Smoother::new(first, first, DEFAULT_TAU_S, dt);
        let mut previous = first;
        let (mut max_step, mut max_turn) = (0.0f64, 0.0f64);
        let mut outputs = Vec::new();
        let mut inputs = Vec::new();
        for step in 0..5000 {
            if step % 17 == 0 {
                let t = jittery(&mut noise);
                inputs.push(t.position.x);
                s.set_target(t);
            }
            let pose = s.advance();
            max_step = max_step.max((pose.position - previous.position).length());
            max_turn = max_turn.max(pose.orientation.angle_between(previous.orientation));
            if step >= 1000 {
                outputs.push(pose.position.x);
            }
            previous = pose;
        }
        // The farthest two samples can be apart: the diagonal of the 10 mm cube, 0.1 rad.
        let span = 0.010 * 3f64.sqrt();
        assert!(
            max_step <= s.alpha() * span + 1e-12,
            "{max_step} > {}",
            s.alpha() * span
        );
        assert!(max_turn <= s.alpha() * 0.2 + 1e-9, "{max_turn}");
        let spread = |v: &[f64]| {
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
        };
        let (calm, raw) = (spread(&outputs), spread(&inputs));
        assert!(calm < 0.6 * raw, "smoothed spread {calm} vs samples {raw}");
    }

    #[test]
    fn a_still_target_is_reached_and_zero_tau_follows_at_once() {
        let from = Pose::IDENTITY;
        let to = Pose::new(DVec3::new(0.1, 0.0, 0.0), DQuat::from_rotation_z(1.0));
        let mut s = Smoother::new(from, to, DEFAULT_TAU_S, 0.001);
        let mut pose = from;
        for _ in 0..1000 {
            pose = s.advance();
        }
        assert!((pose.position - to.position).length() < 1e-9);
        let mut now = Smoother::new(from, to, 0.0, 0.001);
        assert_eq!(now.advance(), to);
    }
}
