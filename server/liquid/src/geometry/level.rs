//! Level queries on the exact kernel: the level for a volume (eq. 2.3, the inverse of 2.4), the
//! outflow point F (eq. 2.2) and the maximum volume V_m at a tilt.

use glam::DVec3;

use super::mesh::Cavity;
use super::orientation::{Extent, Local};

/// Iteration cap of the safeguarded solve. Bisection alone halves the bracket 60 times before
/// reaching rounding level, so this is never reached by a converging solve; it bounds the cost
/// of one that stalls on rounding noise.
const MAX_ITERATIONS: u32 = 100;
/// Stop once a step is below this fraction of the height range: about the rounding noise of the
/// volume itself (a few ulps of the volume divided by the section area).
const LEVEL_TOLERANCE: f64 = 1e-15;
/// Newton iterations on the local cubic per pass over the faces, and the relative change of
/// the step at which they have converged (quadratically, so the step is then good to rounding).
const MODEL_ITERATIONS: u32 = 8;
const MODEL_TOLERANCE: f64 = 1e-9;
/// Mouth vertices this close to the lowest one (relative to the enclosing radius) tie for F.
const OUTFLOW_TIE: f64 = 1e-12;

impl Cavity {
    /// Exact inverse of `volume_below` (eq. 2.3); `v` is clamped to `[0, volume]` (NaN counts
    /// as 0). Each pass over the faces gives `V(h) − v` with its first three derivatives, so
    /// the exact cubic of the piece around `h` (`orientation`); the step goes to that cubic's
    /// root, safeguarded by bisection on the bracket `[hmin, hmax]` (Numerical Recipes'
    /// `rtsafe` with the cubic in place of the tangent), so it cannot diverge. Once the cubic's
    /// root lies on the piece of the last pass (no vertex height between), it is the level.
    pub fn level_for_volume(&self, up: DVec3, v: f64) -> f64 {
        if !up.is_finite() {
            return self.extent(up).lo;
        }
        let v = if v.is_nan() { 0.0 } else { v.min(self.volume) };
        self.along(up, |o| {
            let (lo, hi) = (o.extent.lo, o.extent.hi);
            if hi.is_nan() || lo.is_nan() || hi <= lo || v <= 0.0 {
                return lo;
            }
            if v >= self.volume {
                return hi;
            }
            let rise = solve_level(v, hi - lo, self.volume, |rise| {
                o.measure(&self.face_mesh(), rise)
            });
            lo + rise
        })
    }

    /// Prepares the exact kernel along finite `up` if it is not yet, measuring on the way
    /// what [`Cavity::volume_below`] at `h` and [`Cavity::level_for_volume`] of `v` read
    /// first, so that a new orientation's `V_m` and level cost one pass over the faces (and
    /// the level more only where its first guess's piece does not hold it). Answers as
    /// without it, bit for bit.
    pub fn prepare_for(&self, up: DVec3, h: f64, v: f64) {
        if !up.is_finite() {
            return;
        }
        let foresee = |e: &Extent| {
            let below = if h > e.lo && h < e.hi {
                h - e.lo
            } else {
                f64::NAN
            };
            let v = if v.is_nan() { 0.0 } else { v.min(self.volume) };
            let solved =
                !(e.hi.is_nan() || e.lo.is_nan() || e.hi <= e.lo) && v > 0.0 && v < self.volume;
            let guess = if solved {
                first_guess(v, e.hi - e.lo, self.volume)
            } else {
                f64::NAN
            };
            [below, guess]
        };
        self.along_foreseeing(up, foresee, |_| ());
    }

    /// Outflow point F (eq. 2.2): the lowest vertex of the mouth's boundary along `up` (the
    /// lowest point of a planar polygon is always on its boundary); among vertices within
    /// `1e-12 · r` of the lowest, the one with the lowest vertex index.
    pub fn outflow_point(&self, up: DVec3) -> DVec3 {
        if !up.is_finite() {
            return self.mouth.boundary[0];
        }
        // Only the runs of the loop reaching down to the tie are read.
        let boundary = &self.mouth.boundary;
        let (_, lowest) = self.mouth_runs.lowest(boundary, up);
        if !lowest.is_finite() {
            return self.mouth.boundary[0];
        }
        let tie = lowest + OUTFLOW_TIE * self.scale;
        let mut index = u32::MAX;
        self.mouth_runs.visit_below(boundary, up, tie, |k, h| {
            if h <= tie {
                index = index.min(self.mouth.boundary_indices[k]);
            }
        });
        self.vertices[index as usize]
    }

    /// Maximum volume V_m at this orientation: the volume below F (section 2).
    pub fn max_volume(&self, up: DVec3) -> f64 {
        self.volume_below(up, up.dot(self.outflow_point(up)))
    }
}

/// The `rtsafe` iteration for `V(rise) = v` on `(0, height)`, `measure` giving `V` and its
/// derivatives at a rise above the lowest vertex.
fn solve_level(v: f64, height: f64, volume: f64, mut measure: impl FnMut(f64) -> Local) -> f64 {
    let tolerance = LEVEL_TOLERANCE * height;
    let (mut a, mut b) = (0.0, height);
    let mut h = first_guess(v, height, volume);
    let (mut step, mut last_step) = (height, height);
    for _ in 0..MAX_ITERATIONS {
        let local = measure(h);
        let f = local.volume - v;
        if f == 0.0 {
            return h;
        }
        if f < 0.0 {
            a = h;
        } else {
            b = h;
        }
        let (model, converged) = cubic_step(f, &local);
        // On the piece of this pass the cubic is V itself: its root there is the level.
        let (floor, ceiling) = local.piece;
        let next = h + model;
        if converged && next >= floor && next <= ceiling && next > a && next < b {
            return next;
        }
        let inside = h + model > a && h + model < b;
        // The cubic's root unless it leaves the bracket or is not halving the error fast enough.
        if !inside || 2.0 * f.abs() > (last_step * local.slope).abs() {
            last_step = step;
            step = 0.5 * (b - a);
            h = a + step;
        } else {
            last_step = step;
            step = -model;
            h += model;
        }
        if step.abs() <= tolerance {
            break;
        }
    }
    h.clamp(0.0, height)
}

/// Where the solve of `V(rise) = v` on `(0, height)` starts: the rise of a prism's level.
fn first_guess(v: f64, height: f64, volume: f64) -> f64 {
    height * (v / volume)
}

/// The root nearest 0 of the local cubic `f + s δ + c δ²/2 + t δ³/6` (Newton from the tangent's
/// root) and whether Newton converged on it; the tangent's root, not converged, when the cubic
/// turns down on the way; NaN without a slope.
fn cubic_step(f: f64, local: &Local) -> (f64, bool) {
    let (s, c, t) = (local.slope, local.curvature, local.third);
    let newton = -f / s;
    let mut d = newton;
    for _ in 0..MODEL_ITERATIONS {
        let g = f + d * (s + d * (0.5 * c + d * t / 6.0));
        let dg = s + d * (c + 0.5 * d * t);
        if dg.is_nan() || dg <= 0.0 {
            return (newton, false);
        }
        let next = d - g / dg;
        if (next - d).abs() <= MODEL_TOLERANCE * next.abs() {
            return (next, next.is_finite());
        }
        d = next;
    }
    if d.is_finite() {
        (d, false)
    } else {
        (newton, false)
    }
}
