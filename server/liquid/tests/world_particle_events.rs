//! Particles work only at events: the event-driven world does what the direct check of every
//! particle every step does (`ParticleCheck::EveryParticle`, the oracle), event for event, on
//! random scenes with moving, jumping and concave containers, fast and tilted streams and the
//! bound on particles; and a step touches only the particles due in it and those near a
//! container that moved.

mod common;

use common::concave;
use common::dice::Dice;
use glam::{DQuat, DVec3};
use liquid::{
    ContainerSpec, OutflowLaw, ParticleCheck, ParticleEvent, Pose, Scene, Shape, SourceSpec,
    StepReport, World,
};
use proptest::prelude::*;

fn shape(dice: &mut Dice) -> (Shape, f64) {
    match dice.below(4) {
        0 => (
            Shape::Cylinder {
                radius: 0.04,
                height: 0.1,
                segments: 12,
            },
            500.0,
        ),
        1 => (
            Shape::LVessel {
                arm_width: 0.07,
                height: 0.1,
                foot_length: 0.04,
                foot_height: 0.04,
            },
            600.0,
        ),
        2 => (concave::wine_bottle(), 700.0),
        _ => (concave::u_tube(), 100.0),
    }
}

/// Up to four containers within 40 cm of the origin, some movable, some holding liquid, and
/// one to three taps above them, some thrown sideways; sometimes a tilted or weak gravity, a
/// high ground, a low teleport speed.
fn random_scene(dice: &mut Dice) -> Scene {
    let containers = (0..1 + dice.below(4))
        .map(|i| {
            let (shape, capacity) = shape(dice);
            let at = DVec3::new(
                dice.range(-0.2, 0.2),
                dice.range(0.2, 0.6),
                dice.range(-0.2, 0.2),
            );
            ContainerSpec {
                id: format!("c{i}"),
                movable: dice.unit() < 0.7,
                shape,
                pose: Pose::new(at, DQuat::IDENTITY),
                volume_ml: if dice.unit() < 0.5 {
                    capacity * dice.range(0.0, 0.9)
                } else {
                    0.0
                },
                gas_tight_walls: dice.unit() < 0.3,
            }
        })
        .collect();
    let sources = (0..1 + dice.below(3))
        .map(|i| SourceSpec {
            id: format!("s{i}"),
            position: DVec3::new(
                dice.range(-0.2, 0.2),
                dice.range(0.5, 1.2),
                dice.range(-0.2, 0.2),
            ),
            velocity: if dice.unit() < 0.5 {
                DVec3::ZERO
            } else {
                DVec3::new(
                    dice.range(-3.0, 3.0),
                    dice.range(-1.0, 2.0),
                    dice.range(-3.0, 3.0),
                )
            },
            rate_ml_per_s: dice.range(20.0, 800.0),
            on: true,
            species: 0,
        })
        .collect();
    let gravity = match dice.below(4) {
        0 => DVec3::new(dice.range(-3.0, 3.0), -9.81, dice.range(-3.0, 3.0)),
        1 => DVec3::new(0.0, -1.0, 0.0),
        _ => DVec3::new(0.0, -9.81, 0.0),
    };
    Scene {
        containers,
        sources,
        gravity,
        ground_y: dice.range(-0.3, 0.25),
        outflow: if dice.unit() < 0.5 {
            OutflowLaw::Instant
        } else {
            OutflowLaw::DEFAULT_WEIR
        },
        teleport_speed_m_per_s: if dice.unit() < 0.3 { 0.5 } else { 50.0 },
        jitter: dice.range(0.0, 0.05),
        ..Scene::default()
    }
}

/// Each movable container glides between random poses, tilting and turning, and now and then
/// jumps (a teleport, or a fast move under a low teleport speed) or rests.
struct Drive {
    targets: Vec<(Pose, Pose, u64)>,
}

impl Drive {
    fn new(world: &World) -> Drive {
        let targets = world
            .containers()
            .iter()
            .map(|c| (c.pose(), c.pose(), 1))
            .collect();
        Drive { targets }
    }

    fn poses(&mut self, step: u64, world: &World, dice: &mut Dice) -> Vec<(usize, Pose)> {
        let mut out = Vec::new();
        for (c, container) in world.containers().iter().enumerate() {
            if !container.movable() {
                continue;
            }
            let (from, to, length) = &mut self.targets[c];
            if step.is_multiple_of(*length) {
                *from = container.pose();
                let at = DVec3::new(
                    dice.range(-0.25, 0.25),
                    dice.range(0.15, 0.7),
                    dice.range(-0.25, 0.25),
                );
                let turn = DQuat::from_euler(
                    glam::EulerRot::XYZ,
                    dice.range(-2.0, 2.0),
                    dice.range(-3.0, 3.0),
                    dice.range(-2.0, 2.0),
                );
                *to = Pose::new(at, turn);
                *length = 20 + dice.below(200) as u64;
                if dice.unit() < 0.15 {
                    // Jump there at once.
                    *from = *to;
                } else if dice.unit() < 0.2 {
                    // Rest a while.
                    *to = *from;
                }
            }
            let s = (step % *length) as f64 / *length as f64;
            let pose = Pose::new(
                from.position.lerp(to.position, s),
                from.orientation.slerp(to.orientation, s),
            );
            out.push((c, pose));
        }
        out
    }
}

/// A step's events in a canonical order (the two checks test particles in other orders).
fn events(world: &World) -> Vec<(u64, u8, [u64; 7])> {
    let mut out: Vec<_> = world
        .events()
        .iter()
        .map(|e| match *e {
            ParticleEvent::Emitted { id, p0, v0, t0 } => (
                id,
                0,
                [
                    p0.x.to_bits(),
                    p0.y.to_bits(),
                    p0.z.to_bits(),
                    v0.x.to_bits(),
                    v0.y.to_bits(),
                    v0.z.to_bits(),
                    t0.to_bits(),
                ],
            ),
            ParticleEvent::Captured { id, container } => {
                (id, 1, [container as u64, 0, 0, 0, 0, 0, 0])
            }
            ParticleEvent::Landed { id } => (id, 2, [0; 7]),
        })
        .collect();
    out.sort_unstable();
    out
}

/// Volumes' bits, particles' (id, emission bits), and what was held back, as text.
type State = (Vec<u64>, Vec<(u64, [u64; 7])>, String);

/// Everything a step leaves, bit for bit: volumes (each region's too), the ledger, the
/// particles in flight by id, the counters of what was held back or corrected.
fn state(world: &World) -> State {
    let mut volumes = Vec::new();
    for c in world.containers() {
        volumes.push(c.volume_ml().to_bits());
        volumes.push(c.outflow_carry_ml().to_bits());
        volumes.extend(c.region_states().iter().map(|s| s.volume_ml.to_bits()));
    }
    let p = world.particles();
    let mut particles: Vec<_> = (0..p.len())
        .map(|i| {
            (
                p.id[i],
                [
                    p.p0[i].x.to_bits(),
                    p.p0[i].y.to_bits(),
                    p.p0[i].z.to_bits(),
                    p.v0[i].x.to_bits(),
                    p.v0[i].y.to_bits(),
                    p.v0[i].z.to_bits(),
                    p.t0[i].to_bits(),
                ],
            )
        })
        .collect();
    particles.sort_unstable();
    let r = world.report();
    let held = format!(
        "{:?} deferred {} deflected {} teleports {}",
        world.ledger(),
        r.emissions_deferred,
        r.deflections,
        r.teleports
    );
    (volumes, particles, held)
}

/// Runs the scene of `seed` under both checks side by side; returns both reports.
fn run_both(seed: u64, steps: u64) -> (StepReport, StepReport) {
    let mut dice = Dice(seed);
    let scene = random_scene(&mut dice);
    let bound = (dice.unit() < 0.3).then(|| 20 + dice.below(400));
    let mut drive = None;
    compare(
        &format!("seed {seed}"),
        &scene,
        bound,
        steps,
        |step, world| {
            drive
                .get_or_insert_with(|| Drive::new(world))
                .poses(step, world, &mut dice)
        },
    )
}

/// Runs `scene` under both checks side by side, each step's poses from `poses`, with the
/// bound on particles `bound`; checks that they agree event for event and bit for bit, and
/// returns both reports.
fn compare(
    name: &str,
    scene: &Scene,
    bound: Option<usize>,
    steps: u64,
    poses: impl FnMut(u64, &World) -> Vec<(usize, Pose)>,
) -> (StepReport, StepReport) {
    compare_switching(name, scene, (bound, steps), poses, |_| {
        ParticleCheck::Events
    })
}

/// [`compare`], the first world's check in each step from `check` (the other's is always
/// the direct one).
fn compare_switching(
    name: &str,
    scene: &Scene,
    (bound, steps): (Option<usize>, u64),
    mut poses: impl FnMut(u64, &World) -> Vec<(usize, Pose)>,
    check: impl Fn(u64) -> ParticleCheck,
) -> (StepReport, StepReport) {
    let mut events_world = World::new(scene).expect("random scenes are valid");
    let mut direct = World::new(scene).expect("random scenes are valid");
    direct.set_particle_check(ParticleCheck::EveryParticle);
    if let Some(bound) = bound {
        events_world.set_max_particles(bound);
        direct.set_max_particles(bound);
    }
    for step in 0..steps {
        events_world.set_particle_check(check(step));
        for (c, pose) in poses(step, &events_world) {
            events_world.set_pose(c, pose).expect("movable");
            direct.set_pose(c, pose).expect("movable");
        }
        events_world.step();
        direct.step();
        assert_eq!(
            events(&events_world),
            events(&direct),
            "{name}: step {step}'s events differ"
        );
        assert_eq!(
            state(&events_world),
            state(&direct),
            "{name}: the worlds differ after step {step}"
        );
    }
    (events_world.report(), direct.report())
}

/// A slanted stream and, carried back and forth through it along a line below the tap, a
/// container that turns as it goes, stops now and then and rests at each end; the stream's
/// paths are filed across the container's columns, so the moving container meets filed paths
/// on every pass, at speeds from a crawl (a skin kept for many steps) to a dash (renewed every
/// step), and each time it sets off again it meets paths scheduled against it at rest.
struct Carried {
    from: Pose,
    to: Pose,
    /// Steps of one pass and of the rest after it.
    pass: u64,
    rest: u64,
    /// Every `period` steps it stops for `pause` steps.
    period: u64,
    pause: u64,
}

impl Carried {
    fn pose(&self, step: u64) -> Pose {
        let moving = (step / self.period) * (self.period - self.pause)
            + (step % self.period).saturating_sub(self.pause);
        let cycle = 2 * (self.pass + self.rest);
        let phase = moving % cycle;
        let leg = phase % (self.pass + self.rest);
        let s = (leg.min(self.pass) as f64 / self.pass as f64).min(1.0);
        let s = if phase < self.pass + self.rest {
            s
        } else {
            1.0 - s
        };
        Pose::new(
            self.from.position.lerp(self.to.position, s),
            self.from.orientation.slerp(self.to.orientation, s),
        )
    }
}

fn carried_scene(dice: &mut Dice) -> (Scene, Carried) {
    let (shape, capacity) = shape(dice);
    let tap_y = dice.range(0.7, 1.2);
    let y = tap_y - dice.range(0.25, 0.6);
    // From a crawl to a dash, one pass in 40 to 300 steps (1 kHz), across the stream.
    let speed = 0.05 * 40f64.powf(dice.unit());
    let pass = 40 + dice.below(260) as u64;
    let half = 0.5 * speed * pass as f64 * 1e-3;
    let (z0, z1) = (dice.range(-0.04, 0.04), dice.range(-0.04, 0.04));
    let tilt = |dice: &mut Dice| {
        DQuat::from_euler(
            glam::EulerRot::XYZ,
            dice.range(-0.6, 0.6),
            dice.range(-3.0, 3.0),
            dice.range(-0.6, 0.6),
        )
    };
    let from = Pose::new(DVec3::new(-half, y, z0), tilt(dice));
    let to = Pose::new(
        DVec3::new(half, y + dice.range(-0.05, 0.05), z1),
        tilt(dice),
    );
    let rest = dice.below(60) as u64;
    let period = 5 + dice.below(60) as u64;
    let pause = if dice.unit() < 0.5 {
        dice.below(period as usize / 2) as u64
    } else {
        0
    };
    let container = ContainerSpec {
        id: "carried".into(),
        movable: true,
        shape,
        pose: from,
        volume_ml: capacity * dice.range(0.0, 0.6),
        gas_tight_walls: false,
    };
    // Thrown sideways so that it falls through the container's line near its middle.
    let fall = (2.0 * (tap_y - y) / 9.81).sqrt();
    let velocity = DVec3::new(dice.range(-0.8, 0.8), 0.0, dice.range(-0.8, 0.8));
    // Into the mouth, onto the rim or beside a wall.
    let aim = DVec3::new(dice.range(-0.06, 0.06), tap_y, dice.range(-0.06, 0.06));
    let tap = SourceSpec {
        id: "tap".into(),
        position: aim - velocity * fall,
        velocity,
        rate_ml_per_s: dice.range(200.0, 800.0),
        on: true,
        species: 0,
    };
    let scene = Scene {
        containers: vec![container],
        sources: vec![tap],
        outflow: OutflowLaw::Instant,
        jitter: dice.range(0.0, 0.05),
        ..Scene::default()
    };
    (
        scene,
        Carried {
            from,
            to,
            pass,
            rest,
            period,
            pause,
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn the_event_driven_world_matches_the_direct_check_event_for_event(seed in any::<u64>()) {
        let (events, direct) = run_both(seed, 700);
        prop_assert!(events.particles_touched <= direct.particles_touched);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// A container carried through a stream, slowly or fast: the particles it may meet are
    /// tested in the very steps the direct check finds them, skin kept or renewed.
    #[test]
    fn a_container_carried_through_a_stream_matches_the_direct_check(seed in any::<u64>()) {
        let mut dice = Dice(seed);
        let (scene, carried) = carried_scene(&mut dice);
        let (events, _) = compare(&format!("carried, seed {seed}"), &scene, None, 800, |step, _| {
            vec![(0, carried.pose(step))]
        });
        prop_assert!(events.particles_touched > 0);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// The same, the event-driven world switched to the direct check and back now and then
    /// while the container is carried: a skin left from before a switch must not stand where
    /// the container no longer is.
    #[test]
    fn a_world_switched_between_checks_while_carrying_matches_the_direct_check(
        seed in any::<u64>()
    ) {
        let mut dice = Dice(seed);
        let (scene, carried) = carried_scene(&mut dice);
        // Long enough under the direct check to leave a skin of 32 steps' motion and stop.
        let direct_for = 30 + dice.below(90) as u64;
        let period = direct_for + 10 + dice.below(60) as u64;
        let check = |step: u64| {
            if step % period < direct_for {
                ParticleCheck::EveryParticle
            } else {
                ParticleCheck::Events
            }
        };
        let name = format!("carried and switched, seed {seed}");
        compare_switching(&name, &scene, (None, 800), |step, _| vec![(0, carried.pose(step))], check);
    }
}

/// The scenes above do what they are meant to: captures, deflections, landings and moves near
/// particles all happen, and the event-driven world touches far fewer particles.
#[test]
fn the_random_scenes_reach_every_kind_of_event() {
    let (mut events, mut direct) = (StepReport::default(), StepReport::default());
    for seed in 0..12 {
        let (e, d) = run_both(seed, 700);
        events.particles_near_moved += e.particles_near_moved;
        events.particles_touched += e.particles_touched;
        events.deflections += e.deflections;
        events.teleports += e.teleports;
        events.emissions_deferred += e.emissions_deferred;
        direct.particles_touched += d.particles_touched;
    }
    assert!(events.particles_near_moved > 100, "{events:?}");
    assert!(events.deflections > 100, "{events:?}");
    assert!(events.teleports > 5, "{events:?}");
    assert!(events.emissions_deferred > 0, "{events:?}");
    assert!(
        events.particles_touched * 4 < direct.particles_touched,
        "{} touched against {} by the direct check",
        events.particles_touched,
        direct.particles_touched
    );
}

/// The same inputs give the same world bit for bit, in the same order: events as they
/// happened and the particle store slot by slot, not only as sets.
#[test]
fn the_event_driven_world_is_deterministic_in_order() {
    for seed in [3, 4, 5] {
        let mut dice = Dice(seed);
        let scene = random_scene(&mut dice);
        let mut a = World::new(&scene).unwrap();
        let mut b = World::new(&scene).unwrap();
        let mut drive = Drive::new(&a);
        for step in 0..600 {
            for (c, pose) in drive.poses(step, &a, &mut dice) {
                a.set_pose(c, pose).unwrap();
                b.set_pose(c, pose).unwrap();
            }
            a.step();
            b.step();
            assert_eq!(a.events(), b.events(), "seed {seed} step {step}");
            let (pa, pb) = (a.particles(), b.particles());
            assert_eq!(
                (&pa.id, &pa.p0, &pa.v0, &pa.t0),
                (&pb.id, &pb.p0, &pb.v0, &pb.t0)
            );
            assert_eq!(a.report(), b.report());
        }
    }
}

/// A stream 2 m tall into a fixed cup, and a second cup that is carried under the stream
/// and back, resting between: many particles in flight, few near anything.
fn busy_scene() -> World {
    let cup = |id: &str, x: f64, movable: bool| ContainerSpec {
        id: id.into(),
        movable,
        shape: Shape::Cylinder {
            radius: 0.04,
            height: 0.1,
            segments: 12,
        },
        pose: Pose::new(DVec3::new(x, 0.5, 0.0), DQuat::IDENTITY),
        volume_ml: 0.0,
        gas_tight_walls: false,
    };
    let scene = Scene {
        containers: vec![cup("fixed", 0.0, false), cup("carried", 0.3, true)],
        sources: vec![SourceSpec {
            id: "tap".into(),
            position: DVec3::new(0.0, 2.5, 0.0),
            velocity: DVec3::ZERO,
            rate_ml_per_s: 300.0,
            on: true,
            species: 0,
        }],
        outflow: OutflowLaw::Instant,
        ..Scene::default()
    };
    World::new(&scene).unwrap()
}

/// Where the carried cup is at `step`: resting aside, carried in under the stream at 1 m/s
/// (mouth below the fixed cup's, level), held there, carried back.
fn carried(step: u64) -> Pose {
    let phase = step % 1_200;
    let x = match phase {
        0..300 => 0.3,
        300..600 => 0.3 - 0.3 * (phase - 300) as f64 / 300.0 + 0.05 * ((phase as f64) * 0.1).sin(),
        600..900 => 0.0,
        _ => 0.3 * (phase - 900) as f64 / 300.0,
    };
    Pose::new(DVec3::new(x, 0.3, 0.0), DQuat::IDENTITY)
}

/// `StepReport` counts the particles a step touches: each step, exactly the events due plus
/// the particles near a container that moved (found when its skin is renewed; the others
/// near it are due); far fewer than are in flight; none near a move in a step in which
/// nothing moved. The direct check touches every particle, and
/// both end with the same ledger.
#[test]
fn a_step_touches_the_events_due_and_the_particles_near_moved_containers() {
    let mut world = busy_scene();
    let mut direct = busy_scene();
    direct.set_particle_check(ParticleCheck::EveryParticle);
    let (mut touched, mut in_flight, mut near_in_motion) = (0u64, 0u64, 0u64);
    let mut caught_in_motion = 0;
    for step in 0..3_600 {
        let before = world.report();
        let (direct_before, flying_before) = (direct.report(), direct.particles().len() as u64);
        let pose = carried(step);
        let moves = pose != world.containers()[1].pose();
        world.set_pose(1, pose).unwrap();
        direct.set_pose(1, pose).unwrap();
        world.step();
        direct.step();
        let after = world.report();
        let d = |f: fn(&StepReport) -> u64| f(&after) - f(&before);
        assert_eq!(
            d(|r| r.particles_touched),
            d(|r| r.particle_events_due) + d(|r| r.particles_near_moved),
            "step {step}"
        );
        if !moves {
            assert_eq!(
                d(|r| r.particles_near_moved),
                0,
                "step {step}: nothing moved"
            );
        }
        near_in_motion += d(|r| r.particles_near_moved);
        if moves {
            caught_in_motion += world
                .events()
                .iter()
                .filter(|e| matches!(e, ParticleEvent::Captured { container: 1, .. }))
                .count();
        }
        if step >= 1_200 {
            touched += d(|r| r.particles_touched);
            in_flight += world.particles().len() as u64;
        }
        // The direct check touches every particle in flight, and those the taps add.
        let direct_touched = direct.report().particles_touched - direct_before.particles_touched;
        assert!(direct_touched >= flying_before, "step {step}");
    }
    assert_eq!(world.ledger(), direct.ledger());
    // Near a moving container most particles are tested because its skin made them due;
    // those found when a skin is renewed count as near it.
    assert!(
        near_in_motion > 50,
        "renewed skins found the stream: {near_in_motion}"
    );
    assert!(
        caught_in_motion > 200,
        "the carried cup caught the stream while moving: {caught_in_motion}"
    );
    assert!(
        touched * 20 < in_flight,
        "{touched} particle tests for {in_flight} particle-steps in flight"
    );
}
