//! Liquid against liquid (eqs. 2.8-2.17): displacement, level rise, inflow and scooping,
//! against closed forms for a box basin and a cylindrical cup.

mod common;

use common::*;
use glam::{DQuat, DVec3};
use liquid::{ContainerSpec, OutflowLaw, Pose, Shape, World};

const BASIN: DVec3 = DVec3::new(0.4, 0.2, 0.4);

fn basin(volume_ml: f64) -> ContainerSpec {
    ContainerSpec {
        id: "basin".into(),
        movable: false,
        shape: Shape::Box { size: BASIN },
        pose: Pose::new(DVec3::ZERO, DQuat::IDENTITY),
        volume_ml,
        gas_tight_walls: false,
    }
}

fn cup_area(world: &World) -> f64 {
    world.containers()[1].capacity_ml() / (CUP_HEIGHT * 1e6)
}

fn surface(world: &World, index: usize) -> f64 {
    world.containers()[index].surface_y().expect("has liquid")
}

#[test]
fn a_dipped_cup_raises_the_basin_level_by_its_displacement_eq_2_11() {
    // 8 L in a 0.4 × 0.4 box: 5 cm deep.
    let mut world = World::new(&scene(
        vec![
            basin(8_000.0),
            cup("cup", DVec3::new(0.0, 0.3, 0.0), 0.0, true),
        ],
        vec![],
        OutflowLaw::Instant,
    ))
    .unwrap();
    world.step();
    assert!(
        (surface(&world, 0) - 0.05).abs() < 1e-9,
        "undisturbed level"
    );
    let bottom = 0.02;
    world
        .set_pose(1, Pose::new(DVec3::new(0.0, bottom, 0.0), DQuat::IDENTITY))
        .unwrap();
    world.step();
    let a2 = BASIN.x * BASIN.z;
    let a1 = cup_area(&world);
    // V_2 = A_2 H − A_1 (H − b), solved for H.
    let expected = (8_000e-6 - a1 * bottom) / (a2 - a1);
    let got = surface(&world, 0);
    assert!(
        (got - expected).abs() < 1e-9,
        "level {got} m, closed form {expected} m"
    );
    assert_eq!(
        volume(&world, "basin"),
        8_000.0,
        "displacement changes no volume (2.11)"
    );
    assert_eq!(
        volume(&world, "cup"),
        0.0,
        "rim above the surface: no inflow (2.10)"
    );
}

#[test]
fn a_submerged_rim_lets_liquid_in_until_the_surface_reaches_it_eq_2_14() {
    // 20 L: 12.5 cm deep. The cup's rim at 10 cm is under the surface.
    let mut world = World::new(&scene(
        vec![
            basin(20_000.0),
            cup("cup", DVec3::new(0.0, 0.3, 0.0), 0.0, true),
        ],
        vec![],
        OutflowLaw::Instant,
    ))
    .unwrap();
    world.step();
    world
        .set_pose(1, Pose::new(DVec3::new(0.0, 0.0, 0.0), DQuat::IDENTITY))
        .unwrap();
    world.step();
    let cup_full = world.containers()[1].capacity_ml();
    // The basin holds far more above 10 cm than the cup can take: the cup fills (2.17).
    assert!(
        (volume(&world, "cup") - cup_full).abs() < 1e-6,
        "cup filled to V_m1"
    );
    assert!(
        (volume(&world, "cup") + volume(&world, "basin") - 20_000.0).abs() < 1e-6,
        "eq. 2.16"
    );
    assert_balanced(&world);
}

#[test]
fn inflow_stops_when_the_basin_surface_falls_to_the_rim_eq_2_13() {
    // A wide cup in a narrow basin: the basin runs out of liquid above the rim first.
    let narrow = DVec3::new(0.1, 0.2, 0.1);
    let wide = ContainerSpec {
        shape: Shape::Cylinder {
            radius: 0.045,
            height: 0.1,
            segments: 64,
        },
        ..cup("cup", DVec3::new(0.0, 0.3, 0.0), 0.0, true)
    };
    let basin = ContainerSpec {
        shape: Shape::Box { size: narrow },
        ..basin(800.0)
    };
    let mut world = World::new(&scene(vec![basin, wide], vec![], OutflowLaw::Instant)).unwrap();
    world.step();
    world
        .set_pose(1, Pose::new(DVec3::new(0.0, 0.0, 0.0), DQuat::IDENTITY))
        .unwrap();
    world.step();
    // 0.8 L in a 1 dm² basin is 8 cm deep. With the cup in place the basin holds only
    // 1000 − 636 mL below the rim (10 cm), so the rest (less than the cup's room) flows in
    // and the surface ends at the rim.
    let got = surface(&world, 0);
    assert!(
        (got - 0.1).abs() < 1e-6,
        "basin surface at the cup's rim: {got}"
    );
    let below_rim = 0.01 * 0.1 * 1e6 - world.containers()[1].capacity_ml();
    assert!(
        (volume(&world, "cup") - (800.0 - below_rim)).abs() < 1e-6,
        "eq. 2.15-2.16"
    );
    assert_balanced(&world);
}

#[test]
fn lifting_a_filled_cup_out_scoops_liquid() {
    let mut world = World::new(&scene(
        vec![
            basin(20_000.0),
            cup("cup", DVec3::new(0.0, 0.3, 0.0), 0.0, true),
        ],
        vec![],
        OutflowLaw::DEFAULT_WEIR,
    ))
    .unwrap();
    world.step();
    world
        .set_pose(1, Pose::new(DVec3::new(0.0, 0.0, 0.0), DQuat::IDENTITY))
        .unwrap();
    run(&mut world, 10);
    world
        .set_pose(1, Pose::new(DVec3::new(0.0, 0.3, 0.0), DQuat::IDENTITY))
        .unwrap();
    run(&mut world, 10);
    let scooped = volume(&world, "cup");
    assert!(
        scooped > 0.9 * world.containers()[1].capacity_ml(),
        "the cup came out full: {scooped}"
    );
    let basin_level = surface(&world, 0);
    let expected = (20_000.0 - scooped) * 1e-6 / (BASIN.x * BASIN.z);
    assert!(
        (basin_level - expected).abs() < 1e-9,
        "basin level falls by what was scooped"
    );
}

#[test]
fn a_dipped_rim_exactly_at_the_surface_neither_fills_nor_flickers() {
    // 8 L: 5 cm. Put a cup whose rim is exactly at the surface it causes.
    let mut world = World::new(&scene(
        vec![
            basin(8_000.0),
            cup("cup", DVec3::new(0.0, 0.3, 0.0), 0.0, true),
        ],
        vec![],
        OutflowLaw::Instant,
    ))
    .unwrap();
    world.step();
    let a2 = BASIN.x * BASIN.z;
    let a1 = cup_area(&world);
    // Rim at height b + 0.1 = H, where H = (V − a1 b) / (a2 − a1).
    let b = (8_000e-6 - 0.1 * (a2 - a1)) / a2;
    world
        .set_pose(1, Pose::new(DVec3::new(0.0, b, 0.0), DQuat::IDENTITY))
        .unwrap();
    let mut volumes = Vec::new();
    for _ in 0..200 {
        world.step();
        volumes.push(volume(&world, "cup"));
    }
    assert!(
        volumes.iter().all(|v| *v < 1e-6),
        "no inflow at the rim: {:?}",
        &volumes[..5]
    );
    assert_balanced(&world);
}
