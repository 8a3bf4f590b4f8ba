//! When a parabola can next be somewhere: the earliest time, at or after its start, at which
//! `p(τ) = p + v τ + ½ g τ²` lies inside every one of a set of half-spaces `n · x ≤ d` (a
//! convex region, a slab, the space below the ground), and the step that time falls in. Pure
//! functions of numbers: no particles, containers or worlds.
//!
//! The answer errs early, never late: rounding only ever makes a point count as inside.

use glam::DVec3;

/// A parabola from its own start: position `p` and velocity `v` at τ = 0, constant `g`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Parabola {
    pub p: DVec3,
    pub v: DVec3,
    pub g: DVec3,
}

impl Parabola {
    pub(crate) fn at(&self, tau: f64) -> DVec3 {
        self.p + self.v * tau + 0.5 * self.g * tau * tau
    }
}

/// Times this close to a root (relative, with an absolute floor) count as on it: the
/// roots are computed to about 1e-15 of τ, so this only absorbs their rounding.
const ROOT_SLACK: f64 = 1e-12;

/// The earliest τ ≥ `from` at which `c + b τ + a τ² ≤ 0`, or infinity.
fn next_inside(a: f64, b: f64, c: f64, from: f64) -> f64 {
    let value = c + from * (b + from * a);
    if value <= 0.0 {
        return from;
    }
    let slack = ROOT_SLACK * (1.0 + from.abs());
    // Outside at `from`: the first root after it is where the value reaches zero.
    let mut best = f64::INFINITY;
    let mut consider = |root: f64| {
        if root.is_finite() && root >= from - slack && root < best {
            best = root.max(from);
        }
    };
    if a == 0.0 {
        if b != 0.0 {
            consider(-c / b);
        }
    } else {
        let discriminant = b * b - 4.0 * a * c;
        if discriminant >= 0.0 {
            // The stable pair: q = -(b + sign(b) √D) / 2, roots q / a and c / q.
            let q = -0.5 * (b + b.signum() * discriminant.sqrt());
            consider(q / a);
            if q != 0.0 {
                consider(c / q);
            }
        }
    }
    best
}

/// The earliest τ ≥ `from` at which the parabola is inside every half-space `n · x ≤ d + inflate`
/// of `planes` (normal, offset), or infinity; or any τ beyond `until` once the answer is known to
/// lie beyond it; and the plane that last moved the answer on (`first` when none did). Each
/// plane can move the answer on past at most two of its roots, so this ends after at most
/// 2·planes + 1 rounds. The rounds begin at plane `first` (any index: one past the planes
/// begins at the first).
/// The answer is the same from any plane to rounding (each an early bound); begun at the plane that will decide it, the
/// rounds end one pass over the others later (begun elsewhere, the planes before the deciding
/// one are passed once before it and once after). A stream of particles meets a container's
/// region through the same plane particle after particle, so the caller keeps that plane.
pub(crate) fn earliest_inside_from(
    path: &Parabola,
    planes: &[(DVec3, f64)],
    first: usize,
    inflate: f64,
    range: (f64, f64),
) -> (f64, usize) {
    // Round and round the planes, each moving `t` on to where it holds, until every plane since
    // the last that moved it holds it; but a plane that holds at the point reached is passed
    // over without its quadratic: most do, and rounding either way only ends the rounds early
    // (never moves `t` on).
    let (from, until) = range;
    let count = planes.len();
    let mut t = from;
    let mut at = path.at(t);
    let mut holding = 0;
    let mut k = if first < count { first } else { 0 };
    let mut decided = first;
    while holding < count {
        let (n, d) = planes[k];
        let plane = k;
        k = if k + 1 == count { 0 } else { k + 1 };
        holding += 1;
        if n.dot(at) - d - inflate <= 0.0 {
            continue;
        }
        let next = next_inside(
            0.5 * n.dot(path.g),
            n.dot(path.v),
            n.dot(path.p) - d - inflate,
            t,
        );
        if next > t {
            t = next;
            decided = plane;
            if t > until {
                return (t, decided);
            }
            at = path.at(t);
            holding = 1;
        }
    }
    (t, decided)
}

/// [`earliest_inside_from`] for the box `lo..hi` grown by `inflate` on every side, its planes
/// taken in the order high x, y, z, then low x, y, z: each plane's check at the point reached
/// and its quadratic read straight off the path's coordinates.
pub(crate) fn earliest_inside_box(
    path: &Parabola,
    (lo, hi): (DVec3, DVec3),
    inflate: f64,
    (from, until): (f64, f64),
) -> f64 {
    let (g, v, p) = (path.g.to_array(), path.v.to_array(), path.p.to_array());
    let (lo, hi) = (lo.to_array(), hi.to_array());
    // The rounds of `earliest_inside_from`, begun at the first plane.
    let mut t = from;
    let mut at = path.at(t).to_array();
    let mut holding = 0;
    let mut plane = 0;
    while holding < 6 {
        let (k, high) = if plane < 3 {
            (plane, true)
        } else {
            (plane - 3, false)
        };
        plane = if plane == 5 { 0 } else { plane + 1 };
        holding += 1;
        let outside = if high {
            at[k] - hi[k] - inflate
        } else {
            -at[k] + lo[k] - inflate
        };
        if outside <= 0.0 {
            continue;
        }
        let next = if high {
            next_inside(0.5 * g[k], v[k], p[k] - hi[k] - inflate, t)
        } else {
            next_inside(0.5 * -g[k], -v[k], -p[k] + lo[k] - inflate, t)
        };
        if next > t {
            t = next;
            if t > until {
                return t;
            }
            at = path.at(t).to_array();
            holding = 1;
        }
    }
    t
}

/// The earliest τ ≥ 0 at which the parabola has moved `reach` (> 0) or more from its start
/// along the x or the z axis (the ground plane's axes), or infinity.
#[inline]
pub(crate) fn leaves_column(path: &Parabola, reach: f64) -> f64 {
    let mut first = f64::INFINITY;
    for (a, b) in [(path.g.x, path.v.x), (path.g.z, path.v.z)] {
        let a = 0.5 * a;
        first = first.min(if a == 0.0 {
            // Gravity along the ground plane's normal, as it mostly is: a straight line.
            reach / b.abs()
        } else {
            // x(τ) - x(0) ≥ reach, written -(…) ≤ 0; and x(τ) - x(0) ≤ -reach.
            next_inside(-a, -b, reach, 0.0).min(next_inside(a, b, reach, 0.0))
        });
    }
    first
}

/// The earliest τ ≥ `from` at which the parabola is in the half-space `n · x ≤ d + inflate`
/// (one plane of [`earliest_inside_from`], without its rounds), or infinity.
#[inline]
pub(crate) fn earliest_below(
    path: &Parabola,
    (n, d): (DVec3, f64),
    inflate: f64,
    from: f64,
) -> f64 {
    next_inside(
        0.5 * n.dot(path.g),
        n.dot(path.v),
        n.dot(path.p) - d - inflate,
        from,
    )
}

/// The range of `axis · p(τ)` over τ in `[from, to]` (`to` finite).
pub(crate) fn range_along(path: &Parabola, axis: DVec3, from: f64, to: f64) -> (f64, f64) {
    let (x0, x1) = (axis.dot(path.at(from)), axis.dot(path.at(to)));
    let (mut lo, mut hi) = (x0.min(x1), x0.max(x1));
    let a = axis.dot(path.g);
    if a != 0.0 {
        let apex = -axis.dot(path.v) / a;
        if apex > from && apex < to {
            let x = axis.dot(path.at(apex));
            lo = lo.min(x);
            hi = hi.max(x);
        }
    }
    (lo, hi)
}

/// The ground-plane (x, z) range of the parabola over τ in `[0, to]` (`to` finite), as a box of
/// unbounded height: [`range_along`] x and z, with the end worked out once.
#[inline]
pub(crate) fn ground_plane_range(path: &Parabola, to: f64) -> (DVec3, DVec3) {
    let end = path.at(to);
    let mut lo = DVec3::new(path.p.x.min(end.x), f64::NEG_INFINITY, path.p.z.min(end.z));
    let mut hi = DVec3::new(path.p.x.max(end.x), f64::INFINITY, path.p.z.max(end.z));
    // Under a tilted gravity the path turns back sideways at most once per axis.
    for (axis, a, v) in [(0, path.g.x, path.v.x), (2, path.g.z, path.v.z)] {
        let apex = -v / a;
        if a != 0.0 && apex > 0.0 && apex < to {
            let at = path.at(apex)[axis];
            lo[axis] = lo[axis].min(at);
            hi[axis] = hi[axis].max(at);
        }
    }
    (lo, hi)
}

/// Never: the step of a time that does not come.
pub(crate) const NEVER: u64 = u64::MAX;

/// The step that world time `t` falls in, counting from step `from`, which starts at `start`
/// (steps are `dt` long), or one step earlier when `t` is within rounding of a step's start:
/// the world adds `dt` to its time each step, so step starts carry that sum's rounding.
#[inline]
pub(crate) fn step_of(t: f64, from: u64, start: f64, dt: f64) -> u64 {
    if t == f64::INFINITY {
        return NEVER;
    }
    // By the step's reciprocal, worked out while `t` is: a product's rounding is far inside
    // the guard.
    let per_step = 1.0 / dt;
    let steps = (t - start) * per_step;
    // A thousandth of a step, and the rounding of `steps` additions to times of this size.
    let guard = 1e-3 + steps.abs() * 4.5e-16 * start.abs().max(t.abs()) * per_step;
    from.saturating_add((steps - guard).max(0.0) as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`earliest_inside_from`] begun at the first plane.
    fn earliest_inside(
        path: &Parabola,
        planes: &[(DVec3, f64)],
        inflate: f64,
        range: (f64, f64),
    ) -> f64 {
        earliest_inside_from(path, planes, 0, inflate, range).0
    }

    /// Brute force: the first sample time at which the parabola is inside all planes.
    fn sampled(path: &Parabola, planes: &[(DVec3, f64)], until: f64, samples: usize) -> f64 {
        (0..=samples)
            .map(|k| until * k as f64 / samples as f64)
            .find(|&t| {
                let p = path.at(t);
                planes.iter().all(|(n, d)| n.dot(p) <= *d)
            })
            .unwrap_or(f64::INFINITY)
    }

    /// A deterministic generator of numbers in [-0.5, 0.5) (an LCG).
    fn centred_uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }
    }

    /// A parabola from near (0, 1, 0) at up to about 1.7 m/s, under a gravity tilted a little.
    fn random_path(next: &mut impl FnMut() -> f64) -> Parabola {
        Parabola {
            p: DVec3::new(next(), next() + 1.0, next()),
            v: DVec3::new(next(), next(), next()) * 2.0,
            g: DVec3::new(next() * 0.5, -9.81, next() * 0.5),
        }
    }

    fn cube(centre: DVec3, half: f64) -> Vec<(DVec3, f64)> {
        [DVec3::X, DVec3::Y, DVec3::Z]
            .into_iter()
            .flat_map(|a| [(a, a.dot(centre) + half), (-a, -a.dot(centre) + half)])
            .collect()
    }

    #[test]
    fn never_later_than_a_sampled_entry_and_close_to_it() {
        let mut next = centred_uniform(99);
        let mut entered = 0;
        for _ in 0..2_000 {
            let path = random_path(&mut next);
            let planes = cube(
                DVec3::new(next(), next(), next()) * 0.5,
                0.1 + next().abs() * 0.2,
            );
            let exact = earliest_inside(&path, &planes, 0.0, (0.0, f64::INFINITY));
            let samples = 20_000;
            let found = sampled(&path, &planes, 1.0, samples);
            assert!(
                exact <= found,
                "{exact} after the sampled {found}: {path:?}"
            );
            if found.is_finite() {
                entered += 1;
                assert!(
                    found - exact <= 1.0 / samples as f64 + 1e-12,
                    "{exact} vs {found}"
                );
            } else if exact < 1.0 {
                // Inside between samples only: check the point itself.
                let p = path.at(exact);
                assert!(planes.iter().all(|(n, d)| n.dot(p) <= d + 1e-9), "{exact}");
            }
        }
        assert!(
            entered > 100,
            "only {entered} paths entered: the test tests little"
        );
    }

    #[test]
    fn begun_at_any_plane_the_time_is_the_same_and_its_deciding_plane_is_on_it() {
        let mut next = centred_uniform(17);
        let mut moved = 0;
        for _ in 0..2_000 {
            let path = random_path(&mut next);
            let planes = cube(
                DVec3::new(next(), next(), next()) * 0.5,
                0.1 + next().abs() * 0.2,
            );
            let (t, decided) = earliest_inside_from(&path, &planes, 0, 0.0, (0.0, 3.0));
            for first in 1..=planes.len() {
                let (from_here, _) = earliest_inside_from(&path, &planes, first, 0.0, (0.0, 3.0));
                // Beyond the range, any time beyond it.
                let beyond = t > 3.0 && from_here > 3.0;
                assert!(
                    beyond || from_here == t || (from_here - t).abs() <= 1e-12 * (1.0 + t.abs()),
                    "{from_here} begun at {first}, {t} at 0: {path:?}"
                );
            }
            if t > 0.0 && t <= 3.0 {
                moved += 1;
                // The time is where the path meets the deciding plane.
                let (n, d) = planes[decided];
                let off = n.dot(path.at(t)) - d;
                assert!(
                    off.abs() <= 1e-9,
                    "{off} off plane {decided} at {t}: {path:?}"
                );
                let (again, _) = earliest_inside_from(&path, &planes, decided, 0.0, (0.0, 3.0));
                assert_eq!(again.to_bits(), t.to_bits(), "{path:?}");
            }
        }
        assert!(moved > 100, "only {moved} paths entered later");
    }

    #[test]
    fn a_box_is_its_six_planes() {
        let mut next = centred_uniform(5);
        let mut entered = 0;
        for _ in 0..2_000 {
            let path = random_path(&mut next);
            let centre = DVec3::new(next(), next(), next()) * 0.5;
            let half = 0.1 + next().abs() * 0.2;
            let (lo, hi) = (centre - DVec3::splat(half), centre + DVec3::splat(half));
            let inflate = next().abs() * 1e-3;
            // The planes in the order the box takes them.
            let planes = [
                (DVec3::X, hi.x),
                (DVec3::Y, hi.y),
                (DVec3::Z, hi.z),
                (DVec3::NEG_X, -lo.x),
                (DVec3::NEG_Y, -lo.y),
                (DVec3::NEG_Z, -lo.z),
            ];
            let by_planes = earliest_inside(&path, &planes, inflate, (0.0, 3.0));
            let by_box = earliest_inside_box(&path, (lo, hi), inflate, (0.0, 3.0));
            assert_eq!(by_planes.to_bits(), by_box.to_bits(), "{path:?}");
            entered += usize::from(by_box < 3.0);
        }
        assert!(entered > 100, "only {entered} paths entered");
    }

    #[test]
    fn a_rising_then_falling_path_finds_its_second_visit() {
        // Thrown up through a slab y ∈ [1, 1.1] from below: inside at once at the crossing,
        // and again on the way down.
        let path = Parabola {
            p: DVec3::ZERO,
            v: DVec3::new(0.0, 5.0, 0.0),
            g: DVec3::new(0.0, -10.0, 0.0),
        };
        let slab = [(DVec3::Y, 1.1), (-DVec3::Y, -1.0)];
        let first = earliest_inside(&path, &slab, 0.0, (0.0, f64::INFINITY));
        assert!((path.at(first).y - 1.0).abs() < 1e-12, "{first}");
        // After the apex (0.5 s, 1.25 m) it comes down through y = 1.1.
        let again = earliest_inside(&path, &slab, 0.0, (0.5, f64::INFINITY));
        assert!(
            (path.at(again).y - 1.1).abs() < 1e-12 && again > 0.5,
            "{again}"
        );
    }

    #[test]
    fn the_step_of_a_time_errs_early_only_within_rounding() {
        assert_eq!(step_of(0.0105, 10, 0.010, 1e-3), 10);
        assert_eq!(step_of(0.0125, 10, 0.010, 1e-3), 12);
        // On a step's start, to rounding: the step before.
        assert_eq!(step_of(0.012, 10, 0.010, 1e-3), 11);
        assert_eq!(step_of(f64::INFINITY, 10, 0.010, 1e-3), NEVER);
        assert_eq!(step_of(0.005, 10, 0.010, 1e-3), 10);
    }

    #[test]
    fn a_column_is_left_when_the_path_has_moved_its_reach_sideways() {
        let path = Parabola {
            p: DVec3::ZERO,
            v: DVec3::new(1.0, 0.0, -0.5),
            g: DVec3::new(0.0, -9.81, 0.0),
        };
        assert!((leaves_column(&path, 0.1) - 0.1).abs() < 1e-12);
        let still = Parabola {
            v: DVec3::ZERO,
            ..path
        };
        assert_eq!(leaves_column(&still, 0.1), f64::INFINITY);
        // Under a tilted gravity the path bends sideways: x = ½ g_x τ² reaches 0.1 at τ = √0.2.
        let tilted = Parabola {
            g: DVec3::new(1.0, -9.81, 0.0),
            ..still
        };
        assert!((leaves_column(&tilted, 0.1) - 0.2f64.sqrt()).abs() < 1e-12);
        let plane = (DVec3::Y, -1.0);
        let landing = earliest_below(&path, plane, 0.0, 0.0);
        let by_rounds = earliest_inside(&path, &[plane], 0.0, (0.0, f64::INFINITY));
        assert_eq!(landing.to_bits(), by_rounds.to_bits());
        let (lo, hi) = range_along(&path, DVec3::Y, 0.0, 1.0);
        assert!((lo + 4.905).abs() < 1e-12 && hi == 0.0, "{lo} {hi}");
        // The ground-plane range is range_along's x and z, turning back included.
        for path in [
            path,
            tilted,
            Parabola {
                v: DVec3::new(-0.5, 1.0, 0.3),
                ..tilted
            },
        ] {
            let (lo, hi) = ground_plane_range(&path, 0.9);
            for (k, axis) in [(0, DVec3::X), (2, DVec3::Z)] {
                let along = range_along(&path, axis, 0.0, 0.9);
                assert_eq!((lo[k], hi[k]), along, "{path:?}");
            }
            assert!(lo.y == f64::NEG_INFINITY && hi.y == f64::INFINITY);
        }
    }
}
