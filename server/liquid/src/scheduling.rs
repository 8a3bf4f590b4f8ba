//! Which particles a step must test. A falling particle is an exact parabola, so nothing about
//! it changes until its path meets a container or the ground; the step it can first do so is
//! its next event, found when it starts a parabola (emitted, poured, deflected) or was last
//! tested. A step tests only the particles due in it, and those near a container that moved in
//! it. In that step the particle is tested exactly as a direct check of every particle would
//! test it (`capture`), so the two agree event for event.
//!
//! An event errs early, never late. A path can be tested against a container only if the
//! step's chord meets the container's box, and it can strike it only if the chord meets one of
//! its convex regions. The chord stays within `|g| Δt² / 8` of the parabola, so the first step
//! in which the parabola comes that close to a region (each region's half-spaces pushed out by
//! that much) is the earliest step a test can find anything, taken against every container the
//! path can reach before its next event, at the container's pose after the step. The ground is
//! a half-space too. Rounding only moves a time earlier (`parabola_reach`).
//!
//! Containers that move break that bound. A moving container has a skin (`moved_candidates`):
//! its swept box grown by a margin, kept while the swept box stays inside it. When a skin is
//! grown, it finds the particles whose coming paths cross its columns (`tracks`): a particle's
//! chord that meets the swept box is tested now; any other has its event brought forward to
//! the first step its parabola can come within the chord's sag of the skin. Every particle
//! scheduled while the skin holds gets the same bound, in place of the container's regions.
//! So while the skin holds, every particle's event comes no later than the first step its
//! chord can meet the skin, and the swept box is inside the skin: a path the moving container
//! may meet is due, hence tested, in every step its chord meets the container's box, with
//! nothing looked at in the steps the skin is kept. When the container comes to rest inside
//! its skin, the same bound holds for its resting pose (its regions are inside the skin), so
//! the events err early there too. So that every path a skin may meet is filed, a particle's
//! event also comes no later than the step before its path leaves its filed box.
//!
//! Takes the flight, the containers and their hulls, the containers' broad phase and the
//! physics; changes only the flight's queue, filing and the step's list of particles to test.

use crate::broad_phase::Grid;
use crate::container::Container;
use crate::flight::Flight;
use crate::hull::Hull;
use crate::moved_candidates::Skin;
use crate::parabola_reach::{
    NEVER, Parabola, earliest_below, earliest_inside_box, earliest_inside_from, ground_plane_range,
    leaves_column, range_along, step_of,
};
use crate::physics::Physics;
use crate::report::StepReport;
use glam::{DQuat, DVec3};

/// A step of the world: its number and the times it starts and ends.
#[derive(Clone, Copy, Debug)]
pub(crate) struct StepClock {
    pub step: u64,
    pub start: f64,
    pub end: f64,
}

impl StepClock {
    /// The step after this one.
    pub(crate) fn next(&self, dt: f64) -> StepClock {
        StepClock {
            step: self.step + 1,
            start: self.end,
            end: self.end + dt,
        }
    }
}

/// Scenes with up to this many containers test a new path against each container's box in
/// the grid, without the grid's cells.
const FEW_CONTAINERS: usize = 8;

/// A new path is tried against the enclosing box of a container whose regions have more
/// planes than this in all before their own rounds (`step_reaching`).
const BOX_FIRST_FROM_PLANES: usize = 64;

/// Positions computed in different frames and by different sums agree to about 1e-15 of their
/// size; a region's planes are pushed out by this fraction of the distances involved, beyond
/// the chord's sag, so that rounding cannot hide a crossing.
const ROUNDING: f64 = 1e-12;
/// An absolute floor under that (m).
const ROUNDING_FLOOR_M: f64 = 1e-9;

/// How far the chord over a step can stray from the parabola: `|g| Δt² / 8`, and rounding.
fn sag(physics: &Physics) -> f64 {
    size(physics.gravity) * physics.dt * physics.dt / 8.0 + ROUNDING_FLOOR_M
}

/// A bound on a vector's length without a square root (its 1-norm): where only a bound is
/// wanted, as for rounding's share, a larger one only errs early.
fn size(v: DVec3) -> f64 {
    v.abs().element_sum()
}

/// Particle `i`'s parabola from the later of `from` and its start (τ = 0 there), and that time.
fn path_of(flight: &Flight, i: usize, from: f64, gravity: DVec3) -> (Parabola, f64) {
    let particles = &flight.particles;
    let t = from.max(particles.t0[i]);
    let path = Parabola {
        p: particles.position_at(i, t, gravity),
        v: particles.velocity_at(i, t, gravity),
        g: gravity,
    };
    (path, t)
}

/// Whether `hull`'s regions have at most `BOX_FIRST_FROM_PLANES` planes in all.
fn few_planes(hull: &Hull) -> bool {
    let mut planes = 0;
    for r in 0..hull.regions() {
        planes += hull.region(r).len();
        if planes > BOX_FIRST_FROM_PLANES {
            return false;
        }
    }
    true
}

/// τ since world time `t` at the start of the step after `bound` (infinite for `NEVER`).
fn until_after(t: f64, clock: StepClock, physics: &Physics, bound: u64) -> f64 {
    if bound == NEVER {
        f64::INFINITY
    } else {
        clock.start - t + (bound - clock.step) as f64 * physics.dt + physics.dt
    }
}

/// When `path` (from world time `t`) can first enter the box `lo..hi` grown by `inflate`,
/// from `clock`'s step on: the time τ since `t`, and τ at the start of the step after `bound`
/// (beyond which nothing found matters; infinite for `NEVER`).
fn box_entry(
    path: &Parabola,
    t: f64,
    ((lo, hi), inflate): ((DVec3, DVec3), f64),
    clock: StepClock,
    physics: &Physics,
    bound: u64,
) -> (f64, f64) {
    let until = until_after(t, clock, physics, bound);
    (
        earliest_inside_box(path, (lo, hi), inflate, (0.0, until)),
        until,
    )
}

/// The first step, from `clock`'s, in which `path` (from world time `t`) can enter the box
/// `lo..hi` (grown by the chord's sag and rounding), or any step from `bound` on when it
/// cannot before `bound`.
fn step_entering_box(
    path: &Parabola,
    t: f64,
    (lo, hi): (DVec3, DVec3),
    clock: StepClock,
    physics: &Physics,
    bound: u64,
) -> u64 {
    let inflate = sag(physics) + ROUNDING * (lo.abs().max(hi.abs()).length() + path.p.length());
    let (enters, until) = box_entry(path, t, ((lo, hi), inflate), clock, physics, bound);
    let step = step_of(t + enters, clock.step, clock.start, physics.dt);
    if enters > until {
        step.max(bound)
    } else {
        step
    }
}

/// The first step, from `clock`'s, in which `path` (from world time `t`) can strike
/// `container`'s regions at its current pose, or any step from `bound` on when it cannot
/// before `bound`. The enclosing box of a container with many planes is tried first: most
/// paths never enter it, and its 6 planes turn them away for less. With a few planes, the
/// regions are searched from the path's start: the box would only move their search on from
/// where it starts, to the same time (or, by rounding, a later one), for about as much work as
/// the regions' rounds themselves. `deciding` holds, by region, the plane that decided the last
/// path's time there: a stream meets a region through the same plane path after path, and the
/// rounds begun at that plane end after one pass over the others (the same time from any plane,
/// to rounding).
fn step_reaching(
    (container, hull, deciding): (&Container, &Hull, &mut Vec<u32>),
    path: &Parabola,
    t: f64,
    clock: StepClock,
    physics: &Physics,
    bound: u64,
) -> u64 {
    let dt = physics.dt;
    let step_at = |tau: f64| step_of(t + tau, clock.step, clock.start, dt);
    let sphere = container.derived.sphere;
    let inflate = sag(physics) + ROUNDING * (size(sphere.center) + size(path.p));
    let (enters_box, until) = if few_planes(hull) {
        (0.0, until_after(t, clock, physics, bound))
    } else {
        let enclosing_box = (
            sphere.center - DVec3::splat(sphere.radius),
            sphere.center + DVec3::splat(sphere.radius),
        );
        box_entry(path, t, (enclosing_box, inflate), clock, physics, bound)
    };
    if enters_box > until {
        return step_at(enters_box).max(bound);
    }
    let pose = container.pose;
    let local = if pose.orientation == DQuat::IDENTITY {
        // Upright, as a fixed container mostly is: what the turns below would give.
        Parabola {
            p: path.p - pose.position,
            ..*path
        }
    } else {
        let turn = pose.orientation.inverse();
        Parabola {
            p: pose.to_local(path.p),
            v: turn * path.v,
            g: turn * path.g,
        }
    };
    let inflate = inflate + ROUNDING * size(local.p);
    let mut first = NEVER;
    for (r, plane) in deciding.iter_mut().enumerate().take(hull.regions()) {
        let (tau, decided) = earliest_inside_from(
            &local,
            hull.region(r),
            *plane as usize,
            inflate,
            (enters_box, until),
        );
        *plane = decided as u32;
        first = first.min(step_at(tau));
    }
    first
}

/// The first step, from `clock`'s, in which `path` (from world time `t`) can enter a skin
/// that the ground-plane box `lo..hi` meets, or any step from `bound` on when it cannot
/// before `bound`.
fn step_entering_skins(
    flight: &Flight,
    (path, t): (&Parabola, f64),
    (lo, hi): (DVec3, DVec3),
    physics: &Physics,
    (clock, bound): (StepClock, u64),
) -> u64 {
    let margin = DVec3::splat(sag(physics) + ROUNDING_FLOOR_M);
    let mut first = bound;
    for (_, (skin_lo, skin_hi)) in flight.skins.each() {
        let meets = !((hi + margin).cmplt(skin_lo).any() || (lo - margin).cmpgt(skin_hi).any());
        if first > clock.step && meets {
            first = first.min(step_entering_box(
                path,
                t,
                (skin_lo, skin_hi),
                clock,
                physics,
                first,
            ));
        }
    }
    first
}

/// Finds particle `i`'s next event from the step `clock` on and files its coming path; with
/// `at_once`, makes it due in `clock`'s step without looking for containers (still filed). The
/// containers' boxes must be in `grid` for this step.
pub(crate) fn schedule(
    flight: &mut Flight,
    i: usize,
    (containers, hulls, grid): (&[Container], &[Hull], &mut Grid),
    physics: &Physics,
    clock: StepClock,
    at_once: bool,
) {
    let (path, t) = path_of(flight, i, clock.start, physics.gravity);
    let dt = physics.dt;
    let step_at = |tau: f64| step_of(t + tau, clock.step, clock.start, dt);
    let ground_inflate = ROUNDING_FLOOR_M + ROUNDING * path.p.y.abs();
    // Landed when the end of a step finds it below the ground.
    let ground = earliest_below(&path, (DVec3::Y, physics.ground_y), ground_inflate, 0.0);
    let mut due = step_at(ground);
    // Filed until it has moved a column sideways (its box then spans two columns each way at
    // most, or it is filed as wide), or until just after it lands.
    let filed_for = leaves_column(&path, flight.tracks_column()).min(ground + 2.0 * dt);
    if t + filed_for < clock.start + 2.0 * dt {
        // Too fast to file for two steps: tested every step, a candidate for every move.
        flight.tracks.file_wide(i);
        flight.due.set(i, clock.step);
        return;
    }
    // Filed by its ground-plane extent: the height range is found only for particles near a
    // moved container (`take_near_moved` narrows the box), most never are.
    let (lo, hi) = if filed_for.is_finite() {
        ground_plane_range(&path, filed_for)
    } else {
        (
            DVec3::new(path.p.x, f64::NEG_INFINITY, path.p.z),
            DVec3::new(path.p.x, f64::INFINITY, path.p.z),
        )
    };
    if filed_for.is_finite() {
        due = due.min(step_at(filed_for).saturating_sub(1).max(clock.step));
    }
    if at_once {
        due = clock.step;
    }
    let (grid_lo, grid_hi) = (lo.with_y(f64::NEG_INFINITY), hi.with_y(f64::INFINITY));
    // A moving container's skin stands for every pose it may take (`moved_candidates`).
    if flight.skins.any() {
        due = due.min(step_entering_skins(
            flight,
            (&path, t),
            (grid_lo, grid_hi),
            physics,
            (clock, due),
        ));
    }
    // Nothing comes before the step it is due in already.
    if due > clock.step {
        let skins = &flight.skins;
        let deciding_planes = &mut flight.deciding_planes;
        let mut reach = |c: usize| {
            if !skins.has_skin(c) {
                due = due.min(step_reaching(
                    (&containers[c], &hulls[c], &mut deciding_planes[c]),
                    &path,
                    t,
                    clock,
                    physics,
                    due,
                ));
            }
        };
        if containers.len() <= FEW_CONTAINERS {
            // The grid's own test on each container's box costs less than finding cells.
            for c in 0..containers.len() {
                let (box_lo, box_hi) = grid.box_of(c);
                if !(grid_hi.cmplt(box_lo).any() || grid_lo.cmpgt(box_hi).any()) {
                    reach(c);
                }
            }
        } else {
            grid.for_each_near(grid_lo, grid_hi, reach);
        }
    }
    flight.due.set(i, due);
    let until = if filed_for.is_finite() {
        t + filed_for
    } else {
        f64::INFINITY
    };
    flight.tracks.file(i, (lo, hi), until);
}

/// For particle `i`, tested in this step and still on the parabola it was filed for, that
/// will be due in the `next` step anyway (`near_moving`: its chord met a container that moved,
/// or its path is inside a skin): makes it due then, keeping its filing while that holds, and
/// returns true; false when it must be scheduled (`schedule`).
pub(crate) fn due_again_beside_moving(
    flight: &mut Flight,
    i: usize,
    physics: &Physics,
    next: StepClock,
    near_moving: bool,
) -> bool {
    if !(near_moving || flight.skins.any()) {
        return false;
    }
    // Restarted in this step (deflected): filed anew.
    if flight.particles.t0[i] >= next.start || flight.tracks.filed_until(i) <= next.end {
        return false;
    }
    if !near_moving {
        let p = flight.particles.position_at(i, next.start, physics.gravity);
        let margin = sag(physics) + ROUNDING_FLOOR_M + ROUNDING * p.abs().max_element();
        if !flight.skins.hold(p, margin) {
            return false;
        }
    }
    flight.due.set(i, next.step);
    true
}

/// Whether the box `lo..hi` stays farther from `near`, a moving container's skin, than the
/// chord's sag and rounding: then no chord within it can meet the container while the
/// container stays inside its skin.
fn misses_skin(
    (near_lo, near_hi): (DVec3, DVec3),
    (lo, hi): (DVec3, DVec3),
    physics: &Physics,
) -> bool {
    let size = near_lo.abs().max(near_hi.abs()).max(lo.abs()).max(hi.abs());
    let margin = DVec3::splat(sag(physics) + ROUNDING * size.max_element());
    (hi + margin).cmplt(near_lo).any() || (lo - margin).cmpgt(near_hi).any()
}

/// The box `path` keeps to over τ in `[0, to]` (`to` finite), grown by rounding's share.
fn path_box(path: &Parabola, to: f64) -> (DVec3, DVec3) {
    let (x0, x1) = range_along(path, DVec3::X, 0.0, to);
    let (y0, y1) = range_along(path, DVec3::Y, 0.0, to);
    let (z0, z1) = range_along(path, DVec3::Z, 0.0, to);
    let (lo, hi) = (DVec3::new(x0, y0, z0), DVec3::new(x1, y1, z1));
    let margin = ROUNDING_FLOOR_M + ROUNDING * lo.abs().max(hi.abs()).max_element();
    (lo - DVec3::splat(margin), hi + DVec3::splat(margin))
}

/// Takes the particles due by `clock`'s step into the step's list to test.
pub(crate) fn take_due(flight: &mut Flight, clock: StepClock, report: &mut StepReport) {
    report.particle_events_due += flight.due.take_due(clock.step, &mut flight.touched);
}

/// For every container that moved in this step: when its swept box leaves its skin (or it
/// starts to move), a new skin is grown (`moved_candidates`) and the particles filed near it
/// are looked at. Those whose chord over the step meets the swept box join the step's list to
/// test; the others have their event brought forward to when they can enter the skin. Each of
/// the others first has its filed box narrowed to what is left of its path; one whose
/// remainder stays clear of the skin keeps its event, since nothing it can meet before then
/// has changed (its filing ends no later). While the swept box stays inside the skin, nothing
/// is looked at: every particle's event already comes no later than its path's entry into the
/// skin (`schedule` keeps it so), and a chord that meets the swept box is inside the skin.
pub(crate) fn take_near_moved(
    flight: &mut Flight,
    containers: &[Container],
    grid: &Grid,
    report: &mut StepReport,
    physics: &Physics,
    clock: StepClock,
) {
    let gravity = physics.gravity;
    let next = clock.next(physics.dt);
    flight.skins.size_for(containers.len());
    for (c, container) in containers.iter().enumerate() {
        if !container.moved() {
            flight.skins.rest(c);
            continue;
        }
        let (box_lo, box_hi) = grid.box_of(c);
        let radius = container.derived.sphere.radius;
        let Skin::Renewed(skin) = flight.skins.follow(c, (box_lo, box_hi), radius) else {
            continue;
        };
        // Those filed within the chord's sag of the skin can come that close to it.
        let margin = DVec3::splat(sag(physics) + ROUNDING_FLOOR_M);
        flight.collect_near(skin.0 - margin, skin.1 + margin);
        for k in 0..flight.candidates.len() {
            let i = flight.candidates[k] as usize;
            if flight.is_touched(i, clock.step) {
                continue;
            }
            let particles = &flight.particles;
            let a = particles.position_at(i, clock.start.max(particles.t0[i]), gravity);
            let b = particles.position_at(i, clock.end, gravity);
            let (lo, hi) = (a.min(b), a.max(b));
            // The broad phase's own test: what a direct check would test against this box.
            if !(hi.cmplt(box_lo).any() || lo.cmpgt(box_hi).any()) {
                flight.touch(i, clock.step);
                report.particles_near_moved += 1;
                continue;
            }
            // What is left of its filed path (this step's chord on): once that misses the
            // skin, nothing can change before the particle is due, and once it misses the
            // skins to come, the particle is not found again.
            let until = flight.tracks.filed_until(i);
            let (now_path, now) = path_of(flight, i, clock.start, gravity);
            if until.is_finite() && until > now {
                let (lo, hi) = path_box(&now_path, until - now);
                flight.tracks.narrow(i, lo, hi);
                if misses_skin(skin, (lo, hi), physics) {
                    continue;
                }
            }
            let (path, t) = path_of(flight, i, next.start, gravity);
            let due = flight.due.due(i).unwrap_or(NEVER);
            let enters = step_entering_box(&path, t, skin, next, physics, due);
            if enters < due {
                flight.due.set(i, enters);
            }
        }
    }
}
