//! The closed forms that the scenes are measured against.
//!
//! Tilted cylinder (radius r, height H, axis tilted θ from vertical, brim-full so the surface
//! passes through the rim's lowest point). Take x across the cylinder in the tilt plane, with
//! the rim's lowest point at x = -r: the liquid column over x has height H - (x + r) tan θ.
//! - While that is non-negative at x = +r (tan θ ≤ H / 2r, θ ≤ 51.3° for our cup) the mean
//!   column is the one over the axis: V = π r² (H - r tan θ).
//! - Past that the surface crosses the base at x0 = H / tan θ - r and
//!   V = tan θ ∫_{-r}^{x0} 2 √(r² - x²) (x0 - x) dx
//!     = tan θ [x0 A(x0) + (2/3)(r² - x0²)^{3/2}],
//!   with A(x0) = x0 √(r² - x0²) + r² asin(x0 / r) + π r² / 2 the base's area left of x0.
//!   At x0 = 0 (tan θ = H / r) this is the hoof, V = (2/3) r² H; at θ = 90° it is 0.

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
    let eps = (height * theta_deg.to_radians().cos() / theta_deg.to_radians().sin()).min(2.0 * radius);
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

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;
    use liquid::geometry::shapes::cylinder;

    const R: f64 = 0.04;
    const H: f64 = 0.10;

    /// The closed form against liquid's exact kernel on a 1,024-sided prism, whose area is
    /// within 7e-6 of the circle's: the agreement must be at that level, across both regimes.
    #[test]
    fn tilted_cylinder_matches_the_exact_kernel() {
        let cavity = cylinder(R, H, 1024).unwrap();
        let full = PI * R * R * H;
        for theta in [0.0, 5.0, 20.0, 40.0, 51.0, 51.4, 55.0, 68.2, 75.0, 85.0, 89.0] {
            let rad = f64::to_radians(theta);
            // Tilting the cup by θ about z puts world up at (sin θ, cos θ, 0) in its frame.
            let up = DVec3::new(rad.sin(), rad.cos(), 0.0);
            let kernel = cavity.max_volume(up);
            let closed = tilted_cylinder_volume(R, H, theta);
            assert!(
                (kernel - closed).abs() <= 2e-5 * full,
                "θ = {theta}°: kernel {kernel:e}, closed form {closed:e}"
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
