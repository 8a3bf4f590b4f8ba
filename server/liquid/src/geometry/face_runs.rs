//! A cavity's faces in runs of consecutive indices, each with a box around its vertices and
//! the sums its faces add to the exact kernel when a level lies wholly above them, so that a
//! pass over the mesh at one level (`orientation`) adds a run below the level and skips a run
//! above it in a few operations, and reads the faces of the runs the level cuts only. Owns the
//! runs only; what a face adds is `orientation`'s.

use glam::DVec3;

/// Faces per run: a 20,000-face cup is swept in 313 runs, a 48-face cup in one.
pub(super) const RUN: usize = 64;

/// A run's box is widened by this fraction of its distance from the origin and of the
/// cavity's lowest vertex's: far beyond the rounding of any height computed in it (a few
/// ulps), so a run counted wholly below (above) a level holds no face whose computed heights
/// are not below (above) it.
const ROUNDING_SLACK: f64 = 1e-12;

#[derive(Clone, Debug, Default)]
pub(super) struct FaceRuns {
    runs: Vec<FaceRun>,
}

/// One run's box (centre, half extents, `|centre| + |half|`) and its faces' sums: `Σ m` and
/// `Σ m · (a − centre)`, `m` a face's area vector and `a` its first vertex.
#[derive(Clone, Copy, Debug)]
struct FaceRun {
    center: DVec3,
    half: DVec3,
    reach_of_rounding: f64,
    area_sum: DVec3,
    offset: f64,
}

/// One run along one up direction, heights relative to the cavity's lowest vertex: bounds
/// on its vertices' computed heights, and what its faces add wholly below a level, `Σ m · up`
/// and `Σ m · (a − lowest)` (`m · (a − lowest)` is the same for every point `a` of a face).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct RunAlong {
    pub lo: f64,
    pub hi: f64,
    pub u: f64,
    pub w: f64,
}

impl FaceRuns {
    pub fn new(vertices: &[DVec3], triangles: &[[u32; 3]], area_vectors: &[DVec3]) -> FaceRuns {
        let runs = triangles
            .chunks(RUN)
            .zip(area_vectors.chunks(RUN))
            .map(|(faces, areas)| {
                let corners = || faces.iter().flatten().map(|&i| vertices[i as usize]);
                let lo = corners().fold(DVec3::INFINITY, DVec3::min);
                let hi = corners().fold(DVec3::NEG_INFINITY, DVec3::max);
                let center = 0.5 * (lo + hi);
                let half = corners().fold(DVec3::ZERO, |h, v| h.max((v - center).abs()));
                let area_sum = areas.iter().copied().sum::<DVec3>();
                let offset = faces
                    .iter()
                    .zip(areas)
                    .map(|(tri, m)| m.dot(vertices[tri[0] as usize] - center))
                    .sum();
                FaceRun {
                    center,
                    half,
                    reach_of_rounding: center.length() + half.length(),
                    area_sum,
                    offset,
                }
            })
            .collect();
        FaceRuns { runs }
    }

    pub fn len(&self) -> usize {
        self.runs.len()
    }

    /// Every run along finite `up`, heights above `lowest` (a vertex of the cavity).
    pub fn along(&self, up: DVec3, lowest: DVec3) -> impl Iterator<Item = RunAlong> + '_ {
        let (abs_up, length) = (up.abs(), up.length());
        let lowest_reach = lowest.length();
        self.runs.iter().map(move |r| {
            let center = up.dot(r.center - lowest);
            let reach = abs_up.dot(r.half) * 1.01
                + length * ROUNDING_SLACK * (r.reach_of_rounding + lowest_reach);
            RunAlong {
                lo: center - reach,
                hi: center + reach,
                u: r.area_sum.dot(up),
                w: r.offset + r.area_sum.dot(r.center - lowest),
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes::lathe;
    use glam::DQuat;

    /// Directions tilted every way, exactly upright and upside down among them.
    fn directions() -> impl Iterator<Item = DVec3> {
        (0..60).map(|k| {
            let (a, b) = (0.11 * k as f64, 0.37 * k as f64);
            DQuat::from_euler(glam::EulerRot::XZY, a, b, 0.0) * DVec3::Y * (1.0 + 0.1 * b.sin())
        })
    }

    /// A fine cup far from the origin: every face's heights, as the kernel computes them,
    /// lie within its run's bounds, and a run's sums are its faces' within rounding.
    #[test]
    fn a_runs_bounds_hold_its_faces_heights_and_its_sums_are_its_faces() {
        let cup = lathe(&[(0.035, 0.0), (0.04, 0.03), (0.043, 0.1)], 300).unwrap();
        let shift = DVec3::new(3.0, -2.0, 5.0);
        let vertices: Vec<DVec3> = cup.vertices.iter().map(|v| *v + shift).collect();
        let runs = FaceRuns::new(&vertices, &cup.triangles, &cup.area_vectors);
        assert_eq!(runs.len(), cup.triangles.len().div_ceil(RUN));
        for up in directions() {
            let lowest = vertices[(up.x.abs() * 1e3) as usize % vertices.len()];
            let height = |i: u32| up.dot(vertices[i as usize] - lowest);
            for (k, run) in runs.along(up, lowest).enumerate() {
                let faces = k * RUN..((k + 1) * RUN).min(cup.triangles.len());
                let (mut u, mut w) = (0.0, 0.0);
                for f in faces {
                    let tri = cup.triangles[f];
                    for h in tri.map(height) {
                        assert!(run.lo <= h && h <= run.hi, "run {k} along {up}: {h}");
                    }
                    let m = cup.area_vectors[f];
                    u += m.dot(up);
                    w += m.dot(vertices[tri[0] as usize] - lowest);
                }
                let scale = 1e-12 * (1.0 + w.abs());
                assert!((run.u - u).abs() <= 1e-12, "run {k} along {up}");
                assert!((run.w - w).abs() <= scale, "run {k} along {up}");
            }
        }
    }
}
