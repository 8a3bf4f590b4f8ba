//! The closed forms that the scenes are measured against.
//!
//! Tilted cylinder (radius r, height H, axis tilted θ from vertical, brim-full so the surface
//! passes through the rim's lowest point). Take x across the cylinder in the tilt plane, with
//! the rim's lowest point at x = -r: the liquid column over x has height H - (x + r) tan θ.
//! - While that is non-negative at x = +r (tan θ ≤ H / 2r, θ ≤ 51.3° for our cup) the mean
//!   column is the one over the axis: V = π r² (H - r tan θ).
//! - Past that the surface crosses the base at x0 = H / tan θ - r and
//!   V = tan θ ∫_{-r}^{x0} 2 √(r² - x²) (x0 - x) dx = tan θ [x0 A(x0) + (2/3)(r² - x0²)^{3/2}],
//!   with A(x0) = x0 √(r² - x0²) + r² asin(x0 / r) + π r² / 2 the base's area left of x0.
//!   At x0 = 0 (tan θ = H / r) this is the hoof, V = (2/3) r² H; at θ = 90° it is 0.
//!
//! Tilted bottle (scene 4): past 90° the liquid left is the pool that the shoulder dams in the
//! body, below the neck's lowest point. The body and shoulder are a convex solid of revolution:
//! each slice across the axis is a disc cut by a straight line, whose area is the disc
//! segment's (the `A` above), so the volume is a 1-D integral along the axis, done by Simpson's
//! rule with 20,000 intervals on each piece of the profile (the tests check it against the
//! cylinder's closed form to 1e-9, and against liquid's exact kernel on a 1,024-sided bottle).

use std::f64::consts::PI;

/// Liquid left in a brim-full cylinder tilted `theta_deg` from upright (m³).
pub fn tilted_cylinder_volume(radius: f64, height: f64, theta_deg: f64) -> f64 {
    if theta_deg <= 0.0 {
        return PI * radius * radius * height;
    }
    if theta_deg >= 90.0 {
        return 0.0;
    }
    let t = theta_deg.to_radians().tan();
    if t <= height / (2.0 * radius) {
        return PI * radius * radius * (height - radius * t);
    }
    // Work from ε = x0 + r = H cot θ, not from x0 = H / tan θ - r: near 90° x0 is -r plus a
    // sliver that the subtraction would lose, and tan θ magnifies whatever is lost.
    let eps =
        (height * theta_deg.to_radians().cos() / theta_deg.to_radians().sin()).min(2.0 * radius);
    let x0 = eps - radius;
    let chord = (eps * (2.0 * radius - eps)).max(0.0).sqrt();
    // asin(x0 / r) + π/2 = acos(1 - ε/r) = 2 asin(√(ε / 2r)), which keeps its digits for small ε.
    let area = x0 * chord + radius * radius * 2.0 * (eps / (2.0 * radius)).sqrt().asin();
    t * (x0 * area + (2.0 / 3.0) * chord.powi(3))
}

/// Time (s) for a stream leaving downwards at `speed` to fall `drop` metres.
pub fn fall_time(drop: f64, speed: f64, gravity: f64) -> f64 {
    ((speed * speed + 2.0 * gravity * drop).sqrt() - speed) / gravity
}

/// Volume (mL) in a cup under a tap of `rate` mL/s that is on for `on_s` seconds, the stream
/// taking `fall_s` to reach the mouth.
pub fn tap_volume_ml(t: f64, rate: f64, on_s: f64, fall_s: f64) -> f64 {
    rate * (t - fall_s).clamp(0.0, on_s)
}

/// Area of the part of a disc of radius `r` where x ≤ `x0`.
fn disc_segment_area(r: f64, x0: f64) -> f64 {
    if x0 <= -r {
        return 0.0;
    }
    if x0 >= r {
        return PI * r * r;
    }
    r * r * (-x0 / r).acos() + x0 * (r * r - x0 * x0).sqrt()
}

/// Volume (m³) of the round solid of revolution `profile` ((radius, height) points bottom to
/// top, a flat base) where `up · p ≤ h`, with `up = (sin θ, cos θ, 0)` in its frame.
pub fn lathe_volume_below(profile: &[(f64, f64)], theta_deg: f64, h: f64) -> f64 {
    let (s, c) = theta_deg.to_radians().sin_cos();
    let slice = |r: f64, y: f64| {
        if s.abs() < 1e-15 {
            if y * c <= h { PI * r * r } else { 0.0 }
        } else {
            // x s + y c ≤ h, for s > 0: x ≤ (h - y c) / s.
            disc_segment_area(r, (h - y * c) / s)
        }
    };
    const N: usize = 20_000;
    profile
        .windows(2)
        .map(|w| {
            let ((r0, y0), (r1, y1)) = (w[0], w[1]);
            let at = |k: usize| {
                let f = k as f64 / N as f64;
                slice(r0 + (r1 - r0) * f, y0 + (y1 - y0) * f)
            };
            let inner: f64 = (1..N)
                .map(|k| if k % 2 == 1 { 4.0 } else { 2.0 } * at(k))
                .sum();
            (y1 - y0) / (3.0 * N as f64) * (at(0) + inner + at(N))
        })
        .sum()
}

/// Liquid (m³) a full bottle keeps once tilted to `theta_deg` past 90°: its body and shoulder
/// (the profile's first three points) below the neck's lowest point.
pub fn bottle_kept_volume(profile: &[(f64, f64)], theta_deg: f64) -> f64 {
    let (s, c) = theta_deg.to_radians().sin_cos();
    let (neck_radius, neck_base) = profile[2];
    // The neck's base circle is lowest at x = -neck_radius.
    let spill = -neck_radius * s + neck_base * c;
    lathe_volume_below(&profile[..3], theta_deg, spill)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;
    use liquid::geometry::shapes::cylinder;
    use std::f64::consts::TAU;

    const R: f64 = 0.04;
    const H: f64 = 0.10;

    /// Relative area a regular `n`-gon misses of its circumscribed circle.
    fn gon_deficit(n: u32) -> f64 {
        1.0 - f64::from(n) * (TAU / f64::from(n)).sin() / TAU
    }

    /// The closed form against liquid's exact kernel on 256- and 1,024-sided prisms, across
    /// both regimes: they must agree to within the polygon's missing area (1e-4 and 6e-6 of
    /// the circle's), and the finer prism must be the closer, as a converging pair should.
    #[test]
    fn tilted_cylinder_matches_the_exact_kernel() {
        let full = PI * R * R * H;
        for theta in [
            0.0, 5.0, 20.0, 40.0, 51.0, 51.4, 55.0, 68.2, 75.0, 85.0, 89.0,
        ] {
            let rad = f64::to_radians(theta);
            // Tilting the cup by θ about z puts world up at (sin θ, cos θ, 0) in its frame.
            let up = DVec3::new(rad.sin(), rad.cos(), 0.0);
            let closed = tilted_cylinder_volume(R, H, theta);
            let mut errors = Vec::new();
            for n in [256, 1024] {
                let kernel = cylinder(R, H, n).unwrap().max_volume(up);
                let error = (kernel - closed).abs();
                assert!(
                    error <= 1.5 * gon_deficit(n) * full,
                    "θ = {theta}°, {n} sides: kernel {kernel:e}, closed form {closed:e}"
                );
                errors.push(error);
            }
            assert!(errors[1] <= errors[0] + 1e-15, "θ = {theta}°: {errors:?}");
        }
    }

    /// The bottle's kept volume against liquid's exact kernel on a 1,024-sided body and
    /// shoulder; and the integral against the cylinder's closed form (a brim-full cylinder
    /// tilted θ keeps what lies below its rim's lowest point).
    #[test]
    fn bottle_kept_volume_matches_the_exact_kernel() {
        let profile = [(0.04, 0.0), (0.04, 0.10), (0.012, 0.115), (0.012, 0.155)];
        let theta: f64 = 120.0;
        let kept = bottle_kept_volume(&profile, theta);
        let body = liquid::geometry::shapes::lathe(&profile[..3], 1024).unwrap();
        let rad = theta.to_radians();
        let up = DVec3::new(rad.sin(), rad.cos(), 0.0);
        let spill = -0.012 * rad.sin() + 0.115 * rad.cos();
        let kernel = body.volume_below(up, spill);
        assert!(kept > 1e-5, "the shoulder dams a pool: {kept:e}");
        assert!(
            (kernel - kept).abs() <= 1.5 * gon_deficit(1024) * body.volume(),
            "{kernel:e} {kept:e}"
        );
        for theta in [30.0, 60.0, 80.0] {
            let rad = f64::to_radians(theta);
            let rim = -R * rad.sin() + H * rad.cos();
            let integral = lathe_volume_below(&[(R, 0.0), (R, H)], theta, rim);
            let closed = tilted_cylinder_volume(R, H, theta);
            assert!(
                (integral - closed).abs() < 1e-9 * PI * R * R * H,
                "θ = {theta}°"
            );
        }
    }

    #[test]
    fn tilted_cylinder_regimes_meet_and_end() {
        let t_cross = (H / (2.0 * R)).atan().to_degrees();
        let below = tilted_cylinder_volume(R, H, t_cross - 1e-9);
        let above = tilted_cylinder_volume(R, H, t_cross + 1e-9);
        assert!((below - PI * R * R * H / 2.0).abs() < 1e-12);
        assert!((above - below).abs() < 1e-12);
        let hoof = tilted_cylinder_volume(R, H, (H / R).atan().to_degrees());
        assert!((hoof - 2.0 / 3.0 * R * R * H).abs() < 1e-12);
        assert_eq!(tilted_cylinder_volume(R, H, 90.0), 0.0);
        assert!(tilted_cylinder_volume(R, H, 89.999) < 1e-9);
        // Monotone and non-negative right up to 90° (no rounding blow-up near the end).
        let mut last = f64::INFINITY;
        for i in 0..=100_000 {
            let v = tilted_cylinder_volume(R, H, 80.0 + 10.0 * i as f64 / 100_000.0);
            assert!((0.0..=last + 1e-15).contains(&v), "{v} after {last}");
            last = v;
        }
    }

    #[test]
    fn tap_closed_form() {
        let fall = fall_time(0.15, 1.0, 9.81);
        // s = v t + g t² / 2 recovers the drop.
        assert!((1.0 * fall + 0.5 * 9.81 * fall * fall - 0.15).abs() < 1e-12);
        assert_eq!(tap_volume_ml(fall * 0.5, 60.0, 5.0, fall), 0.0);
        assert!((tap_volume_ml(fall + 2.0, 60.0, 5.0, fall) - 120.0).abs() < 1e-9);
        assert_eq!(tap_volume_ml(99.0, 60.0, 5.0, fall), 300.0);
    }
}
