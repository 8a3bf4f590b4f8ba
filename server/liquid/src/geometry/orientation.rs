//! The exact kernel along one up direction (eqs. 2.3-2.4 without clipping): a cavity's heights
//! along `up` ([`Extent`]), what one pass over the mesh prepares for an orientation, the volume
//! below any level (with its first three derivatives) from it in one streaming pass, and the
//! cache that keeps the last orientation so that a container at rest prepares nothing. Owns no
//! mesh (`Cavity` hands it its vertices and faces), no solve (`level`'s) and no clipping
//! (`clip`'s, which stays the reference).
//!
//! Divergence theorem with the apex `q` on the cutting plane: the cap contributes nothing, and
//! a face with area vector `m` (outward, `|m|` its area) whose fraction `φ` of area lies below
//! the plane contributes `φ m · (a − q) / 3`, `a` any of its points. `φ` depends on the face's
//! three vertex heights only: with them sorted `y0 ≤ y1 ≤ y2`, it is
//! `(h − y0)² / ((y1 − y0)(y2 − y0))` up to `y1` and `1 − (y2 − h)² / ((y2 − y0)(y2 − y1))`
//! above (evaluated without cancellation, see [`Span`]), a quadratic in `h` on each side, so
//! `V(h)` is a piecewise cubic with breakpoints at the vertex heights. The section area follows from the clipped surface being closed:
//! `A = −Σ φ m · up`. Horizontal faces are steps of `φ` (0 below, 1 from their height up), a
//! span that no level cuts; vertices on the plane and non-convex cavities need no special case.
//!
//! A pass goes over the faces' runs (`face_runs`): a run whose box lies wholly below the level
//! adds its faces' sums at once (`φ = 1` for each), one wholly above adds nothing, and only
//! the faces of the runs the level cuts are read one by one, their spans made the first time
//! a pass reads them in this orientation. The sums are added run by run in run order, the
//! faces of a cut run in face order: every pass at one rise adds the same terms in the same
//! order, so the answers are a function of the orientation and the rise alone.

use std::sync::Mutex;

use glam::DVec3;

use super::face_runs::{FaceRuns, RUN, RunAlong};

/// Heights of a cavity along one `up`.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Extent {
    pub lo: f64,
    pub hi: f64,
    /// A vertex at height `lo`.
    pub lowest: DVec3,
}

/// One face along one up direction (horizontal where `y0 = y2`), heights relative to the
/// cavity's lowest vertex: 40 bytes, so that a pass over the faces of the runs a level cuts
/// reads little more than their heights. The coefficients of `φ` ([`coefficients`]) are found only for the faces a level
/// cuts, where a pass needs them, not for every face of every orientation.
#[derive(Clone, Copy, Debug, Default)]
struct Span {
    y0: f64,
    y1: f64,
    y2: f64,
    /// Area vector · up.
    u: f64,
    /// Area vector · (the face's lowest vertex − the cavity's lowest vertex): exactly 0 for a
    /// face through the lowest vertex, so small volumes keep their relative precision.
    w: f64,
}

/// `φ`'s coefficients for a face of sorted heights `y0 ≤ y1 ≤ y2` (`y0 < y2`):
/// `k_low = 1 / ((y1 − y0)(y2 − y0))` and `k_high = 1 / ((y2 − y1)(y2 − y0))` (0 where that
/// part is empty, never read there), and `φ` at `y1`, `at_middle = (y1 − y0) / (y2 − y0)`:
/// above `y1`, `φ` is this plus `(h − y1)(2 (y2 − y1) − (h − y1)) · k_high`, a sum of
/// non-negative terms that keeps a small `φ` precise where `1 − (y2 − h)² · k_high` would
/// cancel. One division for the three where it cannot overflow.
#[inline]
fn coefficients(s: &Span) -> (f64, f64, f64) {
    let (low, high, width) = (s.y1 - s.y0, s.y2 - s.y1, s.y2 - s.y0);
    let product = low * high * width;
    if product >= f64::MIN_POSITIVE {
        let r = 1.0 / product;
        (high * r, low * r, low * low * high * r)
    } else if high > 0.0 && low > 0.0 {
        (1.0 / (low * width), 1.0 / (high * width), low / width)
    } else if low > 0.0 {
        (1.0 / (low * width), 0.0, 1.0)
    } else {
        (0.0, 1.0 / (high * width), 0.0)
    }
}

/// The volume below a level and its derivatives along `h` (m³, m², m, 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Local {
    pub volume: f64,
    /// `dV/dh`: the section area for a unit `up`.
    pub slope: f64,
    pub curvature: f64,
    pub third: f64,
    /// The piece around the level, `[highest vertex height at or below it, lowest above it]`
    /// (in rise): on it `V` is exactly the cubic of the four numbers above.
    pub piece: (f64, f64),
}

/// A cavity's mesh as the exact kernel reads it.
#[derive(Clone, Copy)]
pub(super) struct FaceMesh<'a> {
    pub vertices: &'a [DVec3],
    pub triangles: &'a [[u32; 3]],
    pub area_vectors: &'a [DVec3],
    pub runs: &'a FaceRuns,
}

/// A cavity prepared along one up direction: one pass over the vertices and the runs of
/// faces; the faces' spans are made run by run, only where a measure reads them.
#[derive(Clone, Debug, Default)]
pub(super) struct Orientation {
    /// The direction prepared for, bit for bit; `None` before the first.
    up: Option<[u64; 3]>,
    pub extent: Extent,
    inverse_length_squared: f64,
    heights: Vec<f64>,
    runs: Vec<RunAlong>,
    /// Each face's span (a horizontal face's has `y0 = y2`), valid in the runs made.
    spans: Vec<Span>,
    made: Vec<bool>,
    /// What the pass that prepared the orientation measured on its way (see
    /// [`Orientation::prepare`]), bit for bit: the volume below the first foreseen rise, and
    /// `measure` at the second.
    foreseen_volume: Option<(f64, f64)>,
    foreseen: Option<(f64, Local)>,
    /// Orientations prepared into this cache so far.
    passes: u64,
}

/// Rises a pass that prepares an orientation can measure on its way: `V_m`'s (the volume
/// only) and the level's first guess.
pub(super) const FORESEEN: usize = 2;

impl Orientation {
    fn prepared_for(&self, up: DVec3) -> bool {
        self.up == Some(up.to_array().map(f64::to_bits))
    }

    /// Prepares for finite `up`: the extent, every vertex's height above the lowest and every
    /// run's bounds and sums; then measures the volume below `foresee[0]` and everything
    /// below `foresee[1]` (rises; those not finite are none) in one sweep over the runs, so
    /// that the queries a new orientation is prepared for cost one sweep, whose two sums run
    /// side by side, and make the spans of the runs those rises cut only. Reuses the buffers,
    /// so it allocates only while they grow.
    pub fn prepare(
        &mut self,
        mesh: &FaceMesh<'_>,
        extent: Extent,
        up: DVec3,
        [first, second]: [f64; FORESEEN],
    ) {
        let origin = extent.lowest;
        self.up = Some(up.to_array().map(f64::to_bits));
        self.passes += 1;
        self.extent = extent;
        self.inverse_length_squared = 1.0 / up.length_squared();
        self.heights.clear();
        self.heights
            .extend(mesh.vertices.iter().map(|v| up.dot(*v - origin)));
        self.runs.clear();
        self.runs.extend(mesh.runs.along(up, origin));
        self.made.clear();
        self.made.resize(mesh.runs.len(), false);
        self.spans.resize(mesh.triangles.len(), Span::default());
        let (mut volume, mut pass) = (VolumePass::new(first), Pass::new(second));
        match (first.is_finite(), second.is_finite()) {
            (true, true) => self.sweep(mesh, up, &mut volume, &mut pass),
            (true, false) => self.sweep(mesh, up, &mut volume, &mut Nothing),
            (false, true) => self.sweep(mesh, up, &mut pass, &mut Nothing),
            (false, false) => {}
        }
        let scale = self.inverse_length_squared;
        self.foreseen_volume = first.is_finite().then(|| (first, volume.volume(scale)));
        self.foreseen = second.is_finite().then(|| (second, pass.local(scale)));
    }

    /// The runs in order: each one wholly below or above a sum's rise in one step, the faces
    /// of each one it cuts in face order (their spans made first if they are not yet). What
    /// a sum adds depends on its rise alone, not on the other sum's.
    #[inline(always)]
    fn sweep(&mut self, mesh: &FaceMesh<'_>, up: DVec3, a: &mut impl Sum, b: &mut impl Sum) {
        for k in 0..self.runs.len() {
            let run = self.runs[k];
            let (cut_a, cut_b) = (a.run(&run), b.run(&run));
            if !(cut_a || cut_b) {
                continue;
            }
            // A run made now is summed as it is made, its spans not read back.
            if !self.made[k] {
                match (cut_a, cut_b) {
                    (true, true) => self.make_run(mesh, up, k, |s| {
                        a.span(s);
                        b.span(s);
                    }),
                    (true, false) => self.make_run(mesh, up, k, |s| a.span(s)),
                    _ => self.make_run(mesh, up, k, |s| b.span(s)),
                }
                continue;
            }
            let spans = &self.spans[k * RUN..((k + 1) * RUN).min(self.spans.len())];
            // One loop per choice, so that a face costs no test of which sums it goes to.
            match (cut_a, cut_b) {
                (true, true) => spans.iter().for_each(|s| {
                    a.span(s);
                    b.span(s);
                }),
                (true, false) => spans.iter().for_each(|s| a.span(s)),
                _ => spans.iter().for_each(|s| b.span(s)),
            }
        }
    }

    /// The spans of run `k`'s faces, each handed to `sum` as it is made.
    #[inline(always)]
    fn make_run(&mut self, mesh: &FaceMesh<'_>, up: DVec3, k: usize, mut sum: impl FnMut(&Span)) {
        self.made[k] = true;
        let origin = self.extent.lowest;
        let faces = k * RUN..((k + 1) * RUN).min(self.spans.len());
        let (triangles, areas) = (
            &mesh.triangles[faces.clone()],
            &mesh.area_vectors[faces.clone()],
        );
        for ((tri, m), span) in triangles.iter().zip(areas).zip(&mut self.spans[faces]) {
            let [i0, i1, i2] = tri.map(|i| i as usize);
            let (a, b, c) = (self.heights[i0], self.heights[i1], self.heights[i2]);
            // Sorted by comparisons (the heights are finite), which compile without branches;
            // the lowest corner comes along, the first of tied ones.
            let (low_ab, high_ab, low_ab_at) = if b < a { (b, a, i1) } else { (a, b, i0) };
            let (y0, lowest) = if c < low_ab {
                (c, i2)
            } else {
                (low_ab, low_ab_at)
            };
            let y2 = if high_ab > c { high_ab } else { c };
            let below_c = if high_ab < c { high_ab } else { c };
            let y1 = if low_ab > below_c { low_ab } else { below_c };
            let (u, w) = (m.dot(up), m.dot(mesh.vertices[lowest] - origin));
            *span = Span { y0, y1, y2, u, w };
            sum(span);
        }
    }

    /// The direction prepared for.
    fn up(&self) -> DVec3 {
        DVec3::from_array(self.up.unwrap_or([0; 3]).map(f64::from_bits))
    }

    /// `measure(rise).volume`, bit for bit.
    pub fn volume_at(&mut self, mesh: &FaceMesh<'_>, rise: f64) -> f64 {
        match self.foreseen_volume {
            Some((r, volume)) if r.to_bits() == rise.to_bits() => volume,
            _ => {
                let mut sum = VolumePass::new(rise);
                self.sweep(mesh, self.up(), &mut sum, &mut Nothing);
                sum.volume(self.inverse_length_squared)
            }
        }
    }

    /// The volume below `rise` above the lowest vertex, and its derivatives: one sweep over
    /// the runs, no clipping. Between two vertex heights the answer is a cubic in `rise`, and
    /// `curvature` and `third` are that cubic's.
    pub fn measure(&mut self, mesh: &FaceMesh<'_>, rise: f64) -> Local {
        if let Some((r, local)) = self.foreseen
            && r.to_bits() == rise.to_bits()
        {
            return local;
        }
        let mut pass = Pass::new(rise);
        self.sweep(mesh, self.up(), &mut pass, &mut Nothing);
        pass.local(self.inverse_length_squared)
    }
}

/// What a sweep sums at one rise: a run wholly below or above it at once (returning whether
/// the rise cuts it instead), the faces of a run it cuts one by one.
trait Sum {
    fn run(&mut self, run: &RunAlong) -> bool;
    fn span(&mut self, s: &Span);
}

/// No sum: a sweep that carries one.
struct Nothing;

impl Sum for Nothing {
    #[inline(always)]
    fn run(&mut self, _: &RunAlong) -> bool {
        false
    }

    #[inline(always)]
    fn span(&mut self, _: &Span) {}
}

/// One streaming pass at one rise: Σ φ w, Σ φ u and the first two derivatives of Σ φ u, and
/// the piece around the rise (narrowed by the faces of the runs it cuts and the bounds of the
/// runs below and above: a piece within the true one), summed run by run.
#[derive(Clone, Copy, Debug)]
struct Pass {
    rise: f64,
    sw: f64,
    su: f64,
    du: f64,
    ddu: f64,
    floor: f64,
    ceiling: f64,
}

impl Pass {
    fn new(rise: f64) -> Pass {
        Pass {
            rise,
            sw: 0.0,
            su: 0.0,
            du: 0.0,
            ddu: 0.0,
            floor: 0.0,
            ceiling: f64::INFINITY,
        }
    }

    /// The volume below the rise and its derivatives, `scale` being `1 / |up|²`.
    fn local(&self, scale: f64) -> Local {
        Local {
            volume: pass_volume(self.sw, self.su, self.rise, scale),
            slope: -self.su * scale,
            curvature: -self.du * scale,
            third: -self.ddu * scale,
            piece: (self.floor, self.ceiling),
        }
    }
}

impl Sum for Pass {
    #[inline(always)]
    fn run(&mut self, run: &RunAlong) -> bool {
        if self.rise >= run.hi {
            self.sw += run.w;
            self.su += run.u;
            // Its bound is at or above every height in it: the piece stays within the true one.
            self.floor = max(self.floor, run.hi);
            false
        } else if self.rise < run.lo {
            self.ceiling = min(self.ceiling, run.lo);
            false
        } else {
            true
        }
    }

    /// A horizontal face (`y0 = y2`) is a step: never cut.
    #[inline(always)]
    fn span(&mut self, s: &Span) {
        let rise = self.rise;
        if rise < s.y0 {
            self.ceiling = min(self.ceiling, s.y0);
            return;
        }
        if rise >= s.y2 {
            self.sw += s.w;
            self.su += s.u;
            self.floor = max(self.floor, s.y2);
        } else if rise < s.y1 {
            (self.floor, self.ceiling) = (max(self.floor, s.y0), min(self.ceiling, s.y1));
            let (t, k_low, phi) = lower(s, rise);
            self.sw += phi * s.w;
            self.su += phi * s.u;
            self.du += 2.0 * t * k_low * s.u;
            self.ddu += 2.0 * k_low * s.u;
        } else {
            (self.floor, self.ceiling) = (max(self.floor, s.y1), min(self.ceiling, s.y2));
            let (t, width, k_high, phi) = upper(s, rise);
            self.sw += phi * s.w;
            self.su += phi * s.u;
            self.du += 2.0 * (width - t) * k_high * s.u;
            self.ddu -= 2.0 * k_high * s.u;
        }
    }
}

/// A [`Pass`] that sums only what the volume needs, Σ φ w and Σ φ u, with the same
/// arithmetic.
#[derive(Clone, Copy, Debug)]
struct VolumePass {
    rise: f64,
    sw: f64,
    su: f64,
}

impl VolumePass {
    fn new(rise: f64) -> VolumePass {
        VolumePass {
            rise,
            sw: 0.0,
            su: 0.0,
        }
    }

    fn volume(&self, scale: f64) -> f64 {
        pass_volume(self.sw, self.su, self.rise, scale)
    }
}

impl Sum for VolumePass {
    #[inline(always)]
    fn run(&mut self, run: &RunAlong) -> bool {
        if self.rise >= run.hi {
            self.sw += run.w;
            self.su += run.u;
            false
        } else {
            self.rise >= run.lo
        }
    }

    #[inline(always)]
    fn span(&mut self, s: &Span) {
        let rise = self.rise;
        if rise < s.y0 {
            return;
        }
        if rise >= s.y2 {
            self.sw += s.w;
            self.su += s.u;
            return;
        }
        let phi = if rise < s.y1 {
            lower(s, rise).2
        } else {
            upper(s, rise).3
        };
        self.sw += phi * s.w;
        self.su += phi * s.u;
    }
}

/// The volume below `rise` from a pass's sums.
fn pass_volume(sw: f64, su: f64, rise: f64, scale: f64) -> f64 {
    (sw - rise * scale * su) / 3.0
}

/// `φ` of a face cut below its middle height: `(t, k_low, φ)`, `t` the rise above `y0`.
#[inline(always)]
fn lower(s: &Span, rise: f64) -> (f64, f64, f64) {
    let (k_low, _, _) = coefficients(s);
    let t = rise - s.y0;
    (t, k_low, t * t * k_low)
}

/// `φ` of a face cut above its middle height: `(t, y2 − y1, k_high, φ)`, `t` the rise above
/// `y1`.
#[inline(always)]
fn upper(s: &Span, rise: f64) -> (f64, f64, f64, f64) {
    let (_, k_high, at_middle) = coefficients(s);
    let (t, width) = (rise - s.y1, s.y2 - s.y1);
    (t, width, k_high, at_middle + t * (2.0 * width - t) * k_high)
}

/// The smaller and the larger of two finite numbers, by one comparison (`f64::min` and `max`
/// also order NaN, which costs in the streaming pass).
fn min(a: f64, b: f64) -> f64 {
    if a < b { a } else { b }
}

fn max(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// The last orientation a cavity was prepared for. Behind a lock so that queries stay `&self`
/// and cavities stay `Sync`; a query that finds it taken (another thread, or a query inside a
/// query) prepares a private copy instead, with the same result.
#[derive(Default)]
pub(super) struct OrientationCache(Mutex<Orientation>);

impl Clone for OrientationCache {
    fn clone(&self) -> OrientationCache {
        match self.0.try_lock() {
            Ok(o) => OrientationCache(Mutex::new(o.clone())),
            Err(_) => OrientationCache::default(),
        }
    }
}

impl std::fmt::Debug for OrientationCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("OrientationCache")
    }
}

impl OrientationCache {
    /// `query` on the orientation along `up`, prepared by `prepare` unless it already is.
    pub fn with<R>(
        &self,
        up: DVec3,
        prepare: impl FnOnce(&mut Orientation),
        query: impl FnOnce(&mut Orientation) -> R,
    ) -> R {
        match self.0.try_lock() {
            Ok(mut cached) => {
                if !cached.prepared_for(up) {
                    prepare(&mut cached);
                }
                query(&mut cached)
            }
            Err(_) => {
                let mut private = Orientation::default();
                prepare(&mut private);
                query(&mut private)
            }
        }
    }

    /// The extent along `up` if the cache holds that orientation (and is free).
    pub fn extent_if_prepared(&self, up: DVec3) -> Option<Extent> {
        let cached = self.0.try_lock().ok()?;
        cached.prepared_for(up).then_some(cached.extent)
    }

    /// Orientations prepared into this cache so far.
    pub fn passes(&self) -> u64 {
        self.0.lock().map_or(0, |o| o.passes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes::lathe;
    use glam::DQuat;

    /// The piece a pass reports holds no vertex height strictly inside it, runs wholly below
    /// the rise included: on it the volume is exactly the pass's cubic.
    #[test]
    fn a_passs_piece_holds_no_vertex_height_inside_it() {
        let cup = lathe(&[(0.035, 0.0), (0.04, 0.03), (0.043, 0.1)], 300).unwrap();
        let mesh = cup.face_mesh();
        let mut orientation = Orientation::default();
        for k in 0..40 {
            let (a, b) = (0.13 * f64::from(k), 0.41 * f64::from(k));
            let up = DQuat::from_euler(glam::EulerRot::XZY, a, b, 0.0) * DVec3::Y;
            let extent = cup.extent(up);
            orientation.prepare(&mesh, extent, up, [f64::NAN; FORESEEN]);
            let heights: Vec<f64> = cup
                .vertices
                .iter()
                .map(|v| up.dot(*v - extent.lowest))
                .collect();
            for j in 1..400 {
                let rise = (extent.hi - extent.lo) * (f64::from(j) / 400.0 + 1e-9);
                let (floor, ceiling) = orientation.measure(&mesh, rise).piece;
                assert!(floor <= rise && rise <= ceiling, "{up} {rise}");
                for &h in &heights {
                    assert!(
                        !(floor < h && h < ceiling),
                        "{up} rise {rise}: {h} in {floor}..{ceiling}"
                    );
                }
            }
        }
    }
}
