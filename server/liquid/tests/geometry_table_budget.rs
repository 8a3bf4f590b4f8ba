//! Issue 12, "error budgets that mean what they say": the level budget is relative to the
//! container's size, the table check includes `V_m` near horizontal, and choosing a level
//! model builds no table it does not use (docs/model.md, section 3, item 4).

use glam::{DQuat, DVec3};
use liquid::geometry::shapes::{cylinder, frustum};
use liquid::geometry::{Cavity, LevelMethod, LevelModel};
use liquid::{ContainerSpec, OutflowLaw, Pose, Scene, Shape, World};
use proptest::prelude::*;

/// A cylinder of 1 mL (height = diameter) and 32 segments.
fn one_millilitre_cup() -> Shape {
    let radius = (1e-6 / (2.0 * std::f64::consts::PI)).cbrt();
    Shape::Cylinder {
        radius,
        height: 2.0 * radius,
        segments: 32,
    }
}

fn world_of(shape: Shape, orientation: DQuat, volume_ml: f64) -> World {
    let scene = Scene {
        outflow: OutflowLaw::Instant,
        containers: vec![ContainerSpec {
            id: "cup".into(),
            movable: true,
            shape,
            pose: Pose::new(DVec3::new(0.0, 0.5, 0.0), orientation),
            volume_ml,
            gas_tight_walls: false,
        }],
        ..Scene::default()
    };
    World::new(&scene).expect("the scene is valid")
}

/// Up directions within `spread_deg` of horizontal in the container frame, densely.
fn near_horizontal(spread_deg: f64) -> impl Iterator<Item = DVec3> {
    (0..=40).flat_map(move |i| {
        let tilt = (90.0 - spread_deg + 2.0 * spread_deg * f64::from(i) / 40.0).to_radians();
        (0..48).map(move |k| {
            let azimuth = std::f64::consts::TAU * (f64::from(k) + 0.31) / 48.0;
            DVec3::new(
                tilt.sin() * azimuth.cos(),
                tilt.cos(),
                tilt.sin() * azimuth.sin(),
            )
        })
    })
}

/// The level error of `model` at the fill `V_m`, where the surface stands while pouring.
fn level_error_at_max_volume(cavity: &Cavity, model: &LevelModel, up: DVec3) -> f64 {
    let max_volume = cavity.max_volume(up);
    (model.level_for_volume(cavity, up, max_volume) - cavity.level_for_volume(up, max_volume)).abs()
}

#[test]
fn a_one_millilitre_cup_is_held_to_its_size_not_to_half_a_millimetre() {
    // Tilted 89°, where the issue found a table keeping 127 % more than V_m.
    let tilt = DQuat::from_rotation_z(89f64.to_radians());
    let world = world_of(one_millilitre_cup(), tilt, 0.0);
    let cup = &world.containers()[0];
    let cavity = cup.cavity();
    let height = cavity.height_range(DVec3::Y).1 - cavity.height_range(DVec3::Y).0;
    let default_budget = 0.005;
    assert!(
        cup.level_error_m() <= default_budget * height,
        "{:?}: level error {:.3} mm is {:.2} % of the cup's {:.1} mm",
        cup.level_method(),
        cup.level_error_m() * 1e3,
        cup.level_error_m() / height * 1e2,
        height * 1e3
    );
    let up_local = tilt.inverse() * DVec3::Y;
    let exact_ml = cavity.max_volume(up_local) * liquid::ML_PER_M3;
    assert!(
        (cup.max_volume_ml() - exact_ml).abs() <= default_budget * cup.capacity_ml(),
        "V_m {:.5} mL against the exact {exact_ml:.5} mL",
        cup.max_volume_ml()
    );
    for up in near_horizontal(3.0) {
        let error = level_error_at_max_volume(cavity, &cup.level_models()[0], up);
        assert!(error <= 2.0 * default_budget * height, "{up}: {error:e}");
    }
}

/// How far `model`'s `V_m` (the volume below `F`, eq. 2.2) is from the exact one, as a
/// fraction of the capacity.
fn max_volume_error(cavity: &Cavity, model: &LevelModel, up: DVec3) -> f64 {
    let outflow_height = up.dot(cavity.outflow_point(up));
    (model.volume_below(cavity, up, outflow_height) - cavity.max_volume(up)).abs() / cavity.volume()
}

#[test]
fn the_table_check_includes_v_m_near_horizontal() {
    let cup = cylinder(0.04, 0.1, 32).unwrap();
    let model = LevelModel::table(&cup, 17, 65);
    let probe = || near_horizontal(6.0);
    let worst_volume = probe()
        .map(|up| max_volume_error(&cup, &model, up))
        .fold(0.0, f64::max);
    let worst_level = probe()
        .map(|up| level_error_at_max_volume(&cup, &model, up))
        .fold(0.0, f64::max);
    // The check samples fewer directions than this probe, so it may find a little less; the
    // sample without V_m and the near-horizontal rings found 86 % of this level error.
    assert!(
        model.measured_max_volume_error() >= 0.8 * worst_volume,
        "the check measured {:.2} %; near horizontal V_m is {:.2} % of capacity off",
        model.measured_max_volume_error() * 1e2,
        worst_volume * 1e2
    );
    assert!(
        model.measured_error_m() >= 0.9 * worst_level,
        "the check measured {:.3} mm; at V_m near horizontal the level is {:.3} mm off",
        model.measured_error_m() * 1e3,
        worst_level * 1e3
    );
}

#[test]
fn an_ordinary_cup_builds_no_table_it_throws_away() {
    let cup = cylinder(0.04, 0.1, liquid::DEFAULT_SEGMENTS).unwrap();
    let budget = liquid::geometry::LevelBudget {
        relative: 0.005,
        absolute_m: None,
        exact_face_limit: 64,
    };
    assert!(cup.triangles().len() > budget.exact_face_limit);
    let model = LevelModel::choose(&cup, &budget);
    assert_eq!(model.method(), LevelMethod::Exact);
    assert_eq!(model.tables_built(), 0);
    // Each resolution was found over budget within the first few of its nodes.
    assert!(
        model.nodes_swept() <= 4 * 4 * 4,
        "{} nodes",
        model.nodes_swept()
    );
}

#[test]
fn a_scene_s_cup_within_the_face_limit_sweeps_no_table_node() {
    let world = world_of(
        Shape::Cylinder {
            radius: 0.04,
            height: 0.1,
            segments: 4096,
        },
        DQuat::IDENTITY,
        0.0,
    );
    let cup = &world.containers()[0];
    assert!(cup.cavity().triangles().len() > 16_000);
    assert_eq!(cup.level_method(), LevelMethod::Exact);
    let model = &cup.level_models()[0];
    assert_eq!((model.tables_built(), model.nodes_swept()), (0, 0));
}

#[test]
fn a_table_chosen_is_the_only_one_built() {
    let cup = frustum(0.03, 0.05, 0.1, 100).unwrap();
    let budget = liquid::geometry::LevelBudget {
        relative: 0.03,
        absolute_m: None,
        exact_face_limit: 64,
    };
    let model = LevelModel::choose(&cup, &budget);
    let LevelMethod::Table { directions, .. } = model.method() else {
        panic!("{:?}", model.method());
    };
    assert_eq!(model.tables_built(), 1);
    assert!(model.measured_relative_error() <= budget.relative);
    // The coarser resolutions, over budget, were not swept whole.
    let coarser: u32 = [81, 289, 1089, 4225]
        .into_iter()
        .take_while(|&n| n < directions)
        .sum();
    assert!(
        model.nodes_swept() < directions + coarser / 2,
        "{} nodes swept for a table of {directions}",
        model.nodes_swept()
    );
}

#[test]
fn an_absolute_cap_in_millimetres_still_applies() {
    let cup = frustum(0.03, 0.05, 0.1, 100).unwrap();
    let loose = liquid::geometry::LevelBudget {
        relative: 1.0,
        absolute_m: None,
        exact_face_limit: 64,
    };
    let capped = liquid::geometry::LevelBudget {
        absolute_m: Some(3e-3),
        ..loose
    };
    let coarsest = LevelModel::choose(&cup, &loose);
    let finer = LevelModel::choose(&cup, &capped);
    assert_eq!(
        coarsest.method(),
        LevelMethod::Table {
            directions: 81,
            levels: 33
        }
    );
    assert!(coarsest.measured_error_m() > 3e-3);
    assert!(matches!(finer.method(), LevelMethod::Table { directions, .. } if directions > 81));
    assert!(finer.measured_error_m() <= 3e-3);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// A relative budget is blind to scale: a cup scaled by a power of two (which scales every
    /// coordinate exactly) gets the same level method, its error scaled alike.
    #[test]
    fn the_choice_does_not_depend_on_the_cup_s_size(
        exponent in -8i32..=4,
        segments in 17u32..48,
        bottom in 0.2f64..1.0,
        height in 0.5f64..3.0,
    ) {
        let budget = liquid::geometry::LevelBudget {
            relative: 0.005,
            absolute_m: None,
            exact_face_limit: 64,
        };
        let choose = |scale: f64| {
            let cup = frustum(0.04 * bottom * scale, 0.04 * scale, 0.1 * height * scale, segments);
            LevelModel::choose(&cup.unwrap(), &budget)
        };
        let scale = 2f64.powi(exponent);
        let (unit, scaled) = (choose(1.0), choose(scale));
        prop_assert_eq!(unit.method(), scaled.method());
        prop_assert!(
            (scaled.measured_error_m() - unit.measured_error_m() * scale).abs()
                <= 1e-9 * unit.measured_error_m() * scale
        );
    }
}
