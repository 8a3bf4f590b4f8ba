//! Points (a cavity's vertices, its mouth's loop) in runs of consecutive indices, each with a
//! sphere around it, so that "the first vertex beyond this plane" and "the lowest point along
//! this direction" skip every run wholly behind the plane or above the lowest found: convexity
//! checks cost about vertices + planes × (runs + the vertices near each plane) on a mesh whose
//! neighbouring indices lie near each other (every built-in shape), instead of vertices ×
//! planes, and a lowest point about runs + the points near it. The answers are those of a scan
//! of every point in order, bit for bit. Owns the runs only; what counts as convex, lowest or
//! tied is the callers'.

use glam::DVec3;

/// Vertices per run.
const RUN: usize = 32;

/// A run's lower bound along a direction is lowered by this fraction of the run's distance
/// from the origin: far beyond the rounding of any height computed in it (a few ulps), so a
/// run skipped for lying above a height holds no point whose computed height is not above it.
const ROUNDING_SLACK: f64 = 1e-12;

#[derive(Clone, Debug)]
pub(super) struct VertexRuns {
    /// Centre and radius of each run's sphere, for the planes of convexity checks.
    spheres: Vec<(DVec3, f64)>,
    /// Centre and half extents of each run's box, for heights along a direction: tighter
    /// than the sphere for a run along a flat ring (a cup's rim or base), whose heights barely
    /// differ at a small tilt.
    boxes: Vec<(DVec3, DVec3)>,
    /// Each box's rounding slack (for a unit direction).
    slacks: Vec<f64>,
}

impl VertexRuns {
    pub fn new(vertices: &[DVec3]) -> VertexRuns {
        let spheres = vertices
            .chunks(RUN)
            .map(|run| {
                let center = run.iter().copied().sum::<DVec3>() / run.len() as f64;
                let radius = run.iter().map(|v| v.distance(center)).fold(0.0, f64::max);
                (center, radius)
            })
            .collect::<Vec<_>>();
        let boxes: Vec<(DVec3, DVec3)> = vertices
            .chunks(RUN)
            .map(|run| {
                let lo = run.iter().copied().fold(DVec3::INFINITY, DVec3::min);
                let hi = run.iter().copied().fold(DVec3::NEG_INFINITY, DVec3::max);
                let center = 0.5 * (lo + hi);
                let half = run
                    .iter()
                    .fold(DVec3::ZERO, |h, v| h.max((*v - center).abs()));
                (center, half)
            })
            .collect();
        let slacks = boxes
            .iter()
            .map(|&(center, half)| ROUNDING_SLACK * (center.length() + half.length()))
            .collect();
        VertexRuns {
            spheres,
            boxes,
            slacks,
        }
    }

    /// How far run `k`'s heights along `up` may stand from its box centre's, rounding
    /// included; `length` is `|up|`.
    fn run_reach(&self, k: usize, up: DVec3, length: f64) -> f64 {
        up.abs().dot(self.boxes[k].1) * 1.01 + length * self.slacks[k]
    }

    /// A height along `up` at or below every computed height `up · p` of run `k`'s points.
    fn run_floor(&self, k: usize, up: DVec3, length: f64) -> f64 {
        up.dot(self.boxes[k].0) - self.run_reach(k, up, length)
    }

    /// A height along `up` at or above every computed height `up · p` of run `k`'s points.
    fn run_ceiling(&self, k: usize, up: DVec3, length: f64) -> f64 {
        up.dot(self.boxes[k].0) + self.run_reach(k, up, length)
    }

    /// [`VertexRuns::lowest`] and [`VertexRuns::highest`] together: for one run, from one
    /// scan of its points.
    pub fn extent(&self, points: &[DVec3], up: DVec3) -> ((usize, f64), f64) {
        if self.boxes.len() > 1 {
            return (self.lowest(points, up), self.highest(points, up));
        }
        let (mut lowest, mut highest) = ((0, f64::INFINITY), f64::NEG_INFINITY);
        for (i, p) in points.iter().enumerate() {
            let h = up.dot(*p);
            if h < lowest.1 {
                lowest = (i, h);
            }
            highest = highest.max(h);
        }
        (lowest, highest)
    }

    /// The highest height `up · p` over `points` (finite, not empty, `up` finite) as
    /// `f64::max` folds them in index order from −∞, bit for bit (a zero's sign included):
    /// runs wholly below the highest of the run reaching highest are left out, which cannot
    /// change the fold, since `max` keeps the larger of two different numbers.
    pub fn highest(&self, points: &[DVec3], up: DVec3) -> f64 {
        if self.spheres.len() == 1 {
            return points
                .iter()
                .fold(f64::NEG_INFINITY, |m, p| m.max(up.dot(*p)));
        }
        let length = up.length();
        let tallest = (0..self.spheres.len())
            .map(|k| (k, self.run_ceiling(k, up, length)))
            .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a })
            .0;
        let start = tallest * RUN;
        let bound = points[start..(start + RUN).min(points.len())]
            .iter()
            .map(|p| up.dot(*p))
            .fold(f64::NEG_INFINITY, f64::max);
        let mut highest = f64::NEG_INFINITY;
        for k in 0..self.spheres.len() {
            if self.run_ceiling(k, up, length) < bound {
                continue;
            }
            let start = k * RUN;
            for p in &points[start..(start + RUN).min(points.len())] {
                highest = highest.max(up.dot(*p));
            }
        }
        highest
    }

    /// `visit(i, up · points[i])` for every point whose height along finite `up` is at most
    /// `limit`, in index order; some points above `limit` are visited too (those of runs
    /// that reach below it).
    pub fn visit_below(
        &self,
        points: &[DVec3],
        up: DVec3,
        limit: f64,
        mut visit: impl FnMut(usize, f64),
    ) {
        let length = up.length();
        // One run is read whole: its bound would cost more than it saves.
        let runs = self.boxes.len();
        for k in 0..runs {
            if runs > 1 && self.run_floor(k, up, length) > limit {
                continue;
            }
            let start = k * RUN;
            let run = &points[start..(start + RUN).min(points.len())];
            for (i, p) in run.iter().enumerate() {
                visit(start + i, up.dot(*p));
            }
        }
    }

    /// The lowest height `up · p` over `points` (finite, not empty, `up` finite) and the first
    /// point at it: a scan of every point in order, keeping the first strictly lower. The run
    /// reaching lowest gives a first bound; only runs reaching below it are scanned.
    pub fn lowest(&self, points: &[DVec3], up: DVec3) -> (usize, f64) {
        let first_lowest = |lowest: (usize, f64), (i, h): (usize, f64)| {
            if h < lowest.1 { (i, h) } else { lowest }
        };
        if self.spheres.len() == 1 {
            let heights = points.iter().map(|p| up.dot(*p)).enumerate();
            return heights.fold((0, f64::INFINITY), first_lowest);
        }
        let length = up.length();
        let deepest = (0..self.spheres.len())
            .map(|k| (k, self.run_floor(k, up, length)))
            .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a })
            .0;
        let start = deepest * RUN;
        let bound = points[start..(start + RUN).min(points.len())]
            .iter()
            .map(|p| up.dot(*p))
            .fold(f64::INFINITY, f64::min);
        let mut lowest = (0, f64::INFINITY);
        self.visit_below(points, up, bound, |i, h| {
            lowest = first_lowest(lowest, (i, h))
        });
        lowest
    }

    /// The lowest-indexed vertex whose distance `normal · v − offset` exceeds `tolerance`
    /// (> 0), with that distance: the same answer as testing every vertex in order. A run is
    /// skipped only when its whole sphere lies more than half the tolerance behind the plane,
    /// far beyond the rounding of any distance computed in it.
    pub fn first_beyond(
        &self,
        vertices: &[DVec3],
        normal: DVec3,
        offset: f64,
        tolerance: f64,
    ) -> Option<(usize, f64)> {
        let reach = normal.length() * 1.01;
        for (k, &(center, radius)) in self.spheres.iter().enumerate() {
            if normal.dot(center) - offset + reach * radius <= 0.5 * tolerance {
                continue;
            }
            let start = k * RUN;
            let run = &vertices[start..(start + RUN).min(vertices.len())];
            let beyond = run
                .iter()
                .map(|v| normal.dot(*v) - offset)
                .enumerate()
                .find(|&(_, d)| d > tolerance);
            if let Some((i, d)) = beyond {
                return Some((start + i, d));
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every vertex in order, as the runs must answer.
    fn first_beyond_one_by_one(
        vertices: &[DVec3],
        normal: DVec3,
        offset: f64,
        tolerance: f64,
    ) -> Option<(usize, f64)> {
        vertices
            .iter()
            .map(|v| normal.dot(*v) - offset)
            .enumerate()
            .find(|&(_, d)| d > tolerance)
    }

    /// A ring of vertices (neighbours near each other) and a scattered cloud.
    fn ring_and_cloud() -> [Vec<DVec3>; 2] {
        let ring: Vec<DVec3> = (0..1000)
            .map(|k| f64::from(k) * std::f64::consts::TAU / 1000.0)
            .map(|a| DVec3::new(a.cos(), 0.1 * (3.0 * a).sin(), a.sin()))
            .collect();
        let cloud: Vec<DVec3> = (0..1000)
            .map(f64::from)
            .map(|k| DVec3::new((k * 1.7).sin(), (k * 2.3).cos(), (k * 0.37).sin()))
            .collect();
        [ring, cloud]
    }

    #[test]
    fn runs_find_the_same_lowest_and_highest_as_a_scan_of_every_vertex() {
        let [ring, cloud] = ring_and_cloud();
        // A flat ring: every vertex ties upright, and whole runs tie at a slight tilt.
        let flat: Vec<DVec3> = ring.iter().map(|v| DVec3::new(v.x, 0.25, v.z)).collect();
        for vertices in [ring, cloud, flat] {
            let runs = VertexRuns::new(&vertices);
            let mut ups = vec![DVec3::Y, -DVec3::Y, DVec3::X, DVec3::new(1e-300, 1.0, 0.0)];
            ups.extend((0..200).map(f64::from).map(|k| {
                DVec3::new((k * 0.9).sin(), (k * 1.1).cos(), (k * 0.3).sin()) * (1.0 + k)
            }));
            for up in ups {
                let scan = vertices
                    .iter()
                    .map(|v| up.dot(*v))
                    .enumerate()
                    .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
                assert_eq!(runs.lowest(&vertices, up), scan, "up {up}");
                let highest = vertices
                    .iter()
                    .fold(f64::NEG_INFINITY, |m, v| m.max(up.dot(*v)));
                assert_eq!(
                    runs.highest(&vertices, up).to_bits(),
                    highest.to_bits(),
                    "up {up}"
                );
                // One run, as a small cavity has: the scan of both at once.
                let few = &vertices[..20];
                let (lowest, highest) = VertexRuns::new(few).extent(few, up);
                let scan = few
                    .iter()
                    .map(|v| up.dot(*v))
                    .enumerate()
                    .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
                let top = few.iter().fold(f64::NEG_INFINITY, |m, v| m.max(up.dot(*v)));
                assert_eq!(
                    (lowest, highest.to_bits()),
                    (scan, top.to_bits()),
                    "up {up}"
                );
            }
        }
    }

    #[test]
    fn runs_find_the_same_first_vertex_as_a_scan_of_every_vertex() {
        for vertices in ring_and_cloud() {
            let runs = VertexRuns::new(&vertices);
            for k in 0..200 {
                let k = f64::from(k);
                let normal = DVec3::new((k * 0.9).sin(), (k * 1.1).cos(), (k * 0.3).sin());
                let normal = normal.normalize();
                // Planes through a vertex, just outside one and through the middle.
                let offset = normal.dot(vertices[(k as usize * 37) % vertices.len()])
                    + [0.0, 1e-9, -1e-12, 0.5][k as usize % 4];
                let tolerance = 2e-9;
                assert_eq!(
                    runs.first_beyond(&vertices, normal, offset, tolerance),
                    first_beyond_one_by_one(&vertices, normal, offset, tolerance),
                    "plane {k}"
                );
            }
        }
    }
}
