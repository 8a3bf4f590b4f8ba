//! A controller's poses in step time: a pose from the controller holding a container
//! (WebSocket `pose`) or from `PUT /api/containers/ID/pose` is not applied in one step but
//! reached over one input interval, linearly (position by interpolation, orientation by
//! slerp), from wherever the container is. A controller's 60 Hz drag into the 1 kHz world
//! then moves the container at the drag's speed instead of all of it in one step of ~16, and
//! the smoothing adds at most one input interval of latency. A pose whose glide would still
//! be faster than the world's teleport speed is set in one step: the world teleports it
//! (it hands no speed to the liquid). Pure arithmetic on step counts, which the recording
//! stamps, so a replay glides exactly as the session did. Knows no thread and no clock.

use liquid::Pose;

/// How long a pose takes when there was no pose just before it (the first of a drag, a
/// single `PUT`): one interval of a controller at its fastest (60 Hz).
pub const FIRST_INTERVAL_S: f64 = 1.0 / 60.0;
/// The longest gap between two poses that still counts as one motion (a sender at 10 Hz or
/// faster); a pose after a longer gap starts a new one and takes `FIRST_INTERVAL_S`.
pub const LONGEST_INTERVAL_S: f64 = 0.1;

/// One container's glide towards the last pose it was sent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Glide {
    from: Pose,
    to: Pose,
    /// Steps the glide takes from `from` to `to`, and steps taken.
    steps: u64,
    taken: u64,
    /// The world step at which the last pose arrived, `None` before the first.
    last_input_step: Option<u64>,
}

impl Glide {
    /// At rest at `at`.
    pub fn at_rest(at: Pose) -> Glide {
        Glide {
            from: at,
            to: at,
            steps: 0,
            taken: 0,
            last_input_step: None,
        }
    }

    /// A new pose `to` arrives at world step `step`, with the container at `now`: glide there
    /// over the steps since the previous pose (`FIRST_INTERVAL_S` for the first of a motion),
    /// or in one step when `too_fast(first step's pose)` says the glide would be a teleport
    /// anyway. Regular poses are then followed at their own speed, one interval behind.
    pub fn retarget(
        &mut self,
        now: Pose,
        to: Pose,
        step: u64,
        dt: f64,
        too_fast: impl Fn(Pose) -> bool,
    ) {
        let longest = steps_in(LONGEST_INTERVAL_S, dt);
        let steps = match self.last_input_step.map(|last| step.saturating_sub(last)) {
            Some(since) if since <= longest => since.max(1),
            _ => steps_in(FIRST_INTERVAL_S, dt),
        };
        self.from = now;
        self.to = to;
        self.taken = 0;
        self.last_input_step = Some(step);
        self.steps = if too_fast(self.pose_at(1, steps)) {
            1
        } else {
            steps
        };
    }

    /// The last pose it was sent: where it ends.
    pub fn target(&self) -> Pose {
        self.to
    }

    /// The pose for the next step, `None` once the last pose is reached (the container stays).
    pub fn advance(&mut self) -> Option<Pose> {
        if self.taken >= self.steps {
            return None;
        }
        self.taken += 1;
        Some(self.pose_at(self.taken, self.steps))
    }

    fn pose_at(&self, taken: u64, steps: u64) -> Pose {
        if taken >= steps {
            return self.to;
        }
        let f = taken as f64 / steps as f64;
        Pose::new(
            self.from.position.lerp(self.to.position, f),
            self.from
                .orientation
                .slerp(self.to.orientation, f)
                .normalize(),
        )
    }
}

/// Whole steps in `seconds`, at least one.
fn steps_in(seconds: f64, dt: f64) -> u64 {
    ((seconds / dt).round() as u64).max(1)
}

#[cfg(test)]
mod tests {
    use glam::{DQuat, DVec3};

    use super::*;

    const DT: f64 = 0.001;

    fn at(x: f64) -> Pose {
        Pose::new(DVec3::new(x, 0.2, 0.0), DQuat::IDENTITY)
    }

    /// A 60 Hz drag at 1.2 m/s: after the first pose, each step moves 1.2 mm (the drag's
    /// speed), never the whole 20 mm of a sample, and the container is at each sample one
    /// input interval after it arrived.
    #[test]
    fn a_sixty_hertz_drag_moves_at_the_drags_speed_with_one_interval_of_latency() {
        let mut glide = Glide::at_rest(at(0.0));
        let mut pose = at(0.0);
        let mut fastest: f64 = 0.0;
        for sample in 1..=30u64 {
            let step = sample * 17;
            let target = at(0.0204 * sample as f64);
            glide.retarget(pose, target, step, DT, |_| false);
            for _ in 0..17 {
                let next = glide.advance().unwrap_or(pose);
                let speed = (next.position - pose.position).length() / DT;
                if sample > 1 {
                    fastest = fastest.max(speed);
                }
                pose = next;
            }
            assert_eq!(pose, target, "reached one interval after it arrived");
        }
        assert!((fastest - 1.2).abs() < 0.01 * 1.2, "{fastest} m/s");
    }

    #[test]
    fn a_single_pose_takes_one_sixtieth_of_a_second_and_a_teleport_one_step() {
        let mut glide = Glide::at_rest(at(0.0));
        glide.retarget(at(0.0), at(0.1), 5, DT, |_| false);
        let steps = std::iter::from_fn(|| glide.advance()).count();
        assert_eq!(steps, 17);
        glide.retarget(at(0.1), at(5.0), 10_000, DT, |_| true);
        assert_eq!(glide.advance(), Some(at(5.0)));
        assert_eq!(glide.advance(), None);
    }

    #[test]
    fn a_slow_sender_is_followed_over_its_interval_and_a_pose_after_a_pause_starts_afresh() {
        let mut glide = Glide::at_rest(at(0.0));
        glide.retarget(at(0.0), at(0.01), 0, DT, |_| false);
        while glide.advance().is_some() {}
        glide.retarget(at(0.01), at(0.02), 100, DT, |_| false);
        assert_eq!(std::iter::from_fn(|| glide.advance()).count(), 100);
        glide.retarget(at(0.02), at(0.03), 5_000, DT, |_| false);
        assert_eq!(std::iter::from_fn(|| glide.advance()).count(), 17);
    }
}
