//! Who moves each container: one `Control` per container, so that only one thing moves it at
//! a time by construction (a keyframe path, a controller's grab, a placed pose's glide, or a
//! tracker station). Owns
//! the rules of control: what each control sets before a step, when a grab or a tracker
//! lapses (wall time), what a released container does (it settles upright), and which inputs
//! a control refuses. Knows no world and no thread: `apply` changes controls, `clock` runs them.

use std::time::{Duration, Instant};

use glam::{DQuat, DVec3};
use liquid::Pose;

use super::glide::Glide;
use super::input::SimError;
use crate::path::Path;
use crate::tracker::smooth::Smoother;

/// A grab lapses after this long without a message from its holder.
pub const GRAB_TIMEOUT: Duration = Duration::from_secs(5);
/// A container lets go of the tracker after this long (wall time) without a sample for it,
/// whatever the driver says: "tracker stopped" can be lost on a full queue, and a tracker
/// that streams nothing for the station is not moving it. Recorded as `tracker_lost`, so a
/// replay lets go at the same step.
pub const TRACKER_SILENCE: Duration = Duration::from_millis(500);

/// A released container turns back upright at this rate (degrees of tilt per simulated second):
/// a glass put down mid-pour stands up again in about half a second, slowly enough that the
/// turn hands its liquid no more speed than a hand would.
pub const SETTLE_DEG_PER_S: f64 = 180.0;
/// A release tilted less than this (degrees) leaves the container as it is: it is upright.
pub const SETTLE_MIN_DEG: f64 = 0.5;

/// What moves one container.
#[derive(Clone)]
pub(super) enum Control {
    /// Nothing: it stays where it was last put.
    Free,
    /// Gliding to (or resting at) the last pose the API or a released controller gave it.
    Placed(Glide),
    /// A keyframe path, until it ends.
    Path(Path),
    /// A controller holds it and sends its poses, which it glides to.
    Held(Hold),
    /// It follows a tracker station.
    Tracked(Follow),
}

#[derive(Clone, Copy)]
pub(super) struct Hold {
    pub slot: u16,
    pub last_heard: Instant,
    pub glide: Glide,
}

/// A container following a tracker station.
#[derive(Clone, Copy)]
pub(super) struct Follow {
    pub station: u8,
    pub smoother: Smoother,
    /// When the driver read the newest sample, until a step has used it (live only).
    pub received: Option<Instant>,
    /// When the newest sample arrived here (wall time; live only: see `TRACKER_SILENCE`).
    pub last_sample: Instant,
}

/// The pose a control sets for the next step.
pub(super) enum Move {
    /// Along a path (checked when it was accepted: a movable container, finite poses).
    Path(Pose),
    /// Gliding to a controller's or the API's pose (checked when it arrived).
    Glide(Pose),
    /// Towards the tracker's target, smoothed; `received`: when the driver read the sample
    /// this step is the first to use (live only), for the latency histogram.
    Tracker {
        pose: Pose,
        received: Option<Instant>,
    },
}

/// Why a control lets go by itself (live only: a replay lets go where the recording says).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Lapse {
    /// The holder sent nothing for `GRAB_TIMEOUT`.
    Grab { slot: u16 },
    /// The station sent nothing for `TRACKER_SILENCE`.
    Tracker { station: u8 },
}

impl Control {
    /// The controller slot holding it.
    pub fn holder(&self) -> Option<u16> {
        match self {
            Control::Held(h) => Some(h.slot),
            _ => None,
        }
    }

    /// When its keyframe path ends (simulated seconds).
    pub fn path_until(&self) -> Option<f64> {
        match self {
            Control::Path(p) => Some(p.end_time()),
            _ => None,
        }
    }

    /// The tracker station it follows.
    pub fn station(&self) -> Option<u8> {
        match self {
            Control::Tracked(f) => Some(f.station),
            _ => None,
        }
    }

    /// The pose for the step that ends at `next_t`, if this control sets one. A path that
    /// reaches its end with this step leaves the container free.
    pub fn advance(&mut self, next_t: f64) -> Option<Move> {
        match self {
            Control::Tracked(f) => Some(Move::Tracker {
                pose: f.smoother.advance(),
                received: f.received.take(),
            }),
            Control::Path(path) => {
                let pose = path.pose_at(next_t);
                if next_t >= path.end_time() {
                    *self = Control::Free;
                }
                Some(Move::Path(pose))
            }
            Control::Held(Hold { glide, .. }) | Control::Placed(glide) => {
                glide.advance().map(Move::Glide)
            }
            Control::Free => None,
        }
    }

    /// Whether it has lapsed by `now`.
    pub fn lapsed(&self, now: Instant) -> Option<Lapse> {
        match self {
            Control::Held(h) if now - h.last_heard > GRAB_TIMEOUT => {
                Some(Lapse::Grab { slot: h.slot })
            }
            Control::Tracked(f)
                if now.saturating_duration_since(f.last_sample) > TRACKER_SILENCE =>
            {
                Some(Lapse::Tracker { station: f.station })
            }
            _ => None,
        }
    }

    /// A message from controller `slot` keeps its grab alive.
    pub fn touch(&mut self, slot: u16, now: Instant) {
        if let Control::Held(h) = self
            && h.slot == slot
        {
            h.last_heard = now;
        }
    }

    /// The tracker sample just followed was read by the driver at `received`: the next step
    /// measures the latency from there.
    pub fn note_received(&mut self, received: Instant) {
        if let Control::Tracked(f) = self {
            f.received = Some(received);
        }
    }

    /// Refuses other inputs for `container` while the tracker moves it.
    pub fn refuse_if_tracked(&self, container: &str) -> Result<(), SimError> {
        match self.station() {
            Some(station) => Err(SimError::Tracked {
                container: container.to_string(),
                station,
            }),
            None => Ok(()),
        }
    }

    /// The glide a new pose for the container continues: the holder's, or the last placed
    /// pose's (`None` for any other control).
    pub fn glide_mut(&mut self) -> Option<&mut Glide> {
        match self {
            Control::Held(h) => Some(&mut h.glide),
            Control::Placed(glide) => Some(glide),
            _ => None,
        }
    }

    /// Refuses a path for `container` while a controller holds it.
    pub fn refuse_if_held(&self, container: &str) -> Result<(), SimError> {
        match self.holder() {
            Some(by) => Err(SimError::Held {
                container: container.to_string(),
                by,
            }),
            None => Ok(()),
        }
    }
}

/// What a container does when its holder lets go (a `release`, or a grab that lapsed) at
/// simulated time `now`, standing at `current`: it reaches the holder's last pose and turns
/// upright about its own origin, keeping its heading, along a path of `SETTLE_DEG_PER_S`. A
/// container released upright just reaches the last pose. It stays where it was let go of
/// otherwise (in the air too): the world has no collisions to set it down on a table or on
/// another container, and lowering it through them would be worse than leaving it.
pub(super) fn released(hold: Hold, now: f64, current: Pose) -> Control {
    let last = hold.glide.target();
    let upright = Pose::new(last.position, heading(last.orientation));
    let tilt = tilt_deg(last.orientation);
    if tilt < SETTLE_MIN_DEG {
        return Control::Placed(hold.glide);
    }
    // Measured from where it is now, so the path's speed is the settling rate whatever part of
    // the last pose's glide was still to go.
    let seconds = tilt_deg(current.orientation).max(tilt) / SETTLE_DEG_PER_S;
    Control::Path(Path::new(now, current, &[(seconds, upright)]))
}

/// The angle (degrees) between a pose's up and the world's up.
fn tilt_deg(orientation: DQuat) -> f64 {
    (orientation * DVec3::Y)
        .angle_between(DVec3::Y)
        .to_degrees()
}

/// The turn about the world's vertical within `orientation` (its twist about up), which an
/// upright container keeps; identity for a container upside down, which has no heading.
fn heading(orientation: DQuat) -> DQuat {
    let twist = DQuat::from_xyzw(0.0, orientation.y, 0.0, orientation.w);
    if twist.length_squared() < 1e-12 {
        DQuat::IDENTITY
    } else {
        twist.normalize()
    }
}

/// A pose the smoother and the world can take: finite, with a quaternion that normalises.
pub(super) fn usable_target(p: &Pose) -> bool {
    p.position.is_finite() && p.orientation.is_finite() && p.orientation.length() > 1e-6
}

#[cfg(test)]
mod tests {
    use glam::{DQuat, DVec3};

    use super::*;

    fn pose(x: f64) -> Pose {
        Pose::new(DVec3::new(x, 0.2, 0.0), DQuat::IDENTITY)
    }

    #[test]
    fn a_path_sets_its_poses_and_frees_the_container_at_its_end() {
        let path = Path::new(0.0, pose(0.0), &[(0.002, pose(0.1))]);
        let mut control = Control::Path(path);
        assert!(matches!(control.advance(0.001), Some(Move::Path(_))));
        assert_eq!(control.path_until(), Some(0.002));
        let Some(Move::Path(last)) = control.advance(0.002) else {
            panic!("the last step still moves it")
        };
        assert_eq!(last, pose(0.1));
        assert!(matches!(control, Control::Free));
        assert!(control.advance(0.003).is_none());
    }

    fn hold_at(target: Pose) -> Hold {
        let mut glide = Glide::at_rest(target);
        glide.retarget(target, target, 0, 0.001, |_| false);
        Hold {
            slot: 0,
            last_heard: Instant::now(),
            glide,
        }
    }

    #[test]
    fn a_container_released_tilted_turns_upright_keeping_its_place_and_heading() {
        let heading = DQuat::from_rotation_y(0.7);
        let tilted = Pose::new(
            DVec3::new(0.1, 0.3, -0.05),
            DQuat::from_rotation_z(90f64.to_radians()) * heading,
        );
        let mut control = released(hold_at(tilted), 2.0, tilted);
        assert_eq!(control.path_until(), Some(2.0 + 90.0 / SETTLE_DEG_PER_S));
        let Some(Move::Path(halfway)) = control.advance(2.25) else {
            panic!("a path")
        };
        assert!((tilt_deg(halfway.orientation) - 45.0).abs() < 1.0);
        let Some(Move::Path(end)) = control.advance(2.5) else {
            panic!("a path to the end")
        };
        assert!(matches!(control, Control::Free), "free once upright");
        assert!(tilt_deg(end.orientation) < 1e-9, "upright");
        assert!(
            end.position.distance(tilted.position) < 1e-12,
            "where it was let go of"
        );
        assert!(
            end.orientation.angle_between(heading) < 1e-9,
            "its heading kept"
        );
    }

    #[test]
    fn a_container_released_upright_stays_and_one_upside_down_turns_over() {
        let upright = Pose::new(DVec3::new(0.0, 0.2, 0.0), DQuat::from_rotation_y(1.0));
        assert!(matches!(
            released(hold_at(upright), 0.0, upright),
            Control::Placed(_)
        ));
        let upside_down = Pose::new(DVec3::ZERO, DQuat::from_rotation_x(std::f64::consts::PI));
        let mut control = released(hold_at(upside_down), 0.0, upside_down);
        assert_eq!(control.path_until(), Some(180.0 / SETTLE_DEG_PER_S));
        let Some(Move::Path(end)) = control.advance(1.0) else {
            panic!("a path")
        };
        assert!(tilt_deg(end.orientation) < 1e-9);
    }

    #[test]
    fn grabs_and_trackers_lapse_after_their_silences() {
        let t0 = Instant::now();
        let mut held = Control::Held(Hold {
            slot: 3,
            last_heard: t0,
            glide: Glide::at_rest(pose(0.0)),
        });
        assert_eq!(held.lapsed(t0 + GRAB_TIMEOUT), None);
        held.touch(4, t0 + GRAB_TIMEOUT);
        assert_eq!(
            held.lapsed(t0 + GRAB_TIMEOUT * 2),
            Some(Lapse::Grab { slot: 3 }),
            "another controller's message does not keep it"
        );
        held.touch(3, t0 + GRAB_TIMEOUT);
        assert_eq!(held.lapsed(t0 + GRAB_TIMEOUT * 2), None);
        let tracked = Control::Tracked(Follow {
            station: 2,
            smoother: Smoother::new(pose(0.0), pose(0.1), 0.04, 0.001),
            received: None,
            last_sample: t0,
        });
        assert_eq!(tracked.lapsed(t0 + TRACKER_SILENCE), None);
        assert_eq!(
            tracked.lapsed(t0 + TRACKER_SILENCE * 2),
            Some(Lapse::Tracker { station: 2 })
        );
        assert_eq!(
            tracked.refuse_if_tracked("cup"),
            Err(SimError::Tracked {
                container: "cup".into(),
                station: 2
            })
        );
        assert_eq!(held.refuse_if_tracked("cup"), Ok(()));
    }
}
