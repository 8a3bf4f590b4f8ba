//! The check a look-up table must pass to stand in for the exact kernel, and the budget it is
//! held to (docs/model.md, section 3, item 4). Owns the sample of directions and fills, the
//! exact answers there and what "within budget" means; must not build whole tables (it asks a
//! [`TableBuilder`] for the nodes around the sampled directions only).
//!
//! The sample puts first where tables are worst, so that a table over budget is found out
//! after a few nodes: directions near horizontal (where `V_m` turns fast with the tilt), and at
//! each direction the fill `V_m` itself, the level the surface stands at while pouring.

use glam::DVec3;

use super::mesh::Cavity;
use super::table::TableBuilder;

/// When a table may stand in for the exact kernel: only for a region with more faces than the
/// exact kernel is given (what it costs grows with them), and only within the error budget.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelBudget {
    /// Largest level error as a fraction of the cavity's height along the up direction, and
    /// largest `V_m` error as a fraction of its capacity.
    pub relative: f64,
    /// Largest level error in metres, when the scene gives one.
    pub absolute_m: Option<f64>,
    /// Regions with at most this many faces use the exact kernel and build no table
    /// (scenes: [`EXACT_FACE_LIMIT`](super::EXACT_FACE_LIMIT)).
    pub exact_face_limit: usize,
}

/// A table's worst errors over the check (or, for one over budget, up to the first sample
/// that is over).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Measured {
    /// Worst level error (m), over every fill including `V_m`.
    pub level_m: f64,
    /// Worst `V_m` error over the capacity.
    pub max_volume: f64,
    /// Worst of the level error over the height along `up` and [`Measured::max_volume`].
    pub relative: f64,
}

impl LevelBudget {
    pub(super) fn admits(&self, measured: &Measured) -> bool {
        measured.relative <= self.relative
            && self
                .absolute_m
                .is_none_or(|limit| measured.level_m <= limit)
    }
}

/// Tilts from the container axis (degrees) of the near-horizontal rings, worst first.
const RING_TILTS_DEG: [f64; 6] = [89.0, 88.0, 91.0, 85.0, 95.0, 80.0];
/// Directions per ring; each ring is turned by the golden angle so that no azimuth lines up
/// with a grid node or a prism's face.
const RING_DIRECTIONS: u32 = 16;
/// Directions on a Fibonacci sphere, after the rings.
const SPIRAL_DIRECTIONS: u32 = 64;
/// Fills (fractions of capacity) checked at every direction besides `V_m`.
const FRACTIONS: [f64; 11] = [
    0.001, 0.01, 0.05, 0.1, 0.25, 0.4, 0.5, 0.6, 0.75, 0.9, 0.999,
];

/// The exact answers at one sampled direction.
struct Reference {
    up: DVec3,
    height: f64,
    outflow_height: f64,
    max_volume: f64,
    /// `(volume, exact level)` at `V_m` and at each of [`FRACTIONS`].
    levels: [(f64, f64); FRACTIONS.len() + 1],
}

/// The check's sample for one cavity, its exact answers computed when first needed and kept
/// for every table checked against it.
pub(super) struct TableCheck<'a> {
    cavity: &'a Cavity,
    directions: Vec<DVec3>,
    references: Vec<Option<Reference>>,
}

impl<'a> TableCheck<'a> {
    pub fn new(cavity: &'a Cavity) -> TableCheck<'a> {
        let golden = std::f64::consts::PI * (3.0 - 5.0_f64.sqrt());
        let rings = RING_TILTS_DEG.iter().enumerate().flat_map(|(r, tilt)| {
            let (sin, cos) = tilt.to_radians().sin_cos();
            (0..RING_DIRECTIONS).map(move |k| {
                let azimuth = std::f64::consts::TAU * f64::from(k) / f64::from(RING_DIRECTIONS)
                    + golden * (r as f64 + 1.0);
                DVec3::new(sin * azimuth.cos(), cos, sin * azimuth.sin())
            })
        });
        let spiral = (0..SPIRAL_DIRECTIONS).map(|k| {
            let y = 1.0 - 2.0 * (f64::from(k) + 0.5) / f64::from(SPIRAL_DIRECTIONS);
            let r = (1.0 - y * y).sqrt();
            let a = golden * f64::from(k);
            DVec3::new(r * a.cos(), y, r * a.sin())
        });
        let axes = [
            DVec3::X,
            DVec3::NEG_X,
            DVec3::Y,
            DVec3::NEG_Y,
            DVec3::Z,
            DVec3::NEG_Z,
        ];
        let directions: Vec<DVec3> = rings.chain(spiral).chain(axes).collect();
        let references = directions.iter().map(|_| None).collect();
        TableCheck {
            cavity,
            directions,
            references,
        }
    }

    /// The table's worst errors over the sample. With `budget`, it stops at the first sample
    /// over it, sweeping no more nodes than that took.
    pub fn measure(&mut self, table: &mut TableBuilder, budget: Option<&LevelBudget>) -> Measured {
        let capacity = self.cavity.volume();
        let mut worst = Measured::default();
        for index in 0..self.directions.len() {
            let reference = self.reference(index);
            let table = table.around(reference.up);
            let max_volume = table.volume_below(reference.up, reference.outflow_height);
            worst.max_volume = worst
                .max_volume
                .max((max_volume - reference.max_volume).abs() / capacity);
            worst.relative = worst.relative.max(worst.max_volume);
            for &(volume, level) in &reference.levels {
                let error = (table.level_for_volume(reference.up, volume) - level).abs();
                worst.level_m = worst.level_m.max(error);
                worst.relative = worst.relative.max(error / reference.height);
            }
            if budget.is_some_and(|b| !b.admits(&worst)) {
                break;
            }
        }
        worst
    }

    fn reference(&mut self, index: usize) -> &Reference {
        let cavity = self.cavity;
        let up = self.directions[index];
        self.references[index].get_or_insert_with(|| {
            let (lo, hi) = cavity.height_range(up);
            let max_volume = cavity.max_volume(up);
            let mut levels = [(max_volume, 0.0); FRACTIONS.len() + 1];
            for (slot, fraction) in levels[1..].iter_mut().zip(FRACTIONS) {
                slot.0 = fraction * cavity.volume();
            }
            for slot in &mut levels {
                slot.1 = cavity.level_for_volume(up, slot.0);
            }
            Reference {
                up,
                height: (hi - lo).max(f64::MIN_POSITIVE),
                outflow_height: up.dot(cavity.outflow_point(up)),
                max_volume,
                levels,
            }
        })
    }
}
