//! Moving particles over a step: capture through a mouth (eqs. 2.6-2.7), deflection off an
//! outer wall, and removal below the ground. The particle's path over the step is tested in
//! each container's moving frame, so fast tilts and fast streams cannot tunnel. A path on a
//! face's plane is decided as one just outside it (`Cavity::segment_entry`): the boundary,
//! and the mouth's rim, are outside.
//! Volumes change only by whole particles here. Which particles a step tests is
//! `scheduling`'s answer (or every particle, for the direct check); each is tested the same
//! way, in falling index order, and scheduled again when it stays in flight. Takes the
//! containers and their hulls, the flight, the broad phase's grid, the report and the
//! physics, nothing else of the world.

use crate::broad_phase::Grid;
use crate::container::Container;
use crate::flight::{Flight, ParticleCheck};
use crate::geometry::Sphere;
use crate::hull::Hull;
use crate::particles::NO_ORIGIN;
use crate::physics::Physics;
use crate::report::StepReport;
use crate::scheduling::{self, StepClock};
use glam::DVec3;

/// How long a particle poured out of a container is ignored by that container's mouth. It
/// need not scale with the container: what it waits for is the particle's own fall carrying it
/// clear of its start point just outside the rim (½ g t² = 12 mm in 0.05 s, far beyond the
/// start offset), which gravity sets, not the container's size. It is short against a hand
/// bringing the mouth back under the stream, and only the mouth is blind: the walls hold.
const RECAPTURE_GRACE_S: f64 = 0.05;
/// A deflected particle restarts this fraction of its container's enclosing radius outside the
/// wall, so that it does not hit the same face again from rounding. Rounding scales with the
/// container's coordinates, so the clearance does too: 0.5 mm on the 6.4 cm sphere of a
/// 4 cm × 10 cm cup, far above rounding (1e-16 of it) and too small to see at any size.
const WALL_CLEARANCE_PER_RADIUS: f64 = 1.0 / 128.0;
/// A particle that lands on a nearly level outer face (an upturned base) is pushed off its
/// edge at this speed, as liquid would run off, but no faster than it arrived. It need not scale with the container: it is
/// about the speed, √(g h), at which a film h = 1 mm deep spreads under its own weight, which
/// the film sets, not the face's size (a larger base takes longer to clear, as it would).
const RUN_OFF_SPEED_M_PER_S: f64 = 0.1;

/// Face planes and transformed points agree with the vertices to about 1e-15 of the
/// coordinates; a path must be beyond the regions' box by this fraction of them, and by the
/// floor, to be taken as missing every region.
const BOX_ROUNDING: f64 = 1e-12;
const BOX_ROUNDING_FLOOR_M: f64 = 1e-9;

fn sphere_box(sphere: Sphere) -> (DVec3, DVec3) {
    (
        sphere.center - DVec3::splat(sphere.radius),
        sphere.center + DVec3::splat(sphere.radius),
    )
}

enum Hit {
    Mouth { container: usize },
    Wall(WallHit),
}

/// Where a path strikes an outer wall: region `region`'s face `face` of `container`, at the
/// fraction `t` of the path.
struct WallHit {
    container: usize,
    region: usize,
    t: f64,
    face: u32,
}

/// Each container's world box swept over the step, into the broad phase (rebuilt only when a
/// box changed cells: containers at rest keep theirs).
pub(crate) fn fill_grid(containers: &[Container], grid: &mut Grid) {
    let mut rebuild = false;
    for (c, container) in containers.iter().enumerate() {
        let before = Sphere {
            center: container
                .pose_before
                .to_world(container.regions.bounding_sphere().center),
            radius: container.derived.sphere.radius,
        };
        let (a_min, a_max) = sphere_box(before);
        let (b_min, b_max) = sphere_box(container.derived.sphere);
        rebuild |= grid.set_box(c, a_min.min(b_min), a_max.max(b_max));
    }
    if rebuild {
        grid.rebuild();
    }
}

/// The first face the particle's path crosses among the containers near it, tested in each
/// container's moving frame: from its pose at the start of the step to its pose at the end.
/// The mouth of container `closed_mouth` (`NO_ORIGIN` for none) does not capture it.
/// `near_moving` is set when one of the containers near the path moved in this step.
fn first_hit(
    (containers, hulls): (&[Container], &[Hull]),
    grid: &mut Grid,
    (tests, near_moving): (&mut u64, &mut bool),
    (a, b): (DVec3, DVec3),
    closed_mouth: u32,
) -> Option<Hit> {
    let mut best: Option<(f64, Hit)> = None;
    grid.for_each_near(a.min(b), a.max(b), |c| {
        let mouth_open = closed_mouth != c as u32;
        *tests += 1;
        let container = &containers[c];
        *near_moving |= container.moved();
        let a_local = container.pose_before.to_local(a);
        let b_local = container.pose.to_local(b);
        // A path beside the box around the regions enters none and ends in none.
        if misses_box((a_local, b_local), hulls[c].local_box()) {
            return;
        }
        // Each region is convex: the path's first entry into the container is the first
        // entry into a region through an outer face. Entries through connection faces (from
        // a neighbouring region, i.e. already inside) are interior and ignored (section 4).
        let root = container.mouth_region();
        let mut inside = false;
        for (r, region) in container.regions.regions().iter().enumerate() {
            let hit = match region.cavity.facet_entry(a_local, b_local) {
                Some(entry) if entry.through_mouth && r == root => {
                    mouth_open.then_some((entry.t, Hit::Mouth { container: c }))
                }
                Some(entry) if entry.through_mouth => None,
                Some(entry) => {
                    let face = region.cavity.entry_face(a_local, b_local, &entry);
                    container
                        .regions
                        .face_connection(r, face)
                        .is_none()
                        .then_some((
                            entry.t,
                            Hit::Wall(WallHit {
                                container: c,
                                region: r,
                                t: entry.t,
                                face,
                            }),
                        ))
                }
                None => {
                    inside = inside || region.cavity.strictly_contains(b_local);
                    None
                }
            };
            if let Some((t, hit)) = hit
                && best.as_ref().is_none_or(|(best_t, _)| t < *best_t)
            {
                best = Some((t, hit));
            }
        }
        // Inside without crossing a face this step (the container jumped onto it): it is
        // in the liquid's space, so it joins the liquid.
        if inside && mouth_open && best.as_ref().is_none_or(|(best_t, _)| 1.0 < *best_t) {
            best = Some((1.0, Hit::Mouth { container: c }));
        }
    });
    best.map(|(_, hit)| hit)
}

/// Whether the segment `a → b` lies beyond one face of the box `lo..hi` by more than the
/// rounding of the regions' face planes within it.
fn misses_box((a, b): (DVec3, DVec3), (lo, hi): (DVec3, DVec3)) -> bool {
    let size = a
        .abs()
        .max(b.abs())
        .max(lo.abs())
        .max(hi.abs())
        .max_element();
    let margin = DVec3::splat(BOX_ROUNDING_FLOOR_M + BOX_ROUNDING * size);
    (a.min(b) - margin).cmpgt(hi).any() || (a.max(b) + margin).cmplt(lo).any()
}

/// The parts of the world a step's particle tests read.
pub(crate) struct Scene<'a> {
    pub hulls: &'a [Hull],
    pub physics: &'a Physics,
    pub check: ParticleCheck,
}

/// Advances the particles the step must test (every one, for `ParticleCheck::EveryParticle`)
/// over the step; returns how many landed (spilled). The grid must hold this step's boxes.
pub(crate) fn advance_particles(
    containers: &mut [Container],
    flight: &mut Flight,
    grid: &mut Grid,
    report: &mut StepReport,
    scene: Scene<'_>,
    clock: StepClock,
) -> u64 {
    let Scene {
        hulls,
        physics,
        check,
    } = scene;
    flight.touched.clear();
    match check {
        ParticleCheck::Events => {
            scheduling::take_due(flight, clock, report);
            scheduling::take_near_moved(flight, containers, grid, report, physics, clock);
        }
        ParticleCheck::EveryParticle => {
            scheduling::take_due(flight, clock, report);
            for i in 0..flight.particles.len() {
                if !flight.is_touched(i, clock.step) {
                    flight.touch(i, clock.step);
                }
            }
        }
    }
    // Falling index order: a particle removed takes the last one's index, which is then
    // behind the rest of the list.
    flight.touched.sort_unstable_by(|a, b| b.cmp(a));
    report.particles_touched += flight.touched.len() as u64;
    flight.preload_touched();
    let next = clock.next(physics.dt);
    let mut spilled = 0;
    for k in 0..flight.touched.len() {
        let i = flight.touched[k] as usize;
        match advance_one(containers, flight, grid, report, (hulls, physics), i, clock) {
            Fate::Gone => {}
            Fate::Landed => spilled += 1,
            // Beside a moving container it is tested again next step, as it would be if the
            // container moves on; finding its event against containers could only say so.
            Fate::Flying { near_moving } => {
                if !scheduling::due_again_beside_moving(flight, i, physics, next, near_moving) {
                    scheduling::schedule(
                        flight,
                        i,
                        (containers, hulls, grid),
                        physics,
                        next,
                        near_moving,
                    );
                }
            }
        }
    }
    spilled
}

enum Fate {
    Gone,
    Landed,
    /// Still in flight; `near_moving` when its path met a container that moved.
    Flying {
        near_moving: bool,
    },
}

/// Tests particle `i`'s path over the step against the containers near it and the ground.
fn advance_one(
    containers: &mut [Container],
    flight: &mut Flight,
    grid: &mut Grid,
    report: &mut StepReport,
    (hulls, physics): (&[Hull], &Physics),
    i: usize,
    StepClock { start, end, .. }: StepClock,
) -> Fate {
    let gravity = physics.gravity;
    let particles = &flight.particles;
    let from_time = start.max(particles.t0[i]);
    let a = particles.position_at(i, from_time, gravity);
    let mut b = particles.position_at(i, end, gravity);
    // Liquid just poured from a container is not taken back by its mouth (2.19), but its
    // walls still hold: skipping the whole container let poured liquid fall through a
    // wall beneath the mouth (a flask's bulb) and join the liquid inside.
    let closed_mouth = if end - particles.t0[i] < RECAPTURE_GRACE_S {
        particles.origin[i]
    } else {
        NO_ORIGIN
    };
    let mut near_moving = false;
    let tests = (&mut report.narrow_phase_tests, &mut near_moving);
    match first_hit((containers, hulls), grid, tests, (a, b), closed_mouth) {
        Some(Hit::Mouth { container }) => {
            let into = &mut containers[container];
            let composition = flight.mixes.get(flight.particles.mix[i]);
            into.add_ml(
                into.mouth_region(),
                1.0 / physics.particles_per_ml,
                composition,
            );
            flight.capture(i, container as u32);
            return Fate::Gone;
        }
        Some(Hit::Wall(hit)) => {
            let container = &containers[hit.container];
            deflect(container, flight, physics, i, &hit, (from_time, end));
            report.deflections += 1;
            b = flight.particles.p0[i];
        }
        None => {}
    }
    if b.y < physics.ground_y {
        flight.land(i);
        return Fate::Landed;
    }
    Fate::Flying { near_moving }
}

/// A particle that strikes an outer wall stops there and slides off: it restarts at the point
/// of contact, just outside the face, with the wall's velocity plus the part of its own
/// velocity along the face. It stays a particle, so the ledger is untouched.
fn deflect(
    container: &Container,
    flight: &mut Flight,
    physics: &Physics,
    i: usize,
    hit: &WallHit,
    (from_time, end): (f64, f64),
) {
    let cavity = &container.regions.regions()[hit.region].cavity;
    let gravity = physics.gravity;
    let particles = &flight.particles;
    let a_local = container
        .pose_before
        .to_local(particles.position_at(i, from_time, gravity));
    let b_local = container
        .pose
        .to_local(particles.position_at(i, end, gravity));
    let t = hit.t;
    let contact_local = a_local + (b_local - a_local) * t;
    let normal = container.pose.orientation * cavity.face_planes()[hit.face as usize].normal;
    let hit_time = from_time + (end - from_time) * t;
    let wall_velocity = container.point_velocity(contact_local, physics.dt);
    let relative = particles.velocity_at(i, hit_time, gravity) - wall_velocity;
    let mut along = relative - normal * relative.dot(normal).min(0.0);
    if normal.y > 0.9 && along.length() < RUN_OFF_SPEED_M_PER_S {
        let centre = container.pose.to_world(cavity.centroid());
        let contact = container.pose.to_world(contact_local);
        let outward = contact - centre;
        let outward = (outward - normal * outward.dot(normal)).normalize_or(DVec3::X);
        along += outward * RUN_OFF_SPEED_M_PER_S;
        // Never faster relative to the wall than it arrived: the push only turns its speed
        // along the face (gravity gives every arrival at least g·Δt, so it still runs off).
        along = along.clamp_length_max(relative.length());
    }
    let clearance = WALL_CLEARANCE_PER_RADIUS * container.regions.bounding_sphere().radius;
    let p0 = container.pose.to_world(contact_local) + normal * clearance;
    let v0 = wall_velocity + along;
    flight.restart(i, p0, v0, end);
}
