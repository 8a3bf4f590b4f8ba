//! Clipping: the cavity by the half-space `up · x <= h` (the reference volume 2.4 and section
//! area that the exact kernel of `orientation` is checked against, and the section polygon)
//! and a segment by the face planes (capture through the mouth, 2.2.1).
//!
//! Volume is the divergence theorem over the clipped closed surface: each face clipped to the
//! half-space contributes the signed tetrahedra of its fan to an apex `q` on the cutting plane.
//! The cap that closes the clipped surface lies in that plane, so its tetrahedra are flat and it
//! contributes exactly zero: no cap polygon has to be built, and horizontal faces, vertices on
//! the plane and non-convex cavities need no special case.

use glam::DVec3;

use super::mesh::Cavity;
use super::orientation::Extent;
use super::primitives::SegmentEntry;

impl Cavity {
    /// Exact volume of the cavity where `up · x <= h` (eq. 2.4), clamped to `[0, volume]`
    /// against rounding. Non-finite input gives 0 (or the full volume for `h = +∞`). The
    /// exact kernel along `up` (prepared once per direction, see `orientation`).
    pub fn volume_below(&self, up: DVec3, h: f64) -> f64 {
        if !up.is_finite() || h.is_nan() {
            return 0.0;
        }
        self.along(up, |o| {
            if h <= o.extent.lo {
                0.0
            } else if h >= o.extent.hi {
                self.volume
            } else {
                o.volume_at(&self.face_mesh(), h - o.extent.lo)
                    .clamp(0.0, self.volume)
            }
        })
    }

    /// Exact area of the cross-section `up · x = h` for a unit `up` (the derivative of
    /// `volume_below`; at a horizontal face, the derivative from above). 0 outside the
    /// height range.
    pub fn section_area(&self, up: DVec3, h: f64) -> f64 {
        if !up.is_finite() || !h.is_finite() || up.length_squared() == 0.0 {
            return 0.0;
        }
        self.along(up, |o| {
            if h < o.extent.lo || h >= o.extent.hi {
                0.0
            } else {
                o.measure(&self.face_mesh(), h - o.extent.lo).slope.max(0.0)
            }
        })
    }

    /// [`Cavity::volume_below`] by clipping every face: the reference the exact kernel is
    /// tested and benchmarked against.
    pub fn clipped_volume_below(&self, up: DVec3, h: f64) -> f64 {
        let extent = self.extent(up);
        if !up.is_finite() || h.is_nan() || h <= extent.lo {
            0.0
        } else if h >= extent.hi {
            self.volume
        } else {
            self.clip_measure(up, h, &extent).0.clamp(0.0, self.volume)
        }
    }

    /// [`Cavity::section_area`] by clipping every face (the reference, as above).
    pub fn clipped_section_area(&self, up: DVec3, h: f64) -> f64 {
        if !up.is_finite() || !h.is_finite() || up.length_squared() == 0.0 {
            return 0.0;
        }
        self.clip_measure(up, h, &self.extent(up)).1
    }

    /// Volume below and section area at `up · x = h`, in one pass over the faces.
    ///
    /// Works relative to the lowest vertex, with the apex straight above it on the plane: a
    /// small volume then comes out to full relative precision, because neither the plane's
    /// height nor the apex is rounded at the scale of the container's coordinates.
    fn clip_measure(&self, up: DVec3, h: f64, extent: &Extent) -> (f64, f64) {
        let origin = extent.lowest;
        let rise = h - extent.lo;
        let apex = rise / up.length_squared() * up;
        let (mut six_volume, mut twice_area) = (0.0, 0.0);
        for tri in &self.triangles {
            let r = tri.map(|i| self.vertices[i as usize] - origin);
            let d = r.map(|x| up.dot(x) - rise);
            // Most faces lie wholly above the plane: skip them before any more arithmetic.
            if d[0] > 0.0 && d[1] > 0.0 && d[2] > 0.0 {
                continue;
            }
            let (v, a) = clip_face(*tri, r.map(|x| x - apex), d, up);
            six_volume += v;
            twice_area += a;
        }
        (six_volume / 6.0, 0.5 * twice_area)
    }

    /// The cross-section polygon `up · x = h` of the convex cavity, in order (counter-clockwise
    /// seen from along `up`), into `out` (cleared first; no allocation once `out` has capacity
    /// for one point per face). Empty unless `h` is strictly inside the height range.
    pub fn section_polygon(&self, up: DVec3, h: f64, out: &mut Vec<DVec3>) {
        out.clear();
        let (lo, hi) = self.height_range(up);
        if !(h > lo && h < hi) {
            return;
        }
        // Each cut edge is the exit edge of exactly one of its two faces: collect exits.
        for tri in &self.triangles {
            let p = tri.map(|i| self.vertices[i as usize]);
            let d = p.map(|x| up.dot(x) - h);
            for k in 0..3 {
                let j = (k + 1) % 3;
                if d[k] <= 0.0 && d[j] > 0.0 {
                    out.push(crossing((tri[k], p[k], d[k]), (tri[j], p[j], d[j])));
                }
            }
        }
        let Some(&first) = out.first() else { return };
        let center = out.iter().copied().sum::<DVec3>() / out.len() as f64;
        let e1 = up.any_orthonormal_vector();
        let e2 = up.cross(e1);
        let angle = |p: &DVec3| {
            let r = *p - center;
            r.dot(e2).atan2(r.dot(e1))
        };
        out.sort_unstable_by(|a, b| angle(a).total_cmp(&angle(b)));
        // Vertices lying on the plane are the exit point of several faces: keep one copy.
        let tolerance = 1e-12 * self.scale;
        out.dedup_by(|b, a| a.distance(*b) <= tolerance);
        if out.len() > 1 && out[out.len() - 1].distance(out[0]) <= tolerance {
            out.pop();
        }
        if out.is_empty() {
            out.push(first);
        }
    }

    /// Whether `p` is inside the (convex) cavity, boundary included.
    pub fn contains(&self, p: DVec3) -> bool {
        self.facets
            .iter()
            .all(|f| f.plane.normal.dot(p) <= f.plane.offset)
    }

    /// Whether `p` is strictly inside the (convex) cavity: on a face plane counts as outside,
    /// as [`Cavity::segment_entry`] decides.
    pub fn strictly_contains(&self, p: DVec3) -> bool {
        self.facets
            .iter()
            .all(|f| f.plane.normal.dot(p) < f.plane.offset)
    }

    /// First entry of the segment `a → b` into the open interior of the convex cavity, if `a`
    /// is not already in it (Cyrus-Beck against the face planes; coplanar faces are one plane).
    ///
    /// The boundary is outside, so a path on it is decided as one just outside: a path in a
    /// face's plane never enters through that plane, a path that only touches the boundary
    /// (grazing an edge, ending on a face) does not enter, and a path starting on a face and
    /// moving in enters there at `t = 0`. An entry exactly through an edge or vertex of the
    /// mouth is through the wall that shares it (the mouth is open, its rim is wall), as a path
    /// moved outward by any amount would be; between walls, the lower facet index wins.
    pub fn segment_entry(&self, a: DVec3, b: DVec3) -> Option<SegmentEntry> {
        let entry = self.facet_entry(a, b)?;
        Some(SegmentEntry {
            t: entry.t,
            face: self.entry_face(a, b, &entry),
            through_mouth: entry.through_mouth,
        })
    }

    /// [`Cavity::segment_entry`] up to the face: which coplanar group it enters through. The
    /// face within the group costs a pass over the group (a mouth's fan), so it is found only
    /// when asked for (`entry_face`).
    pub(crate) fn facet_entry(&self, a: DVec3, b: DVec3) -> Option<FacetEntry> {
        if !(a.is_finite() && b.is_finite()) {
            return None;
        }
        let dir = b - a;
        let (mut t_in, mut t_out) = (0.0_f64, 1.0_f64);
        let mut entering: Option<usize> = None;
        for (k, facet) in self.facets.iter().enumerate() {
            let dist = facet.plane.normal.dot(a) - facet.plane.offset;
            let rate = facet.plane.normal.dot(dir);
            if dist >= 0.0 {
                if rate >= 0.0 {
                    return None; // on or outside this plane and not moving in
                }
                let t = -dist / rate;
                let later = match entering {
                    None => true,
                    Some(e) => t > t_in || (t == t_in && self.facets[e].through_mouth),
                };
                if later {
                    t_in = t;
                    entering = Some(k);
                }
            } else if rate > 0.0 {
                t_out = t_out.min(-dist / rate);
            }
            if t_in >= t_out {
                return None;
            }
        }
        let facet = entering?;
        Some(FacetEntry {
            t: t_in,
            facet,
            through_mouth: self.facets[facet].through_mouth,
        })
    }

    /// The face that the segment `a → b` enters through, `entry` being its `facet_entry`.
    pub(crate) fn entry_face(&self, a: DVec3, b: DVec3, entry: &FacetEntry) -> u32 {
        let point = a + entry.t * (b - a);
        self.face_containing(self.facets[entry.facet].faces.clone(), point)
    }

    /// The face of a coplanar group that best contains `point` (largest least barycentric).
    fn face_containing(&self, faces: std::ops::Range<usize>, point: DVec3) -> u32 {
        let mut best = (f64::NEG_INFINITY, self.facet_faces[faces.start]);
        for &face in &self.facet_faces[faces] {
            let [a, b, c] = self.triangles[face as usize].map(|i| self.vertices[i as usize]);
            let n = (b - a).cross(c - a);
            let inv = 1.0 / n.length_squared();
            let wa = (c - b).cross(point - b).dot(n) * inv;
            let wb = (a - c).cross(point - c).dot(n) * inv;
            let least = wa.min(wb).min(1.0 - wa - wb);
            if least > best.0 {
                best = (least, face);
            }
        }
        best.1
    }
}

/// Where a segment enters a convex cavity, up to the face (see `Cavity::facet_entry`).
pub(crate) struct FacetEntry {
    pub t: f64,
    /// The coplanar group entered through.
    facet: usize,
    pub through_mouth: bool,
}

/// One face's share of the clipped volume and section area: six times the signed volume of its
/// part below the plane as a fan to the apex, and twice its cut edge's share of the section
/// area. `p` are the face's vertices relative to the apex (on the plane), `d` their signed
/// heights above the plane, `tri` their indices (for bit-identical edge crossings).
pub(super) fn clip_face(tri: [u32; 3], p: [DVec3; 3], d: [f64; 3], up: DVec3) -> (f64, f64) {
    let inside = d.map(|x| x <= 0.0);
    if inside == [true; 3] {
        return (p[0].dot(p[1].cross(p[2])), 0.0);
    }
    if inside == [false; 3] {
        return (0.0, 0.0);
    }
    let mut poly = [DVec3::ZERO; 4];
    let mut n = 0;
    let (mut exit, mut entry) = (DVec3::ZERO, DVec3::ZERO);
    for k in 0..3 {
        let j = (k + 1) % 3;
        if inside[k] {
            poly[n] = p[k];
            n += 1;
        }
        if inside[k] != inside[j] {
            let x = crossing((tri[k], p[k], d[k]), (tri[j], p[j], d[j]));
            poly[n] = x;
            n += 1;
            if inside[k] {
                exit = x;
            } else {
                entry = x;
            }
        }
    }
    let six_volume = (1..n - 1)
        .map(|k| poly[0].dot(poly[k].cross(poly[k + 1])))
        .sum();
    // The cap's boundary runs each cut edge backwards (entry → exit); its area vector points
    // along `up`.
    (six_volume, up.dot(entry.cross(exit)))
}

/// Where the edge between two vertices (`(index, position, signed distance)`, of opposite sides)
/// crosses the plane. Computed from the lower-indexed end so that the two faces sharing the edge
/// get the bit-identical point.
fn crossing(a: (u32, DVec3, f64), b: (u32, DVec3, f64)) -> DVec3 {
    let (a, b) = if a.0 < b.0 { (a, b) } else { (b, a) };
    a.1 + (b.1 - a.1) * (a.2 / (a.2 - b.2))
}
