//! Each container's regions as the half-spaces that bound them (local frame), for finding when
//! a particle's parabola can first be inside one (`scheduling`). Coplanar faces (a wall quad's
//! two triangles, the mouth's fan) give one plane. Dropping a plane only enlarges the region,
//! so the near-duplicates dropped here can only make an event earlier. Also the box around
//! every region's vertices (local frame), which a path must meet to enter a region (`capture`).
//! Built once per scene.

use std::collections::HashMap;

use crate::geometry::RegionTree;
use glam::DVec3;

/// Planes whose normals and offsets agree this closely (offsets relative to the cavity's size)
/// are one plane.
const SAME_PLANE: f64 = 1e-9;

#[derive(Clone, Debug)]
pub(crate) struct Hull {
    /// (normal, offset) of every region's planes, region after region.
    planes: Vec<(DVec3, f64)>,
    /// `planes[ranges[r].0 .. ranges[r].1]` bound region r.
    ranges: Vec<(u32, u32)>,
    /// The box around all regions' vertices (local frame).
    local_box: (DVec3, DVec3),
}

/// Whether two planes are one (normals within [`SAME_PLANE`] in every component, offsets
/// within it relative to the region's size).
fn same_plane((n, d): (DVec3, f64), normal: DVec3, offset: f64, scale: f64) -> bool {
    (n - normal).abs().max_element() <= SAME_PLANE && (d - offset).abs() <= SAME_PLANE * scale
}

/// A region's planes kept so far, by their normal's x in buckets twice [`SAME_PLANE`] wide,
/// so that a plane is compared only with the few whose normal's x is within `SAME_PLANE` of
/// its own (those of its bucket and the two beside it) instead of with every plane kept: the
/// same answer as comparing with all, at about the cost of one comparison a plane, not one a
/// plane kept (20,000 faces took seconds).
#[derive(Default)]
struct KnownPlanes(HashMap<i64, Vec<usize>>);

impl KnownPlanes {
    fn bucket(normal: DVec3) -> i64 {
        (normal.x / (2.0 * SAME_PLANE)).floor() as i64
    }

    fn has(&self, planes: &[(DVec3, f64)], normal: DVec3, offset: f64, scale: f64) -> bool {
        let bucket = Self::bucket(normal);
        (bucket - 1..=bucket + 1)
            .filter_map(|b| self.0.get(&b))
            .flatten()
            .any(|&k| same_plane(planes[k], normal, offset, scale))
    }

    fn add(&mut self, index: usize, normal: DVec3) {
        self.0.entry(Self::bucket(normal)).or_default().push(index);
    }
}

impl Hull {
    pub(crate) fn of(regions: &RegionTree) -> Hull {
        let mut planes: Vec<(DVec3, f64)> = Vec::new();
        let mut ranges = Vec::new();
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for region in regions.regions() {
            for &v in region.cavity.vertices() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
            let start = planes.len();
            let scale = region
                .cavity
                .bounding_sphere()
                .radius
                .max(f64::MIN_POSITIVE);
            let mut known = KnownPlanes::default();
            for plane in region.cavity.face_planes() {
                if !known.has(&planes, plane.normal, plane.offset, scale) {
                    known.add(planes.len(), plane.normal);
                    planes.push((plane.normal, plane.offset));
                }
            }
            ranges.push((start as u32, planes.len() as u32));
        }
        Hull {
            planes,
            ranges,
            local_box: (lo, hi),
        }
    }

    /// The box around all regions' vertices, in the container's frame.
    pub(crate) fn local_box(&self) -> (DVec3, DVec3) {
        self.local_box
    }

    pub(crate) fn regions(&self) -> usize {
        self.ranges.len()
    }

    /// The half-spaces bounding region `r`.
    pub(crate) fn region(&self, r: usize) -> &[(DVec3, f64)] {
        let (start, end) = self.ranges[r];
        &self.planes[start as usize..end as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::concave_shapes::{bottle, lathe_regions};
    use crate::geometry::shapes::{cuboid, cylinder};

    /// Each region's planes by comparing every face's plane with every plane kept before it:
    /// what the buckets must keep, in the same order.
    fn planes_one_by_one(regions: &RegionTree) -> Vec<(DVec3, f64)> {
        let mut planes: Vec<(DVec3, f64)> = Vec::new();
        for region in regions.regions() {
            let start = planes.len();
            let scale = region.cavity.bounding_sphere().radius;
            for plane in region.cavity.face_planes() {
                let known = planes[start..]
                    .iter()
                    .any(|&p| same_plane(p, plane.normal, plane.offset, scale));
                if !known {
                    planes.push((plane.normal, plane.offset));
                }
            }
        }
        planes
    }

    #[test]
    fn the_buckets_keep_the_planes_a_comparison_with_every_kept_plane_keeps() {
        let profile = [(0.035, 0.0), (0.04, 0.03), (0.042, 0.07), (0.043, 0.1)];
        let trees = [
            RegionTree::single(cylinder(0.04, 0.1, 12).unwrap()),
            RegionTree::single(cylinder(0.04, 0.1, 4096).unwrap()),
            RegionTree::single(cuboid(DVec3::new(0.1, 0.2, 0.05)).unwrap()),
            bottle(0.035, 0.1, 0.03, 0.012, 0.04, 16).unwrap(),
            lathe_regions(&profile, 2500).unwrap(),
        ];
        for tree in &trees {
            let want = planes_one_by_one(tree);
            let hull = Hull::of(tree);
            assert_eq!(hull.planes, want);
            assert!(
                hull.planes.len()
                    < tree
                        .regions()
                        .iter()
                        .map(|r| r.cavity.triangles().len())
                        .sum()
            );
        }
    }
}
