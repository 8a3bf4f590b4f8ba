//! Each container's regions as the half-spaces that bound them (local frame), for finding when
//! a particle's parabola can first be inside one (`scheduling`). Coplanar faces (a wall quad's
//! two triangles, the mouth's fan) give one plane. Dropping a plane only enlarges the region,
//! so the near-duplicates dropped here can only make an event earlier. Also the box around
//! every region's vertices (local frame), which a path must meet to enter a region (`capture`).
//! Built once per scene.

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
            for plane in region.cavity.face_planes() {
                let known = planes[start..].iter().any(|(n, d)| {
                    (*n - plane.normal).abs().max_element() <= SAME_PLANE
                        && (d - plane.offset).abs() <= SAME_PLANE * scale
                });
                if !known {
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
