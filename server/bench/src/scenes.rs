//! The scenes' numbers, shared by both systems so that each is built from the same values.
//! Lengths in metres, times in seconds, volumes in mL.

/// The cup of scenes 1-3: a cylinder, radius 4 cm, height 10 cm (502.65 mL brim-full).
pub const CUP_RADIUS_M: f64 = 0.04;
pub const CUP_HEIGHT_M: f64 = 0.10;
/// Pourlab's cylinder is a prism on a regular polygon. 64 sides (256 faces) miss the circle's
/// area by 0.16 %, and put the cup above liquid's exact-kernel face limit, so that its level
/// budget alone decides between the exact kernel and a table.
pub const CUP_SEGMENTS: u32 = 64;

pub const GRAVITY_M_PER_S2: f64 = 9.81;

/// Scenes 1 and 4: the full vessel tilted from upright at `TILT_RATE_DEG_PER_S` to its final
/// angle, then held there for `TILT_HOLD_S` so that the volume can settle. 15°/s is slow
/// enough that the liquid nearly keeps up with the closed form, fast enough that salva's runs
/// stay within minutes.
pub const TILT_RATE_DEG_PER_S: f64 = 15.0;
pub const TILT_FINAL_DEG: f64 = 90.0;
pub const TILT_DURATION_S: f64 = TILT_FINAL_DEG / TILT_RATE_DEG_PER_S;
pub const TILT_HOLD_S: f64 = 2.0;

/// The tilt angle (degrees) at time `t` of a tilt that stops at `final_deg`.
pub fn tilt_deg(t: f64, final_deg: f64) -> f64 {
    (TILT_RATE_DEG_PER_S * t).clamp(0.0, final_deg)
}

/// The cup's nominal cavity as a profile of (radius, height) points, bottom to top.
pub fn cup_profile() -> Vec<(f64, f64)> {
    vec![(CUP_RADIUS_M, 0.0), (CUP_RADIUS_M, CUP_HEIGHT_M)]
}

/// Scene 4: a bottle (cylindrical body, conical shoulder, cylindrical neck), full, tilted to
/// 120°, mouth 30° below the horizontal: what stays is the pool that the shoulder dams in the
/// body, below the neck's lowest point.
pub const BOTTLE_BODY_RADIUS_M: f64 = 0.04;
pub const BOTTLE_BODY_HEIGHT_M: f64 = 0.10;
pub const BOTTLE_SHOULDER_HEIGHT_M: f64 = 0.015;
pub const BOTTLE_NECK_RADIUS_M: f64 = 0.012;
pub const BOTTLE_NECK_HEIGHT_M: f64 = 0.04;
pub const BOTTLE_FINAL_DEG: f64 = 120.0;
pub const BOTTLE_TILT_DURATION_S: f64 = BOTTLE_FINAL_DEG / TILT_RATE_DEG_PER_S;

/// The bottle's nominal cavity, (radius, height) bottom to top.
pub fn bottle_profile() -> Vec<(f64, f64)> {
    let shoulder = BOTTLE_BODY_HEIGHT_M + BOTTLE_SHOULDER_HEIGHT_M;
    vec![
        (BOTTLE_BODY_RADIUS_M, 0.0),
        (BOTTLE_BODY_RADIUS_M, BOTTLE_BODY_HEIGHT_M),
        (BOTTLE_NECK_RADIUS_M, shoulder),
        (BOTTLE_NECK_RADIUS_M, shoulder + BOTTLE_NECK_HEIGHT_M),
    ]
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
