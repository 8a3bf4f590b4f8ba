//! The scenes' numbers, shared by both systems so that each is built from the same values.
//! Lengths in metres, times in seconds, volumes in mL. Scene 4 (a bottle tilted to 120°) waits
//! for concave containers in `liquid`: [`SKIPPED`] says so in the output.

/// The cup of scenes 1-3: a cylinder, radius 4 cm, height 10 cm (502.65 mL brim-full).
pub const CUP_RADIUS_M: f64 = 0.04;
pub const CUP_HEIGHT_M: f64 = 0.10;
/// Pourlab's cylinder is a prism on a regular polygon. 64 sides (256 faces) miss the circle's
/// area by 0.16 %, and put the cup above liquid's exact-kernel face limit, so that its level
/// budget alone decides between the exact kernel and a table.
pub const CUP_SEGMENTS: u32 = 64;

pub const GRAVITY_M_PER_S2: f64 = 9.81;

/// Scene 1: the brim-full cup tilted from upright to `TILT_FINAL_DEG` at a constant rate, then
/// held there so that the volume can settle.
pub const TILT_DURATION_S: f64 = 3.0;
pub const TILT_FINAL_DEG: f64 = 90.0;
pub const TILT_HOLD_S: f64 = 1.0;

/// The tilt angle (degrees) at time `t` of scene 1.
pub fn tilt_deg(t: f64) -> f64 {
    TILT_FINAL_DEG * (t / TILT_DURATION_S).clamp(0.0, 1.0)
}

/// Scene 2: the cup upright and still. Filled to 80 % of its height, not to the brim, so that
/// what is measured is what a solver loses or gains at rest, not a brim-full cup's first
/// ripple over the rim.
pub const STILL_FILL_HEIGHT_M: f64 = 0.08;
pub const STILL_DURATION_S: f64 = 10.0;

/// Scene 3: a tap on the cup's axis, `TAP_DROP_M` above the rim, pouring down at
/// `TAP_SPEED_M_PER_S` for `TAP_ON_S`, then a second more to settle.
pub const TAP_RATE_ML_PER_S: f64 = 60.0;
pub const TAP_ON_S: f64 = 5.0;
pub const TAP_AFTER_S: f64 = 1.0;
pub const TAP_DROP_M: f64 = 0.15;
/// A stream that leaves the nozzle at 1 m/s: salva emits it as layers of particles one
/// particle spacing apart, which needs a speed well above zero.
pub const TAP_SPEED_M_PER_S: f64 = 1.0;

/// The band (fraction of the scene's reference volume) within which a volume counts as settled.
pub const SETTLE_BAND: f64 = 0.01;

pub const SKIPPED: &str = "Scene 4 (a bottle with body and neck tilted to 120°) is skipped: \
    concave containers are not yet in `liquid` (a separate issue).";
