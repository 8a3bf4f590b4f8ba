//! Keyframed container paths: positions by a Catmull-Rom (Hermite) spline with tangents
//! from the neighbouring keyframes, orientations by slerp. Times are simulated seconds, so
//! a path pauses with the world and replays the same under `/api/sim/step`.
//! Owns interpolation only; the sim thread asks it for a pose each step.

use glam::DVec3;
use liquid::Pose;

/// More keyframes than any hand-written script needs, few enough to bound memory per request.
pub const MAX_KEYFRAMES: usize = 1000;

/// A path may not end further away than a day of simulated time.
pub const MAX_DURATION_S: f64 = 86_400.0;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Keyframe {
    /// Absolute simulated time (s).
    pub t: f64,
    pub pose: Pose,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    keys: Vec<Keyframe>,
}

impl Path {
    /// `keys` are `(seconds from now, pose)`, checked by the caller to be finite and strictly
    /// increasing from ≥ 0. If the first is later than now, the path starts from `current`.
    pub fn new(now: f64, current: Pose, keys: &[(f64, Pose)]) -> Path {
        let mut out = Vec::with_capacity(keys.len() + 1);
        if keys.first().is_none_or(|(t, _)| *t > 0.0) {
            out.push(Keyframe {
                t: now,
                pose: current,
            });
        }
        out.extend(keys.iter().map(|(t, pose)| Keyframe {
            t: now + t,
            pose: *pose,
        }));
        Path { keys: out }
    }

    pub fn end_time(&self) -> f64 {
        self.keys.last().map_or(0.0, |k| k.t)
    }

    /// The pose at simulated time `t` (held at the ends).
    pub fn pose_at(&self, t: f64) -> Pose {
        let k = &self.keys;
        let last = k.len() - 1;
        if t <= k[0].t {
            return k[0].pose;
        }
        if t >= k[last].t {
            return k[last].pose;
        }
        let i = k.partition_point(|key| key.t <= t) - 1;
        let (a, b) = (k[i], k[i + 1]);
        let span = b.t - a.t;
        let u = (t - a.t) / span;
        let tangent = |j: usize| -> DVec3 {
            let (prev, next) = (k[j.saturating_sub(1)], k[(j + 1).min(last)]);
            if next.t > prev.t {
                (next.pose.position - prev.pose.position) / (next.t - prev.t) * span
            } else {
                DVec3::ZERO
            }
        };
        let (m0, m1) = (tangent(i), tangent(i + 1));
        let (u2, u3) = (u * u, u * u * u);
        let position = (2.0 * u3 - 3.0 * u2 + 1.0) * a.pose.position
            + (u3 - 2.0 * u2 + u) * m0
            + (-2.0 * u3 + 3.0 * u2) * b.pose.position
            + (u3 - u2) * m1;
        let orientation = a.pose.orientation.slerp(b.pose.orientation, u).normalize();
        Pose::new(position, orientation)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DQuat;

    fn at(x: f64) -> Pose {
        Pose::new(DVec3::new(x, 0.0, 0.0), DQuat::IDENTITY)
    }

    #[test]
    fn passes_through_every_keyframe_and_holds_the_ends() {
        let path = Path::new(
            10.0,
            at(0.0),
            &[(1.0, at(1.0)), (2.0, at(5.0)), (4.0, at(2.0))],
        );
        for (t, x) in [
            (10.0, 0.0),
            (11.0, 1.0),
            (12.0, 5.0),
            (14.0, 2.0),
            (9.0, 0.0),
            (99.0, 2.0),
        ] {
            assert!((path.pose_at(t).position.x - x).abs() < 1e-12, "t={t}");
        }
        assert_eq!(path.end_time(), 14.0);
    }

    #[test]
    fn evenly_spaced_collinear_keys_move_at_constant_speed() {
        let path = Path::new(
            0.0,
            at(0.0),
            &[(1.0, at(1.0)), (2.0, at(2.0)), (3.0, at(3.0))],
        );
        assert!((path.pose_at(1.5).position.x - 1.5).abs() < 1e-12);
    }

    #[test]
    fn orientation_is_slerped() {
        let turned = Pose::new(DVec3::ZERO, DQuat::from_rotation_z(1.0));
        let path = Path::new(0.0, at(0.0), &[(2.0, turned)]);
        let (axis, angle) = path.pose_at(1.0).orientation.to_axis_angle();
        assert!((angle - 0.5).abs() < 1e-9 && (axis.z - 1.0).abs() < 1e-9);
    }

    #[test]
    fn a_first_key_at_zero_replaces_the_current_pose() {
        let path = Path::new(5.0, at(9.0), &[(0.0, at(1.0)), (1.0, at(2.0))]);
        assert_eq!(path.pose_at(5.0).position.x, 1.0);
    }
}
