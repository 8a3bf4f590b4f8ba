//! `World::step` does not allocate once its buffers have grown (a counting allocator).

mod common;

use common::counting::{self, Counting};
use common::*;
use glam::DVec3;
use liquid::{OutflowLaw, World};

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn step_and_pose_input_do_not_allocate_after_warm_up() {
    let mut world = World::new(&thesis_scene()).unwrap();
    let movable = 1;
    let at = DVec3::new(0.05, 0.62, 0.0);
    // Warm up through everything the measured phase does: capture, deflection, pouring.
    let drive = |world: &mut World, steps: usize| {
        for step in 0..steps {
            let theta = (step % 2_000) as f64 * 0.06;
            world.set_pose(movable, tilt(at, theta)).unwrap();
            world.step();
        }
    };
    drive(&mut world, 6_000);
    let before = counting::allocations();
    drive(&mut world, 4_000);
    let allocations = counting::allocations() - before;
    assert_eq!(
        allocations, 0,
        "{allocations} allocations in 4,000 steps after warm-up"
    );
    assert!(world.ledger().emitted_ml > 0.0 && world.report().deflections > 0);
    // The particles' events and filed paths were reused too, near the moving cup and not.
    let report = world.report();
    assert!(report.particles_near_moved > 0 && report.particle_events_due > 0);

    // Concave containers (section 4) too, in the same test: the counter is global, so a
    // second test running in parallel would count this one's allocations.
    let mut spec = concave::spec("bottle", concave::wine_bottle(), at, 300.0);
    spec.gas_tight_walls = true;
    let flask = concave::spec("flask", concave::u_tube(), DVec3::new(-0.2, 0.5, 0.0), 20.0);
    let tap = tap("tap", DVec3::new(0.05, 0.9, 0.0), 60.0);
    let mut world = World::new(&scene(
        vec![spec, flask],
        vec![tap],
        OutflowLaw::DEFAULT_WEIR,
    ))
    .unwrap();
    drive_concave(&mut world, 6_000);
    let before = counting::allocations();
    drive_concave(&mut world, 4_000);
    let allocations = counting::allocations() - before;
    assert_eq!(
        allocations, 0,
        "{allocations} allocations in 4,000 concave steps after warm-up"
    );
    assert!(
        world.ledger().spilled_ml > 0.0,
        "the bottle poured: {:?}",
        world.ledger()
    );
}

/// Flips the bottle (index 0) over and back, and rocks the U-tube (index 1).
fn drive_concave(world: &mut World, steps: usize) {
    for step in 0..steps {
        let theta = (step % 3_000) as f64 * 0.06;
        world
            .set_pose(0, tilt(DVec3::new(0.05, 0.62, 0.0), theta))
            .unwrap();
        let rock = 30.0 * (step as f64 * 0.004).sin();
        world
            .set_pose(1, tilt(DVec3::new(-0.2, 0.5, 0.0), rock))
            .unwrap();
        world.step();
    }
}
