//! A container's pose as a file or request gives it (`PoseJson`) and its conversion to
//! `liquid::Pose`. Owns what only JSON can get wrong about a pose: an orientation given
//! twice, a quaternion that cannot be normalised, and a position out of reach (beyond
//! [`MAX_LENGTH_M`]; the model checks only that a pose is finite).

use glam::{DQuat, DVec3};
use liquid::Pose;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// The largest length or coordinate a scene or a request may give, in metres: the tracker
/// calibration's bound. A world is a bench metres across; beyond this floating-point maths
/// loses the millimetres the model works in, and a path through 1e308 would freeze its
/// container instead of moving it.
pub const MAX_LENGTH_M: f64 = 1e3;

/// A pose: `position` plus either `orientation` (a quaternion `[x, y, z, w]`, normalised on
/// input) or `tilt_deg` (the thesis's θ, φ, ψ in degrees). Neither means upright.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PoseJson {
    #[schema(min_items = 3, max_items = 3)]
    pub position: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(min_items = 4, max_items = 4)]
    pub orientation: Option<[f64; 4]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tilt_deg: Option<TiltJson>,
}

/// The thesis's tilt: φ about the container's x axis, then θ about z; ψ spins it about its
/// own axis first. Degrees.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TiltJson {
    #[serde(default)]
    pub theta: f64,
    #[serde(default)]
    pub phi: f64,
    #[serde(default)]
    pub psi: f64,
}

/// Why a pose cannot be given to the model: the field at fault and what is wrong with it.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseError {
    /// The path of the field (`pose`, `keyframes[2].orientation`, `containers[0].pose`).
    pub field: String,
    pub fault: PoseFault,
}

/// What is wrong with a pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PoseFault {
    /// Both `orientation` and `tilt_deg` were given.
    TwoOrientations,
    /// The quaternion's length is zero, tiny or not finite: it cannot be normalised.
    NotNormalisable { length: f64 },
    /// A position component that is not finite or is beyond ±[`MAX_LENGTH_M`].
    OutOfReach { value: f64 },
}

impl std::fmt::Display for PoseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let field = &self.field;
        match self.fault {
            PoseFault::TwoOrientations => {
                write!(f, "{field}: give either orientation or tilt_deg, not both")
            }
            PoseFault::NotNormalisable { length } => write!(
                f,
                "{field}: a quaternion [x, y, z, w] of finite, non-zero length is needed \
                 (got length {length})"
            ),
            PoseFault::OutOfReach { value } => write!(
                f,
                "{field}: every component must be finite and within ±{MAX_LENGTH_M} m \
                 (got {value:?})"
            ),
        }
    }
}

impl std::error::Error for PoseError {}

/// A unit quaternion from `[x, y, z, w]`; refuses what cannot be normalised.
fn unit_quaternion(field: String, q: [f64; 4]) -> Result<DQuat, PoseError> {
    let q = DQuat::from_array(q);
    let length = q.length();
    if !q.is_finite() || !length.is_finite() || length < 1e-6 {
        return Err(PoseError {
            field,
            fault: PoseFault::NotNormalisable { length },
        });
    }
    Ok(q / length)
}

impl PoseJson {
    /// The model's pose; `field` is this pose's path, for errors.
    pub fn to_pose(&self, field: &str) -> Result<Pose, PoseError> {
        if let Some(&value) = self.position.iter().find(|v| !within_reach(**v)) {
            return Err(PoseError {
                field: format!("{field}.position"),
                fault: PoseFault::OutOfReach { value },
            });
        }
        let position = DVec3::from_array(self.position);
        match (self.orientation, self.tilt_deg) {
            (Some(_), Some(_)) => Err(PoseError {
                field: field.to_string(),
                fault: PoseFault::TwoOrientations,
            }),
            (Some(q), None) => Ok(Pose::new(
                position,
                unit_quaternion(format!("{field}.orientation"), q)?,
            )),
            (None, Some(t)) => Ok(Pose::from_tilt_deg(position, t.theta, t.phi, t.psi)),
            (None, None) => Ok(Pose::new(position, DQuat::IDENTITY)),
        }
    }
}

/// A length or coordinate a scene or request may give: finite, within ±[`MAX_LENGTH_M`].
pub fn within_reach(value: f64) -> bool {
    value.is_finite() && value.abs() <= MAX_LENGTH_M
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_quaternion_is_refused_and_others_normalised() {
        let pose = |q: [f64; 4]| PoseJson {
            position: [0.0; 3],
            orientation: Some(q),
            tilt_deg: None,
        };
        let error = pose([0.0; 4]).to_pose("p").unwrap_err();
        assert_eq!(error.field, "p.orientation");
        assert!(error.to_string().starts_with("p.orientation:"), "{error}");
        let q = pose([0.0, 0.0, 0.0, 2.0]).to_pose("p").unwrap().orientation;
        assert!((q.length() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_position_beyond_a_kilometre_is_refused() {
        let pose = |x: f64| PoseJson {
            position: [0.0, x, 0.0],
            orientation: None,
            tilt_deg: None,
        };
        assert!(pose(-MAX_LENGTH_M).to_pose("p").is_ok());
        for x in [1e308, -1000.5, f64::INFINITY] {
            let error = pose(x).to_pose("keyframes[1]").unwrap_err();
            assert_eq!(error.field, "keyframes[1].position");
            assert_eq!(error.fault, PoseFault::OutOfReach { value: x });
        }
    }

    #[test]
    fn tilt_goes_through_the_models_convention() {
        let json = PoseJson {
            position: [1.0, 2.0, 3.0],
            orientation: None,
            tilt_deg: Some(TiltJson {
                theta: 30.0,
                phi: 10.0,
                psi: 5.0,
            }),
        };
        let expected = Pose::from_tilt_deg(DVec3::new(1.0, 2.0, 3.0), 30.0, 10.0, 5.0);
        assert_eq!(json.to_pose("p").unwrap(), expected);
    }
}
