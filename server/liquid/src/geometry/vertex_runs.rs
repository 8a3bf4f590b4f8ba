//! A cavity's vertices in runs of consecutive indices, each with a sphere around it, so that
//! "the first vertex beyond this plane" skips every run wholly behind the plane: convexity
//! checks cost about vertices + planes × (runs + the vertices near each plane) on a mesh whose
//! neighbouring indices lie near each other (every built-in shape), instead of vertices ×
//! planes. Owns the runs only; what counts as convex is the callers'.

use glam::DVec3;

/// Vertices per run.
const RUN: usize = 32;

#[derive(Clone, Debug)]
pub(super) struct VertexRuns {
    /// Centre and radius of each run's sphere.
    spheres: Vec<(DVec3, f64)>,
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
            .collect();
        VertexRuns { spheres }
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

    #[test]
    fn runs_find_the_same_first_vertex_as_a_scan_of_every_vertex() {
        // A ring of vertices (neighbours near each other) and a scattered cloud.
        let ring: Vec<DVec3> = (0..1000)
            .map(|k| f64::from(k) * std::f64::consts::TAU / 1000.0)
            .map(|a| DVec3::new(a.cos(), 0.1 * (3.0 * a).sin(), a.sin()))
            .collect();
        let cloud: Vec<DVec3> = (0..1000)
            .map(f64::from)
            .map(|k| DVec3::new((k * 1.7).sin(), (k * 2.3).cos(), (k * 0.37).sin()))
            .collect();
        for vertices in [ring, cloud] {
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
