//! Where the emulated receivers are over time: the built-in pour, a still pose, or a pose
//! file. Positions in metres in the source frame (X forward, Y right, Z down); no IO except
//! reading the pose file once.
//!
//! Pose file: one pose per line, `t x y z qw qx qy qz` separated by spaces: time in seconds
//! (strictly increasing, the first usually 0), position in metres, unit quaternion (scalar
//! first; it is normalised on load). Blank lines and lines starting with `#` are skipped.
//! Poses are interpolated linearly (position) and by nlerp (orientation), and the script
//! loops after its last time.

use std::fmt;
use std::path::Path;

use crate::pose::{self, Quat};

/// A position in metres and an orientation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub position: [f64; 3],
    pub orientation: Quat,
}

/// A keyed, looping motion.
#[derive(Clone, Debug, PartialEq)]
pub struct Script {
    keys: Vec<(f64, Pose)>,
}

/// How the emulated receiver moves.
#[derive(Clone, Debug, PartialEq)]
pub enum Motion {
    /// The built-in pour: a cup rests, is lifted, carried, tilted to pour, set back; 10 s loop.
    Pour,
    /// One pose for ever.
    Still(Pose),
    /// A pose file.
    Script(Script),
}

/// Station 2, when enabled, is a fixed reference receiver at this pose (beside the source).
pub const STATION2: Pose = Pose {
    position: [0.25, 0.20, 0.05],
    orientation: pose::IDENTITY,
};

impl Motion {
    /// The pose of `station` at `t` seconds since the emulator started.
    pub fn pose(&self, station: u8, t: f64) -> Pose {
        if station == 2 {
            return STATION2;
        }
        match self {
            Motion::Pour => pour().at(t),
            Motion::Still(p) => *p,
            Motion::Script(s) => s.at(t),
        }
    }
}

/// The pour keyframes: (time, position, roll in degrees about the source's X axis).
fn pour() -> Script {
    const REST: [f64; 3] = [0.30, -0.10, 0.05];
    const LIFTED: [f64; 3] = [0.30, -0.10, -0.10];
    const OVER: [f64; 3] = [0.30, 0.10, -0.15];
    let keys = [
        (0.0, REST, 0.0),
        (1.0, REST, 0.0),
        (2.0, LIFTED, 0.0),
        (3.5, OVER, 0.0),
        (5.0, OVER, 110.0),
        (6.0, OVER, 110.0),
        (6.8, OVER, 0.0),
        (8.0, LIFTED, 0.0),
        (9.0, REST, 0.0),
        (10.0, REST, 0.0),
    ];
    Script {
        keys: keys
            .iter()
            .map(|&(t, position, roll)| {
                let orientation = pose::quat_from_euler_deg([0.0, 0.0, roll]);
                (
                    t,
                    Pose {
                        position,
                        orientation,
                    },
                )
            })
            .collect(),
    }
}

impl Script {
    /// A script from keys sorted by strictly increasing time (at least one).
    pub fn new(keys: Vec<(f64, Pose)>) -> Option<Self> {
        let ok = !keys.is_empty()
            && keys.iter().all(|(t, _)| t.is_finite())
            && keys.windows(2).all(|w| w[0].0 < w[1].0);
        ok.then_some(Script { keys })
    }

    /// Parses a pose file's text.
    pub fn parse(text: &str) -> Result<Self, PoseFileError> {
        let mut keys = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let bad = |reason: &str| PoseFileError::Line(i + 1, reason.to_string());
            let v: Vec<f64> = line
                .split_whitespace()
                .map(str::parse)
                .collect::<Result<_, _>>()
                .map_err(|_| bad("not a number"))?;
            if v.len() != 8 || v.iter().any(|x| !x.is_finite()) {
                return Err(bad("expected 8 finite numbers: t x y z qw qx qy qz"));
            }
            if keys.last().is_some_and(|&(t, _)| v[0] <= t) {
                return Err(bad("time must increase"));
            }
            let orientation = pose::normalize([v[4], v[5], v[6], v[7]]);
            keys.push((
                v[0],
                Pose {
                    position: [v[1], v[2], v[3]],
                    orientation,
                },
            ));
        }
        Script::new(keys).ok_or(PoseFileError::Empty)
    }

    /// Reads and parses a pose file.
    pub fn load(path: &Path) -> Result<Self, PoseFileError> {
        let text = std::fs::read_to_string(path).map_err(|e| PoseFileError::Io(e.to_string()))?;
        Script::parse(&text)
    }

    /// The pose at `t`, looping over the script's span.
    pub fn at(&self, t: f64) -> Pose {
        let (first, last) = (self.keys[0].0, self.keys[self.keys.len() - 1].0);
        let span = last - first;
        let t = if span > 0.0 && t.is_finite() {
            first + (t - first).rem_euclid(span)
        } else {
            first
        };
        let i = self
            .keys
            .partition_point(|(k, _)| *k <= t)
            .clamp(1, self.keys.len());
        let (t0, a) = self.keys[i - 1];
        let Some(&(t1, b)) = self.keys.get(i) else {
            return a;
        };
        let u = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        // Smoothstep: the cup eases in and out of each key like a hand does.
        let s = u * u * (3.0 - 2.0 * u);
        let lerp = |x: f64, y: f64| x + (y - x) * s;
        Pose {
            position: [
                lerp(a.position[0], b.position[0]),
                lerp(a.position[1], b.position[1]),
                lerp(a.position[2], b.position[2]),
            ],
            orientation: pose::nlerp(a.orientation, b.orientation, s),
        }
    }
}

/// A pose file that could not be used.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PoseFileError {
    Io(String),
    Line(usize, String),
    Empty,
}

impl fmt::Display for PoseFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PoseFileError::Io(e) => write!(f, "cannot read pose file: {e}"),
            PoseFileError::Line(n, why) => write!(f, "pose file line {n}: {why}"),
            PoseFileError::Empty => write!(f, "pose file has no pose"),
        }
    }
}

impl std::error::Error for PoseFileError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pour_tilts_and_loops() {
        let m = Motion::Pour;
        let tilt = pose::angle_between_deg(m.pose(1, 5.5).orientation, pose::IDENTITY);
        assert!((tilt - 110.0).abs() < 1e-9);
        assert_eq!(m.pose(1, 0.5), m.pose(1, 10.5));
        assert!(m.pose(1, 3.5).position[2] < 0.0, "lifted above the source");
    }

    #[test]
    fn pose_file_interpolates_and_rejects_bad_lines() {
        let s =
            Script::parse("# t x y z qw qx qy qz\n0 0 0 0 1 0 0 0\n\n2 1 0 0 1 0 0 0\n").unwrap();
        assert!((s.at(1.0).position[0] - 0.5).abs() < 1e-12);
        assert!((s.at(3.0).position[0] - 0.5).abs() < 1e-12, "loops");
        assert!(matches!(
            Script::parse("0 0 0"),
            Err(PoseFileError::Line(1, _))
        ));
        assert!(matches!(
            Script::parse("1 0 0 0 1 0 0 0\n1 0 0 0 1 0 0 0"),
            Err(PoseFileError::Line(2, _))
        ));
        assert_eq!(Script::parse("# nothing"), Err(PoseFileError::Empty));
    }
}
