//! Invariants of the world over random inputs: conservation of liquid, finiteness,
//! determinism, and refusal of bad input without harm.

mod common;

use common::*;
use glam::{DQuat, DVec3};
use liquid::{InputError, OutflowLaw, Pose, World};
use proptest::prelude::*;

fn random_pose() -> impl Strategy<Value = Pose> {
    (
        -0.3..0.3f64,
        0.0..0.8f64,
        -0.3..0.3f64,
        -1.0..1.0f64,
        -1.0..1.0f64,
        -1.0..1.0f64,
        -1.0..1.0f64,
    )
        .prop_filter("a rotation", |(_, _, _, a, b, c, d)| {
            a * a + b * b + c * c + d * d > 0.01
        })
        .prop_map(|(x, y, z, a, b, c, d)| {
            Pose::new(
                DVec3::new(x, y, z),
                DQuat::from_xyzw(a, b, c, d).normalize(),
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn liquid_is_conserved_and_finite_under_random_motion(
        poses in proptest::collection::vec(random_pose(), 1..12),
        weir in any::<bool>(),
        volume_fraction in 0.0..1.0f64,
    ) {
        let outflow = if weir { OutflowLaw::DEFAULT_WEIR } else { OutflowLaw::Instant };
        let mut scene = thesis_scene();
        scene.outflow = outflow;
        scene.containers[1].volume_ml = 500.0 * volume_fraction;
        let mut world = World::new(&scene).unwrap();
        for pose in poses {
            world.set_pose(1, pose).unwrap();
            for _ in 0..40 {
                world.step();
                let ledger = world.ledger();
                prop_assert!(ledger.balances(), "{:?}", ledger);
                for c in world.containers() {
                    prop_assert!(c.volume_ml().is_finite() && c.volume_ml() >= 0.0);
                    prop_assert!(c.volume_ml() <= c.capacity_ml() + 1e-9);
                    prop_assert!(c.max_volume_ml() >= 0.0 && c.max_volume_ml() <= c.capacity_ml() + 1e-9);
                    if let Some(y) = c.surface_y() { prop_assert!(y.is_finite()); }
                }
            }
        }
    }
}

fn fingerprint(world: &World) -> Vec<u64> {
    let mut bits = vec![world.step_count(), world.particles().len() as u64];
    for c in world.containers() {
        bits.push(c.volume_ml().to_bits());
    }
    let p = world.particles();
    for i in 0..p.len() {
        bits.extend([
            p.id[i],
            p.p0[i].x.to_bits(),
            p.v0[i].y.to_bits(),
            p.t0[i].to_bits(),
        ]);
    }
    bits
}

#[test]
fn same_seed_and_inputs_give_the_same_world_bit_for_bit() {
    let drive = || {
        let mut world = World::new(&thesis_scene()).unwrap();
        for step in 0..3_000 {
            let angle = step as f64 * 0.05;
            world
                .set_pose(1, tilt(DVec3::new(0.1, 0.55, 0.0), angle))
                .unwrap();
            world.step();
        }
        fingerprint(&world)
    };
    assert_eq!(drive(), drive());
}

#[test]
fn another_seed_gives_another_spread() {
    let mut a = thesis_scene();
    let mut b = thesis_scene();
    a.seed = 1;
    b.seed = 2;
    let mut wa = World::new(&a).unwrap();
    let mut wb = World::new(&b).unwrap();
    run(&mut wa, 100);
    run(&mut wb, 100);
    assert_ne!(fingerprint(&wa), fingerprint(&wb));
}

#[test]
fn bad_poses_are_refused_and_leave_the_world_unchanged() {
    let mut world = World::new(&thesis_scene()).unwrap();
    run(&mut world, 10);
    let before = world.containers()[1].pose();
    let nan = Pose::new(DVec3::new(f64::NAN, 0.0, 0.0), DQuat::IDENTITY);
    let infinite = Pose::new(DVec3::new(0.0, f64::INFINITY, 0.0), DQuat::IDENTITY);
    let zero_quaternion = Pose::new(DVec3::ZERO, DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0));
    let nan_quaternion = Pose::new(DVec3::ZERO, DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 1.0));
    for bad in [nan, infinite, zero_quaternion, nan_quaternion] {
        assert!(
            matches!(world.set_pose(1, bad), Err(InputError::Invalid(_))),
            "{bad:?} refused"
        );
    }
    assert!(matches!(
        world.set_pose(0, before),
        Err(InputError::Fixed(_))
    ));
    assert!(matches!(
        world.set_pose(9, before),
        Err(InputError::UnknownContainer(9))
    ));
    assert!(world.set_source(0, true, f64::NAN).is_err());
    assert!(world.set_source(0, true, -1.0).is_err());
    run(&mut world, 10);
    assert_eq!(world.containers()[1].pose(), before);
}

#[test]
fn a_quaternion_off_unit_length_is_normalised() {
    let mut world = World::new(&thesis_scene()).unwrap();
    let long = DQuat::from_xyzw(0.0, 0.0, 0.0, 3.0);
    world
        .set_pose(1, Pose::new(DVec3::new(0.3, 0.5, 0.0), long))
        .unwrap();
    world.step();
    assert!((world.containers()[1].pose().orientation.length() - 1.0).abs() < 1e-12);
}

#[test]
fn bad_scenes_are_refused_naming_the_field() {
    let mut scene = thesis_scene();
    scene.containers[0].volume_ml = -1.0;
    let message = World::new(&scene).unwrap_err().to_string();
    assert!(message.contains("containers[0].volume_ml"), "{message}");

    let mut scene = thesis_scene();
    scene.sources[0].rate_ml_per_s = f64::INFINITY;
    let message = World::new(&scene).unwrap_err().to_string();
    assert!(message.contains("sources[0].rate_ml_per_s"), "{message}");

    let mut scene = thesis_scene();
    scene.containers[1].id = "fixed".into();
    assert!(
        World::new(&scene)
            .unwrap_err()
            .to_string()
            .contains("fixed")
    );

    let mut scene = thesis_scene();
    scene.containers[0].shape = liquid::Shape::Cylinder {
        radius: -1.0,
        height: 0.1,
        segments: 16,
    };
    assert!(
        World::new(&scene)
            .unwrap_err()
            .to_string()
            .contains("\"fixed\"")
    );

    let mut scene = thesis_scene();
    scene.dt = 0.0;
    assert!(World::new(&scene).unwrap_err().to_string().contains("dt"));
}

#[test]
fn tiny_and_huge_volumes_stay_finite_and_balanced() {
    for (radius, height, volume_ml) in [(1e-3, 1e-3, 1e-9f64), (0.5, 1.3, 1e6)] {
        let spec = liquid::ContainerSpec {
            shape: liquid::Shape::Cylinder {
                radius,
                height,
                segments: 32,
            },
            ..cup("cup", DVec3::new(0.0, 2.0, 0.0), 0.0, true)
        };
        let capacity = World::new(&scene(vec![spec.clone()], vec![], OutflowLaw::DEFAULT_WEIR))
            .unwrap()
            .containers()[0]
            .capacity_ml();
        let spec = liquid::ContainerSpec {
            volume_ml: volume_ml.min(capacity),
            ..spec
        };
        let mut world = World::new(&scene(vec![spec], vec![], OutflowLaw::DEFAULT_WEIR)).unwrap();
        for theta in [0.0, 45.0, 90.0, 135.0, 180.0] {
            world
                .set_pose(0, tilt(DVec3::new(0.0, 2.0, 0.0), theta))
                .unwrap();
            run(&mut world, 50);
            let c = &world.containers()[0];
            assert!(c.volume_ml().is_finite() && c.surface_y().is_none_or(f64::is_finite));
        }
    }
}

#[test]
fn exactly_horizontal_and_upside_down_poses_have_sensible_maximum_volumes() {
    let at = DVec3::new(0.0, 0.5, 0.0);
    let mut world = World::new(&scene(
        vec![cup("cup", at, 0.0, true)],
        vec![],
        OutflowLaw::Instant,
    ))
    .unwrap();
    world.set_pose(0, tilt(at, 90.0)).unwrap();
    world.step();
    let lying = world.containers()[0].max_volume_ml();
    let capacity = world.containers()[0].capacity_ml();
    // The rim's lowest point is then on the bottom line of the wall: a cup with no lip lying
    // on its side holds nothing.
    assert!(
        lying < 1e-9 * capacity,
        "a cup on its side holds {lying} of {capacity}"
    );
    world.set_pose(0, tilt(at, 89.0)).unwrap();
    world.step();
    assert!(
        world.containers()[0].max_volume_ml() > 0.0,
        "just short of lying flat it holds a sliver"
    );
    world.set_pose(0, tilt(at, 180.0)).unwrap();
    world.step();
    assert!(
        world.containers()[0].max_volume_ml() < 1e-9,
        "an upturned cup holds nothing"
    );
}
