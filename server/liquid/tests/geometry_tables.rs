//! Look-up tables (thesis 2.1.4) and `LevelModel::choose`: the exact kernel within the face
//! limit, a table within the error budget above it, monotone and exactly invertible interpolation,
//! no seam in the direction map, and finite answers on bad input.

use glam::DVec3;
use liquid::geometry::shapes::{cylinder, frustum};
use liquid::geometry::{LevelBudget, LevelMethod, LevelModel};

/// Tables are tried above 64 faces here (the old limit), so that small meshes exercise them.
const FACE_LIMIT: usize = 64;

fn relative(fraction: f64) -> LevelBudget {
    LevelBudget {
        relative: fraction,
        absolute_m: None,
        exact_face_limit: FACE_LIMIT,
    }
}

fn directions() -> impl Iterator<Item = DVec3> {
    (0..97).map(|k| {
        let k = f64::from(k);
        DVec3::new((k * 1.3).sin(), (k * 0.7).cos(), (k * 2.9).sin() * 0.8).normalize()
    })
}

#[test]
fn exact_model_is_the_exact_kernel() {
    let cup = cylinder(0.04, 0.1, 12).unwrap();
    let model = LevelModel::exact();
    assert_eq!(model.method(), LevelMethod::Exact);
    assert_eq!(model.measured_error_m(), 0.0);
    let up = DVec3::new(0.2, 0.9, 0.1).normalize();
    assert_eq!(
        model.level_for_volume(&cup, up, 1e-4),
        cup.level_for_volume(up, 1e-4)
    );
    assert_eq!(
        model.volume_below(&cup, up, 0.05),
        cup.volume_below(up, 0.05)
    );
}

#[test]
fn choose_keeps_the_exact_kernel_for_small_meshes() {
    let cup = cylinder(0.04, 0.1, 4).unwrap();
    assert_eq!(cup.triangles().len(), 16);
    let model = LevelModel::choose(&cup, &relative(1.0));
    assert_eq!(model.method(), LevelMethod::Exact);
}

#[test]
fn choose_builds_a_table_within_budget_for_large_meshes() {
    let cup = frustum(0.03, 0.05, 0.1, 100).unwrap();
    assert!(cup.triangles().len() > FACE_LIMIT);
    let budget = 0.03;
    let model = LevelModel::choose(&cup, &relative(budget));
    assert!(
        matches!(model.method(), LevelMethod::Table { .. }),
        "{:?}",
        model.method()
    );
    assert!(model.measured_relative_error() > 0.0 && model.measured_relative_error() <= budget);
    // On directions and volumes the measurement did not see, the error over the height along
    // `up` is of the same order.
    let mut worst: f64 = 0.0;
    for up in directions() {
        let (lo, hi) = cup.height_range(up);
        for f in [0.02, 0.3, 0.55, 0.8, 0.97] {
            let v = f * cup.volume();
            let error = (model.level_for_volume(&cup, up, v) - cup.level_for_volume(up, v)).abs();
            worst = worst.max(error / (hi - lo));
        }
    }
    assert!(worst <= 2.0 * budget, "worst {worst:e}");
}

#[test]
fn choose_falls_back_to_exact_when_no_table_meets_the_budget() {
    let cup = frustum(0.03, 0.05, 0.1, 20).unwrap();
    let model = LevelModel::choose(&cup, &relative(1e-9));
    assert_eq!(model.method(), LevelMethod::Exact);
    assert_eq!(model.measured_error_m(), 0.0);
}

#[test]
fn table_is_monotone_and_its_inverse_is_exact() {
    let cup = frustum(0.02, 0.05, 0.1, 24).unwrap();
    let model = LevelModel::table(&cup, 9, 17);
    assert_eq!(
        model.method(),
        LevelMethod::Table {
            directions: 81,
            levels: 17
        }
    );
    for up in directions() {
        let (lo, hi) = cup.height_range(up);
        let mut last_v = 0.0;
        let mut last_h = f64::NEG_INFINITY;
        for k in 0..=50 {
            let v = model.volume_below(&cup, up, lo + (hi - lo) * f64::from(k) / 50.0);
            assert!(v >= last_v && v <= cup.volume());
            last_v = v;
            let target = cup.volume() * f64::from(k) / 50.0;
            let h = model.level_for_volume(&cup, up, target);
            assert!(h >= last_h && h.is_finite());
            last_h = h;
            // The table's own volume at its own level is the target (an exact inverse).
            if k > 0 && k < 50 {
                let back = model.volume_below(&cup, up, h);
                assert!(
                    (back - target).abs() <= 1e-12 * cup.volume(),
                    "{back:e} vs {target:e}"
                );
            }
        }
    }
}

#[test]
fn upright_cylinder_table_is_exact_at_the_grid_centre() {
    // Upright is the octahedral map's centre node and V is linear in the level there.
    let cup = cylinder(0.04, 0.1, 40).unwrap();
    let model = LevelModel::table(&cup, 9, 5);
    for f in [0.1, 0.33, 0.9] {
        let v = f * cup.volume();
        assert!(
            (model.level_for_volume(&cup, DVec3::Y, v) - cup.level_for_volume(DVec3::Y, v)).abs()
                < 1e-15
        );
    }
}

#[test]
fn table_has_no_seam_across_the_octahedral_fold() {
    let cup = frustum(0.02, 0.05, 0.1, 24).unwrap();
    let model = LevelModel::table(&cup, 17, 33);
    // Just above and below the horizon (the fold of the lower hemisphere), and across x = 0 and
    // z = 0 in the lower hemisphere (the folded square's edges).
    let pairs = [
        (DVec3::new(1.0, 1e-9, 0.3), DVec3::new(1.0, -1e-9, 0.3)),
        (DVec3::new(1e-9, -0.5, 0.7), DVec3::new(-1e-9, -0.5, 0.7)),
        (DVec3::new(0.6, -0.5, 1e-9), DVec3::new(0.6, -0.5, -1e-9)),
        (DVec3::new(1e-9, -1.0, 1e-9), DVec3::new(-1e-9, -1.0, -1e-9)),
    ];
    for (a, b) in pairs {
        let (a, b) = (a.normalize(), b.normalize());
        let v = 0.4 * cup.volume();
        let jump = (model.level_for_volume(&cup, a, v) - model.level_for_volume(&cup, b, v)).abs();
        assert!(jump < 1e-6, "{a} vs {b}: {jump:e}");
    }
}

#[test]
fn table_queries_on_bad_input_are_finite() {
    let cup = frustum(0.02, 0.05, 0.1, 24).unwrap();
    let model = LevelModel::table(&cup, 5, 9);
    for up in [
        DVec3::NAN,
        DVec3::ZERO,
        DVec3::new(f64::INFINITY, 1.0, 0.0),
        DVec3::Y * 1e300,
    ] {
        for x in [f64::NAN, -1.0, 0.0, 0.05, 1e300, f64::INFINITY] {
            assert!(model.level_for_volume(&cup, up, x).is_finite());
            assert!(model.volume_below(&cup, up, x).is_finite());
        }
    }
}
