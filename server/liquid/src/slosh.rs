//! Sloshing (docs/model.md, "Sloshing"): the swinging-liquid model. A container's surface
//! normal swings relative to gravity as a damped oscillator driven by the container's
//! acceleration, at the natural frequency of the first sloshing mode of the liquid in it.
//! Owns the oscillator's state and the frequencies from the free surface's shape; reads
//! the container's velocity and surface, and must not touch its liquid, its pose or its rules
//! (the container turns the normal into F, V_m and the level).

use glam::{DQuat, DVec2, DVec3};

/// The damping ratio ζ of the swing when a scene gives none: the first mode of water in a
/// hand-sized cup loses most of a swing in a couple of seconds (a few periods of 0.2-0.4 s),
/// which is ζ ≈ 0.05; viscous boundary-layer damping alone would be an order less.
pub const DEFAULT_DAMPING_RATIO: f64 = 0.05;

/// The swing's bound, as the tangent of the tilt (45°): a plane tilted further would stand
/// against the walls of any cup, and it keeps a teleport or a tracker's glitch from tipping
/// the surface over.
pub const MAX_TILT_TAN: f64 = 1.0;

/// First root of J₁′: the first antisymmetric mode of an upright cylinder (ω² = g ξ/R tanh(ξ h/R)).
const CYLINDER_XI: f64 = 1.8412;

/// A swing below this (tangent, and tangent per step) has died out: it snaps to rest, so a
/// container at rest stops costing a level solve.
const REST_TILT: f64 = 1e-9;

/// The frequency is found again once the container has turned, or its surface swung, by more
/// than this (rad) since it was last found, or its liquid changed by this fraction: ω changes
/// with them slowly, and finding it is a pass over the mesh.
const OMEGA_STALE: f64 = 0.01;

/// One container's swing: the horizontal components (world x, z) of the surface normal's
/// tangent of tilt, `n ∝ (s.x, 1, s.y)`, and their rates.
#[derive(Clone, Debug)]
pub(crate) struct Slosh {
    /// False: the surface stays level (the scene turned sloshing off for it).
    pub on: bool,
    damping_ratio: f64,
    tilt: DVec2,
    rate: DVec2,
    /// World velocity of the liquid's rough centre over the last step.
    velocity_before: DVec3,
    /// The last frequency found and what it was found at.
    omega: Option<FoundOmega>,
}

/// A natural frequency and the container's orientation, surface normal (its frame) and
/// liquid it was found for.
#[derive(Clone, Copy, Debug)]
struct FoundOmega {
    orientation: DQuat,
    up_local: DVec3,
    volume_ml: f64,
    omega: DVec2,
}

impl Slosh {
    pub(crate) fn new(on: bool, damping_ratio: f64) -> Slosh {
        Slosh {
            on,
            damping_ratio,
            tilt: DVec2::ZERO,
            rate: DVec2::ZERO,
            velocity_before: DVec3::ZERO,
            omega: None,
        }
    }

    /// The swing's tilt and rate (what a level group that merges hands on, `group_slosh`).
    pub(crate) fn swing_state(&self) -> (DVec2, DVec2) {
        (self.tilt, self.rate)
    }

    /// Takes over the tilt and rate handed on by a merge; the frequency is found again.
    pub(crate) fn hand_on(&mut self, tilt: DVec2, rate: DVec2) {
        self.tilt = tilt;
        self.rate = rate;
        self.omega = None;
    }

    /// Whether nothing can drive or move the swing in a step in which the container did not
    /// move: at rest, and at rest in the step before (so its velocity stays zero).
    pub(crate) fn settled(&self) -> bool {
        self.tilt == DVec2::ZERO && self.rate == DVec2::ZERO && self.velocity_before == DVec3::ZERO
    }

    /// The frequency last found, while the container's orientation, its surface normal (in
    /// its frame) and its liquid are near what it was found at; else `find` finds it again.
    pub(crate) fn omega(
        &mut self,
        orientation: DQuat,
        up_local: DVec3,
        volume_ml: f64,
        find: impl FnOnce() -> DVec2,
    ) -> DVec2 {
        let fresh = self.omega.filter(|f| {
            f.orientation.angle_between(orientation) <= OMEGA_STALE
                && f.up_local.angle_between(up_local) <= OMEGA_STALE
                && (f.volume_ml - volume_ml).abs() <= OMEGA_STALE * f.volume_ml
        });
        if let Some(found) = fresh {
            return found.omega;
        }
        let omega = find();
        self.omega = Some(FoundOmega {
            orientation,
            up_local,
            volume_ml,
            omega,
        });
        omega
    }

    /// The world surface normal; exactly `Y` at rest.
    pub(crate) fn normal(&self) -> DVec3 {
        if self.tilt == DVec2::ZERO {
            return DVec3::Y;
        }
        DVec3::new(self.tilt.x, 1.0, self.tilt.y).normalize()
    }

    /// Whether the swing is at rest and nothing drives it: the container's velocity is the
    /// last step's (no acceleration) and the surface is level.
    pub(crate) fn is_quiet(&self, velocity: DVec3) -> bool {
        self.tilt == DVec2::ZERO && self.rate == DVec2::ZERO && velocity == self.velocity_before
    }

    /// Stops the swing (the container is dipped, or hosts one: dipping measures along
    /// gravity) and forgets the velocity, so that the swing starts again from rest.
    pub(crate) fn hold(&mut self, velocity: DVec3) -> bool {
        let was_swung = self.tilt != DVec2::ZERO;
        self.tilt = DVec2::ZERO;
        self.rate = DVec2::ZERO;
        self.velocity_before = velocity;
        was_swung
    }

    /// Advances the swing over one step `dt` in which the liquid's rough centre moved at
    /// `velocity`, with `omega` the natural frequency along world x and z and `gravity` |g|.
    /// Returns whether the normal changed.
    ///
    /// In the container's frame the liquid feels gravity minus the acceleration a, whose
    /// level surface has, linearised, `s_eq = a_h / g`; the normal follows it as
    /// `s'' + 2 ζ ω s' + ω² (s − s_eq) = 0` (semi-implicit Euler: at ω Δt ≈ 0.02 the period is
    /// right to 10⁻⁴).
    pub(crate) fn advance(&mut self, velocity: DVec3, omega: DVec2, gravity: f64, dt: f64) -> bool {
        let acceleration = (velocity - self.velocity_before) / dt;
        self.velocity_before = velocity;
        // Linear in a: with the vertical part in the divisor (`g + a_y`), the one-step jolts
        // of a hand's 60 Hz poses (a twist moves the liquid down as well as across) kicked
        // the surface to its bound and emptied a cup tipped to 70°.
        let level = DVec2::new(acceleration.x, acceleration.z) / gravity;
        let before = self.tilt;
        let omega2 = omega * omega;
        let force = -2.0 * self.damping_ratio * omega * self.rate - omega2 * (self.tilt - level);
        self.rate += dt * force;
        self.tilt += dt * self.rate;
        let tan = self.tilt.length();
        if !tan.is_finite() {
            self.tilt = DVec2::ZERO;
            self.rate = DVec2::ZERO;
        } else if tan > MAX_TILT_TAN {
            let outward = self.tilt / tan;
            self.tilt = outward * MAX_TILT_TAN;
            self.rate -= outward * self.rate.dot(outward).max(0.0);
        }
        let at_rest = self.tilt.length() < REST_TILT
            && self.rate.length() * dt < REST_TILT
            && level.length() < REST_TILT;
        if at_rest {
            self.tilt = DVec2::ZERO;
            self.rate = DVec2::ZERO;
        }
        self.tilt != before
    }
}

/// A free surface's widths along world x and z and its area seen from above (m²): the
/// section `up · p = h` of a convex mesh (`vertices` and `triangles` in the container's frame,
/// `orientation` turning it to the world). One pass over the faces and no sort: each face the
/// plane crosses holds one edge of the section, from where the plane enters it to where it
/// leaves, and half the sum of the edges' cross products along `up` is the area whatever their
/// order.
pub(crate) fn surface_shape(
    vertices: &[DVec3],
    triangles: &[[u32; 3]],
    up: DVec3,
    h: f64,
    orientation: DQuat,
) -> (DVec2, f64) {
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    let mut twice_area = 0.0;
    for tri in triangles {
        let p = tri.map(|i| vertices[i as usize]);
        let d = p.map(|x| up.dot(x) - h);
        let (mut enter, mut leave) = (None, None);
        for k in 0..3 {
            let j = (k + 1) % 3;
            let crossing = || p[k] + (p[j] - p[k]) * (d[k] / (d[k] - d[j]));
            if d[k] <= 0.0 && d[j] > 0.0 {
                leave = Some(crossing());
            } else if d[k] > 0.0 && d[j] <= 0.0 {
                enter = Some(crossing());
            }
        }
        let (Some(a), Some(b)) = (enter, leave) else {
            continue;
        };
        twice_area += up.dot(a.cross(b));
        for q in [a, b] {
            let w = orientation * q;
            lo = lo.min(DVec2::new(w.x, w.z));
            hi = hi.max(DVec2::new(w.x, w.z));
        }
    }
    let seen_from_above = (orientation * up).y.abs();
    (
        (hi - lo).max(DVec2::ZERO),
        0.5 * twice_area.abs() * seen_from_above,
    )
}

/// The first mode's natural frequency (rad/s) along world x and z of liquid of `volume_m3`
/// under a free surface of `width` along world x and z and `area` seen from above, under
/// gravity `gravity` ([`surface_shape`] gives both).
///
/// The surface's widths W along x and z and its area A give the mean depth h = V / A and the
/// fill f = A / (W_x W_z) of its bounding rectangle, from which the mode's wavenumber k = λ/W:
/// λ = π for a rectangle (f = 1, the rectangular tank's `ω² = π g/L tanh(π h/L)`) and
/// λ = 2ξ for a circle (f = π/4, the cylinder's `ω² = g ξ/R tanh(ξ h/R)`), linear in f between
/// and held at the ends beyond; then `ω² = g k tanh(k h)`.
pub(crate) fn surface_frequency(width: DVec2, area: f64, volume_m3: f64, gravity: f64) -> DVec2 {
    if volume_m3 <= 0.0 || area <= 0.0 || width.x <= 0.0 || width.y <= 0.0 {
        return DVec2::ZERO;
    }
    let depth = volume_m3 / area;
    let fill = area / (width.x * width.y);
    let circle = std::f64::consts::FRAC_PI_4;
    let towards_circle = ((1.0 - fill) / (1.0 - circle)).clamp(0.0, 1.0);
    let lambda = std::f64::consts::PI + (2.0 * CYLINDER_XI - std::f64::consts::PI) * towards_circle;
    let k = DVec2::splat(lambda) / width;
    DVec2::new(
        (gravity * k.x * (k.x * depth).tanh()).sqrt(),
        (gravity * k.y * (k.y * depth).tanh()).sqrt(),
    )
}

/// The natural frequency (rad/s) of liquid of `volume_ml` whose free surfaces, in separate
/// arms of one level group (a U-tube), add up to `surface_area_m2`: the column's
/// `ω² = 2 g / L` with L = V / a the column's length in a tube of section a, written for any
/// arms as `ω² = g ΣA / V` (equal to it for two arms of one section).
pub(crate) fn column_frequency(surface_area_m2: f64, volume_m3: f64, gravity: f64) -> DVec2 {
    if volume_m3 <= 0.0 || surface_area_m2 <= 0.0 {
        return DVec2::ZERO;
    }
    DVec2::splat((gravity * surface_area_m2 / volume_m3).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An upright n-sided prism of `radius` and height 1, its faces outward.
    fn prism(radius: f64, n: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let ring = |y: f64| {
            (0..n).map(move |i| {
                let a = std::f64::consts::TAU * f64::from(i) / f64::from(n);
                DVec3::new(radius * a.cos(), y, radius * a.sin())
            })
        };
        let vertices: Vec<DVec3> = ring(0.0).chain(ring(1.0)).collect();
        let mut triangles = Vec::new();
        for i in 0..n {
            let j = (i + 1) % n;
            triangles.push([i, n + j, j]);
            triangles.push([i, n + i, n + j]);
        }
        (vertices, triangles)
    }

    #[test]
    fn a_circle_gives_the_cylinder_formula_and_a_rectangle_the_tank_formula() {
        let (g, r, h) = (9.81, 0.04, 0.05);
        let (vertices, triangles) = prism(r, 256);
        let (width, area) = surface_shape(&vertices, &triangles, DVec3::Y, 0.3, DQuat::IDENTITY);
        let circle = std::f64::consts::PI * r * r;
        assert!((area / circle - 1.0).abs() < 1e-3, "{area} vs {circle}");
        assert!((width.x / (2.0 * r) - 1.0).abs() < 1e-9 && width.y <= 2.0 * r);
        let omega = surface_frequency(width, area, area * h, g);
        let expected = (g * CYLINDER_XI / r * (CYLINDER_XI * h / r).tanh()).sqrt();
        assert!(
            (omega.x / expected - 1.0).abs() < 2e-3,
            "{omega} vs {expected}"
        );
        let (l, w) = (0.2, 0.1);
        let omega = surface_frequency(DVec2::new(l, w), l * w, l * w * h, g);
        let pi = std::f64::consts::PI;
        let along_l = (pi * g / l * (pi * h / l).tanh()).sqrt();
        let along_w = (pi * g / w * (pi * h / w).tanh()).sqrt();
        assert!((omega.x / along_l - 1.0).abs() < 1e-12);
        assert!((omega.y / along_w - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_turned_surface_is_measured_in_the_world() {
        let (vertices, triangles) = prism(0.05, 64);
        let turn = DQuat::from_rotation_z(0.3);
        let (width, area) = surface_shape(&vertices, &triangles, DVec3::Y, 0.5, turn);
        let (level_width, level_area) =
            surface_shape(&vertices, &triangles, DVec3::Y, 0.5, DQuat::IDENTITY);
        assert!((area / (level_area * 0.3f64.cos()) - 1.0).abs() < 1e-12);
        assert!((width.x / (level_width.x * 0.3f64.cos()) - 1.0).abs() < 1e-12);
        assert!((width.y / level_width.y - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_swing_is_bounded_and_finite_whatever_the_kick() {
        let mut slosh = Slosh::new(true, DEFAULT_DAMPING_RATIO);
        let omega = DVec2::splat(20.0);
        for v in [1e3, -1e6, f64::MAX, 0.0] {
            slosh.advance(DVec3::new(v, v, -v), omega, 9.81, 1e-3);
            let n = slosh.normal();
            assert!(n.is_finite() && n.y >= (0.5f64).sqrt() - 1e-12, "{n}");
        }
    }

    #[test]
    fn a_swing_dies_out_to_exactly_level() {
        let mut slosh = Slosh::new(true, 0.2);
        slosh.advance(DVec3::X * 0.5, DVec2::splat(20.0), 9.81, 1e-3);
        assert_ne!(slosh.normal(), DVec3::Y);
        for _ in 0..20_000 {
            slosh.advance(DVec3::X * 0.5, DVec2::splat(20.0), 9.81, 1e-3);
        }
        assert_eq!(slosh.normal(), DVec3::Y);
        assert!(slosh.is_quiet(DVec3::X * 0.5));
    }
}
