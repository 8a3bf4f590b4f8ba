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
//! Containers that move break that bound, so each moved container's swept box finds the
//! particles whose coming paths cross its columns (`tracks`). A particle's chord that meets the
//! box this step is tested now; any other has its event brought forward to when it can reach
//! the container at its new pose. So that every path a moved container may meet is filed, a
//! particle's event also comes no later than the step before its path leaves its filed box.
//!
//! Takes the flight, the containers and their hulls, the containers' broad phase and the
//! physics; changes only the flight's queue, filing and the step's list of particles to test.

use crate::broad_phase::Grid;
use crate::container::Container;
use crate::flight::Flight;
use crate::hull::Hull;
use crate::parabola_reach::{
    NEVER, Parabola, earliest_below, earliest_inside, earliest_inside_box, ground_plane_range,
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

/// How closely `step_reaching` looks.
#[derive(Clone, Copy, PartialEq)]
enum Reach {
    /// The container's regions, if the path enters its enclosing box.
    Regions,
    /// Its enclosing box only: for a container that is moving, near which a particle is
    /// tested whenever its chord meets the swept box anyway.
    EnclosingBox,
}

/// The first step, from `clock`'s, in which `path` (from world time `t`) can strike
/// `container`'s regions at its current pose, or any step from `bound` on when it cannot
/// before `bound`. The container's enclosing box is tried first: most paths never enter it.
#[allow(clippy::too_many_arguments)] // the path, its container, the clock and the bound
fn step_reaching(
    container: &Container,
    hull: &Hull,
    path: &Parabola,
    t: f64,
    clock: StepClock,
    physics: &Physics,
    bound: u64,
    reach: Reach,
) -> u64 {
    let dt = physics.dt;
    let step_at = |tau: f64| step_of(t + tau, clock.step, clock.start, dt);
    // The step `bound` starts about here; beyond it nothing found matters.
    let until = if bound == NEVER {
        f64::INFINITY
    } else {
        clock.start - t + (bound - clock.step) as f64 * dt + dt
    };
    let sphere = container.derived.sphere;
    let inflate = sag(physics) + ROUNDING * (size(sphere.center) + size(path.p));
    let enclosing_box = (
        sphere.center - DVec3::splat(sphere.radius),
        sphere.center + DVec3::splat(sphere.radius),
    );
    let enters_box = earliest_inside_box(path, enclosing_box, inflate, (0.0, until));
    if enters_box > until {
        return step_at(enters_box).max(bound);
    }
    if reach == Reach::EnclosingBox {
        return step_at(enters_box);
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
    for r in 0..hull.regions() {
        let tau = earliest_inside(
            &local,
            hull.region(r).iter().copied(),
            inflate,
            (enters_box, until),
        );
        first = first.min(step_at(tau));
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
    // Nothing comes before the step it is due in already.
    if due > clock.step {
        let mut reach = |c: usize| {
            due = due.min(step_reaching(
                &containers[c],
                &hulls[c],
                &path,
                t,
                clock,
                physics,
                due,
                Reach::Regions,
            ));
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

/// Whether the box `lo..hi` stays farther from `near`, the box around a container's vertices
/// at its pose, than the chord's sag and rounding: then no chord within it can meet the
/// container while it stays there.
fn misses_container(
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
    let mut due = 0;
    let Flight {
        due: queue,
        touched,
        ..
    } = flight;
    queue.take_due(clock.step, |i| {
        touched.push(i as u32);
        due += 1;
    });
    report.particle_events_due += due;
}

/// For every container that moved in this step: the particles whose chord over the step meets
/// its swept box join the step's list to test, and the others filed near it have their event
/// brought forward to when they can enter its enclosing box at its new pose (then they are
/// tested and scheduled against its regions, or it moved again and tests them anyway).
/// Each of the others first has its filed box narrowed to what is left of its path; one whose
/// remainder stays clear of the box around the container's vertices keeps its event, since
/// nothing it can meet before then has changed (its filing ends no later).
pub(crate) fn take_near_moved(
    flight: &mut Flight,
    containers: &[Container],
    hulls: &[Hull],
    grid: &Grid,
    report: &mut StepReport,
    physics: &Physics,
    clock: StepClock,
) {
    let gravity = physics.gravity;
    let next = clock.next(physics.dt);
    for (c, container) in containers.iter().enumerate() {
        if !container.moved() {
            continue;
        }
        let (box_lo, box_hi) = grid.box_of(c);
        let near = hulls[c].world_box(&container.pose);
        flight.collect_near(box_lo, box_hi);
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
            // container's box at its new pose, nothing can change before the particle is due,
            // and once it misses the swept boxes to come, the particle is not found again.
            let until = flight.tracks.filed_until(i);
            let (now_path, now) = path_of(flight, i, clock.start, gravity);
            if until.is_finite() && until > now {
                let (lo, hi) = path_box(&now_path, until - now);
                flight.tracks.narrow(i, lo, hi);
                if misses_container(near, (lo, hi), physics) {
                    continue;
                }
            }
            let (path, t) = path_of(flight, i, next.start, gravity);
            let due = flight.due.due(i).unwrap_or(NEVER);
            let reach = step_reaching(
                container,
                &hulls[c],
                &path,
                t,
                next,
                physics,
                due,
                Reach::EnclosingBox,
            );
            if reach < due {
                flight.due.set(i, reach);
            }
        }
    }
}
