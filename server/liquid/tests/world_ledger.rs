//! The ledger over a long run: initial + emitted = in containers + in flight + spilled, with a
//! drift at rounding level after a million steps of filling, pouring and spilling.

mod common;

use common::*;
use glam::DVec3;
use liquid::{OutflowLaw, World};

#[test]
fn drift_stays_at_rounding_level_over_a_million_steps() {
    let mut scene = scene(
        vec![
            cup("under_tap", DVec3::new(0.0, 0.3, 0.0), 200.0, true),
            cup("catcher", DVec3::new(0.12, 0.0, 0.0), 0.0, false),
        ],
        vec![tap("tap", DVec3::new(0.0, 0.6, 0.0), 60.0)],
        OutflowLaw::DEFAULT_WEIR,
    );
    scene.particles_per_ml = 3.0;
    let mut world = World::new(&scene).unwrap();
    let at = DVec3::new(0.0, 0.3, 0.0);
    let mut worst: f64 = 0.0;
    for step in 0..1_000_000u64 {
        // Fill for 4 s, pour towards the catcher for 1 s, over and over.
        let theta = if step % 5_000 < 4_000 { 0.0 } else { -75.0 };
        world.set_pose(0, tilt(at, theta)).unwrap();
        world.step();
        if step % 1_000 == 0 {
            worst = worst.max(world.ledger().drift_ml.abs());
        }
    }
    let ledger = world.ledger();
    let total = ledger.initial_ml + ledger.emitted_ml;
    assert!(ledger.emitted_ml > 50_000.0, "a long run: {ledger:?}");
    assert!(
        ledger.spilled_ml > 0.0 && volume(&world, "catcher") > 0.0,
        "liquid went everywhere: {ledger:?}"
    );
    assert!(
        worst <= 1e-10 * total,
        "worst drift {worst} mL of {total} mL"
    );
}
