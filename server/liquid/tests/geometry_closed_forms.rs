//! Closed-form checks of the exact kernel (eqs. 2.3, 2.4 and V_m of section 2) on the built-in
//! shapes: tilted cylinder (both regimes), box at any tilt, frustum, spherical bowl.

use std::f64::consts::{PI, TAU};

use glam::DVec3;
use liquid::geometry::shapes::{bowl, cuboid, cylinder, frustum};

/// `up` of a container tilted by `theta` so that its rim vertex at angle 0 (+x) is lowest.
fn tilted(theta: f64) -> DVec3 {
    DVec3::new(-theta.sin(), theta.cos(), 0.0)
}

/// Area of the regular `n`-gon inscribed in a circle of radius `r`.
fn ngon_area(r: f64, n: u32) -> f64 {
    0.5 * f64::from(n) * r * r * (TAU / f64::from(n)).sin()
}

fn assert_close(actual: f64, expected: f64, relative: f64, what: &str) {
    let error = (actual - expected).abs() / expected.abs().max(f64::MIN_POSITIVE);
    assert!(
        error <= relative,
        "{what}: got {actual:e}, expected {expected:e} (relative error {error:e})"
    );
}

// Surface on the wall (tan θ <= H/(2r), so that the opposite rim point, at H - 2r tan θ, stays
// above the base): the plane through the lowest rim point F crosses the axis at H - r tan θ, and a prism cut by a plane not crossing its base holds base area times
// the height at the base's centroid (the mean of a linear function over the base). For the
// circle that is V = π r² (H - r tan θ); for the inscribed n-gon, A_n (H - r tan θ), exactly.
#[test]
fn tilted_cylinder_keeps_base_area_times_axis_height_while_the_surface_is_on_the_wall() {
    let (r, height, n) = (0.04, 0.1, 64);
    let cup = cylinder(r, height, n).unwrap();
    for theta in [0.0, 0.1, 0.5, 0.8, (0.5 * height / r).atan() - 1e-9] {
        let up = tilted(theta);
        let axis_height = height - r * theta.tan();
        assert_close(
            cup.max_volume(up),
            ngon_area(r, n) * axis_height,
            1e-12,
            "prism",
        );
        assert_eq!(cup.outflow_point(up), DVec3::new(r, height, 0.0));
    }
    // The polygon against the circle, separately: the inscribed n-gon lacks about 2π²/(3n²).
    let fine = cylinder(r, height, 4096).unwrap();
    let up = tilted(0.5);
    let circle = PI * r * r * (height - r * 0.5_f64.tan());
    let deficit = (circle - fine.max_volume(up)) / circle;
    assert!(
        deficit > 0.0 && deficit < 1.01 * 2.0 * PI * PI / (3.0 * 4096.0_f64.powi(2)),
        "deficit {deficit:e}"
    );
}

/// ∫∫ (x - x0) dA over the part x > x0 of the regular n-gon of radius r (vertex at +x): the
/// polygonal hoof's exact volume divided by tan θ. Clip the polygon, then area × centroid.
fn ngon_moment_beyond(r: f64, n: u32, x0: f64) -> f64 {
    let ring: Vec<(f64, f64)> = (0..n)
        .map(|i| TAU * f64::from(i) / f64::from(n))
        .map(|a| (r * a.cos(), r * a.sin()))
        .collect();
    let mut clipped = Vec::new();
    for i in 0..ring.len() {
        let (p, q) = (ring[i], ring[(i + 1) % ring.len()]);
        if p.0 >= x0 {
            clipped.push(p);
        }
        if (p.0 >= x0) != (q.0 >= x0) {
            let t = (x0 - p.0) / (q.0 - p.0);
            clipped.push((x0, p.1 + t * (q.1 - p.1)));
        }
    }
    let (mut area, mut moment) = (0.0, 0.0);
    for i in 0..clipped.len() {
        let (p, q) = (clipped[i], clipped[(i + 1) % clipped.len()]);
        let cross = p.0 * q.1 - q.0 * p.1;
        area += 0.5 * cross;
        moment += cross * (p.0 + q.0) / 6.0;
    }
    moment - x0 * area
}

// Surface crossing the base (tan θ > H/(2r)): the liquid is a cylindrical wedge (hoof, ungula)
// under y = tan θ (x - x0), x0 = r - H / tan θ. Integrating over the circular segment x > x0:
// V = tan θ [ (2/3)(r² - x0²)^{3/2} - x0 (r² acos(x0/r) - x0 √(r² - x0²)) ].
#[test]
fn tilted_cylinder_holds_a_hoof_once_the_surface_crosses_the_base() {
    let (r, height) = (0.04, 0.05);
    let hoof = |theta: f64| {
        let (k, x0) = (theta.tan(), r - height / theta.tan());
        let s = (r * r - x0 * x0).sqrt();
        k * ((2.0 / 3.0) * s.powi(3) - x0 * (r * r * (x0 / r).acos() - x0 * s))
    };
    for n in [64, 2048] {
        let cup = cylinder(r, height, n).unwrap();
        for theta in [(0.5 * height / r).atan() + 1e-9, 0.8, 1.0, 1.3, 1.5] {
            let x0 = r - height / theta.tan();
            let prism = theta.tan() * ngon_moment_beyond(r, n, x0);
            let v = cup.max_volume(tilted(theta));
            assert_close(v, prism, 1e-11, "polygonal hoof");
            // Polygon against circle: the inscribed prism holds less, by O(1/n²) (more for the
            // thin slivers near θ = 90°).
            let circle = hoof(theta);
            let deficit = (circle - v) / circle;
            let bound = if n == 2048 { 1e-4 } else { 5e-2 };
            assert!(
                deficit > 0.0 && deficit < bound,
                "n {n} θ {theta}: {deficit:e}"
            );
        }
    }
}

/// Volume of the box [0,a]×[0,b]×[0,c] where n·x <= h, every n_i > 0: inclusion-exclusion over
/// the corners, V = Σ_v (-1)^{|v|} max(0, h - n·v)³ / (6 n_x n_y n_z).
fn box_volume_below(size: DVec3, n: DVec3, h: f64) -> f64 {
    let mut sum = 0.0;
    for corner in 0..8u32 {
        let pick = |bit: u32, s: f64| if corner & (1 << bit) != 0 { s } else { 0.0 };
        let v = DVec3::new(pick(0, size.x), pick(1, size.y), pick(2, size.z));
        let sign = if corner.count_ones() % 2 == 0 {
            1.0
        } else {
            -1.0
        };
        sum += sign * (h - n.dot(v)).max(0.0).powi(3);
    }
    sum / (6.0 * n.x * n.y * n.z)
}

#[test]
fn box_volume_below_matches_inclusion_exclusion_at_any_tilt() {
    let size = DVec3::new(0.08, 0.12, 0.05);
    let cup = cuboid(size).unwrap();
    for (k, up) in [
        (0.3, 0.8, 0.5),
        (-0.7, 0.2, 0.4),
        (0.1, -0.9, -0.3),
        (-0.5, -0.5, 0.7),
        (0.9, 0.05, -0.1),
    ]
    .map(|(x, y, z)| DVec3::new(x, y, z).normalize())
    .into_iter()
    .enumerate()
    {
        // Move to the corner frame [0, size] and reflect axes so that every n_i > 0.
        let corner = DVec3::new(-0.5 * size.x, 0.0, -0.5 * size.z);
        let n = up.abs();
        let (lo, hi) = cup.height_range(up);
        for j in 0..=20 {
            let h = lo + (hi - lo) * f64::from(j) / 20.0;
            let mut h_box = h - up.dot(corner);
            for axis in 0..3 {
                if up[axis] < 0.0 {
                    h_box -= up[axis] * size[axis];
                }
            }
            let expected = box_volume_below(size, n, h_box);
            let got = cup.volume_below(up, h);
            assert!(
                (got - expected).abs() <= 1e-12 * cup.volume(),
                "tilt {k} level {j}: {got:e} vs {expected:e}"
            );
            assert!(
                (cup.level_for_volume(up, got) - h).abs() <= 1e-12 * (hi - lo)
                    || got <= 0.0
                    || got >= cup.volume()
            );
        }
    }
}

// Upright frustum: V(h) = A_n/r² · h (r_b² + r_b r(h) + r(h)²)/3 with r(h) linear (the prismatoid
// formula; π for the circle, the n-gon factor for the polygon).
#[test]
fn upright_frustum_volume_and_level_match_the_prismatoid_formula() {
    let (rb, rt, height, n) = (0.03, 0.05, 0.12, 48);
    let cup = frustum(rb, rt, height, n).unwrap();
    let factor = ngon_area(1.0, n);
    for j in 0..=12 {
        let h = height * f64::from(j) / 12.0;
        let rh = rb + (rt - rb) * h / height;
        let expected = factor * h * (rb * rb + rb * rh + rh * rh) / 3.0;
        if j == 0 {
            assert_eq!(cup.volume_below(DVec3::Y, h), 0.0);
            continue;
        }
        assert_close(
            cup.volume_below(DVec3::Y, h),
            expected,
            1e-12,
            "frustum volume",
        );
        if j < 12 {
            assert!((cup.level_for_volume(DVec3::Y, expected) - h).abs() < 1e-14);
            assert_close(
                cup.section_area(DVec3::Y, h),
                factor * rh * rh,
                1e-12,
                "frustum section",
            );
        }
    }
    let cone = frustum(0.0, rt, height, n).unwrap();
    assert_close(
        cone.volume(),
        factor * rt * rt * height / 3.0,
        1e-12,
        "cone volume",
    );
    assert_close(
        cone.level_for_volume(DVec3::Y, cone.volume() / 8.0),
        height / 2.0,
        1e-12,
        "cone level",
    );
}

/// Area of the part x >= x0 of a disk of radius r.
fn segment_area(r: f64, x0: f64) -> f64 {
    let x0 = x0.clamp(-r, r);
    r * r * (x0 / r).acos() - x0 * (r * r - x0 * x0).sqrt()
}

#[test]
fn tilted_frustum_volume_matches_numerical_integration_of_circle_segments() {
    let (rb, rt, height, theta) = (0.03, 0.05, 0.12, 0.6_f64);
    let cup = frustum(rb, rt, height, 4096).unwrap();
    let up = tilted(theta);
    for h in [-0.01, 0.02, 0.05, 0.08] {
        // Liquid at height y: -x sin θ + y cos θ <= h, i.e. x >= (y cos θ - h) / sin θ.
        let steps = 200_000;
        let dy = height / f64::from(steps);
        let integral: f64 = (0..steps)
            .map(|k| {
                let y = (f64::from(k) + 0.5) * dy;
                segment_area(
                    rb + (rt - rb) * y / height,
                    (y * theta.cos() - h) / theta.sin(),
                ) * dy
            })
            .sum();
        let v = cup.volume_below(up, h);
        assert_close(v, integral, 2e-6, "tilted frustum");
        assert!((cup.level_for_volume(up, v) - h).abs() < 1e-13);
    }
}

/// Volume of the cap of height t of a sphere of radius R.
fn cap(radius: f64, t: f64) -> f64 {
    PI * t * t * (3.0 * radius - t) / 3.0
}

#[test]
fn upright_bowl_holds_a_spherical_cap() {
    let (radius, depth) = (0.08, 0.06);
    let dish = bowl(radius, depth, 192, 96).unwrap();
    for h in [0.005, 0.02, 0.04, 0.06] {
        let v = dish.volume_below(DVec3::Y, h);
        // The inscribed polyhedron holds a little less than the sphere: O(1/segments²).
        assert!(v < cap(radius, h));
        assert_close(v, cap(radius, h), 1e-3, "bowl cap");
        assert!((dish.level_for_volume(DVec3::Y, v) - h).abs() < 1e-13);
    }
    assert_close(
        dish.max_volume(DVec3::Y),
        cap(radius, depth),
        1e-3,
        "full bowl",
    );
}

// Tilted, the liquid left is the sphere cut by the plane through the lowest rim point F (the
// rim circle touches that half-space only at F): a cap of height t = R + (up·F - up·C), C the
// sphere's centre.
#[test]
fn tilted_bowl_keeps_the_cap_cut_by_the_plane_through_its_lowest_rim_point() {
    let (radius, depth) = (0.08, 0.06);
    let dish = bowl(radius, depth, 192, 96).unwrap();
    let center = DVec3::new(0.0, radius, 0.0);
    for theta in [0.1, 0.4, 0.8] {
        let up = tilted(theta);
        let f = dish.outflow_point(up);
        assert!((f.distance(center) - radius).abs() < 1e-12 && (f.y - depth).abs() < 1e-12);
        let t = radius + up.dot(f) - up.dot(center);
        let v = dish.max_volume(up);
        assert!(v < cap(radius, t));
        assert_close(v, cap(radius, t), 2e-3, "tilted bowl");
    }
}
