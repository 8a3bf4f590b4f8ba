//! The per-region choice between the exact kernel and a look-up table (thesis 2.1.4;
//! docs/model.md, section 3, item 4), and the level and volume queries that go to the chosen
//! one. Owns the choice and what it cost; the tables themselves are `table`'s, the check and
//! the budget `table_check`'s.

use glam::DVec3;

use super::mesh::Cavity;
use super::table::{Table, TableBuilder};
use super::table_check::{LevelBudget, Measured, TableCheck};

/// Regions with at most this many faces use the exact kernel in a scene (the scene's
/// [`LevelBudget::exact_face_limit`]): the "up to 20k faces", a 5,000-segment
/// cylinder. The exact kernel costs one pass over the mesh per new orientation and a few
/// streaming passes per level (`benches/level_query.rs` prints the figures against face
/// count), nothing for a container at rest, and no build time; a table's build and check cost
/// seconds at these sizes, and tables converge slowly on few-faced containers (the
/// volume-level relation has kinks wherever a face turns level, which a coarse direction grid
/// smooths into millimetre errors: 0.2 mm at best for a 16-face cup at 65 × 65 directions).
pub const EXACT_FACE_LIMIT: usize = 20_000;

/// Table resolutions tried by [`LevelModel::choose`], coarse to fine: (grid side, levels).
/// Direction spacing dominates the error (more levels beyond 65 barely help); the finest builds
/// in a few seconds for a 2,000-face container.
const RESOLUTIONS: [(u32, u32); 4] = [(9, 33), (17, 65), (33, 65), (65, 65)];

/// How a container answers level and volume queries: the exact kernel or a table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LevelMethod {
    Exact,
    /// `directions` sampled up vectors (a `side × side` octahedral grid), `levels` per direction.
    Table {
        directions: u32,
        levels: u32,
    },
}

/// The chosen method for one region, its measured worst errors and what choosing it cost.
#[derive(Clone, Debug)]
pub struct LevelModel {
    table: Option<Table>,
    measured: Measured,
    tables_built: u32,
    nodes_swept: u32,
}

impl LevelModel {
    pub fn exact() -> LevelModel {
        LevelModel {
            table: None,
            measured: Measured::default(),
            tables_built: 0,
            nodes_swept: 0,
        }
    }

    /// A table with a `side × side` direction grid (rounded up to odd, at least 3) and
    /// `levels` (at least 2) levels per direction, with its worst errors measured.
    pub fn table(cavity: &Cavity, side: u32, levels: u32) -> LevelModel {
        let mut builder = TableBuilder::new(cavity, side, levels);
        let measured = TableCheck::new(cavity).measure(&mut builder, None);
        let table = builder.finish();
        let nodes_swept = table.side() * table.side();
        LevelModel {
            table: Some(table),
            measured,
            tables_built: 1,
            nodes_swept,
        }
    }

    /// The exact kernel for a region within the budget's face limit; above it, the cheapest
    /// table whose measured errors are within `budget`. Each resolution, coarse to fine, is
    /// checked on the nodes around the check's directions only, up to its first sample over
    /// budget; only the one that passes is swept whole. None passing gives the exact kernel and
    /// builds no table.
    pub fn choose(cavity: &Cavity, budget: &LevelBudget) -> LevelModel {
        if cavity.triangles().len() <= budget.exact_face_limit {
            return LevelModel::exact();
        }
        let mut check = TableCheck::new(cavity);
        let mut nodes_swept = 0;
        for (side, levels) in RESOLUTIONS {
            let mut builder = TableBuilder::new(cavity, side, levels);
            let measured = check.measure(&mut builder, Some(budget));
            if budget.admits(&measured) {
                let table = builder.finish();
                return LevelModel {
                    nodes_swept: nodes_swept + table.side() * table.side(),
                    table: Some(table),
                    measured,
                    tables_built: 1,
                };
            }
            nodes_swept += builder.nodes_swept();
        }
        LevelModel {
            nodes_swept,
            ..LevelModel::exact()
        }
    }

    pub fn method(&self) -> LevelMethod {
        match &self.table {
            None => LevelMethod::Exact,
            Some(t) => LevelMethod::Table {
                directions: t.side() * t.side(),
                levels: t.levels(),
            },
        }
    }

    /// Worst level error (m) measured against the exact kernel, at every checked fill
    /// including `V_m` (0 for the exact kernel itself).
    pub fn measured_error_m(&self) -> f64 {
        self.measured.level_m
    }

    /// Worst relative error measured: the level error over the cavity's height along the up
    /// direction, or the `V_m` error over the capacity, whichever is larger (0 when exact).
    pub fn measured_relative_error(&self) -> f64 {
        self.measured.relative
    }

    /// Worst `V_m` error measured (the volume below `F`, eq. 2.2), as a fraction of the
    /// capacity (0 when exact).
    pub fn measured_max_volume_error(&self) -> f64 {
        self.measured.max_volume
    }

    /// Whole tables built while choosing: 1 for a table in use, else 0.
    pub fn tables_built(&self) -> u32 {
        self.tables_built
    }

    /// Direction nodes swept while choosing, over every resolution checked.
    pub fn nodes_swept(&self) -> u32 {
        self.nodes_swept
    }

    /// Volume below level `h` (eq. 2.4). `cavity` must be the one the table was built for.
    pub fn volume_below(&self, cavity: &Cavity, up: DVec3, h: f64) -> f64 {
        match &self.table {
            Some(t) if up.is_finite() && up != DVec3::ZERO && !h.is_nan() => t.volume_below(up, h),
            _ => cavity.volume_below(up, h),
        }
    }

    /// Prepares the exact kernel for a new orientation, measuring on the way the volume below
    /// `h` and the level of `v` (`Cavity::prepare_for`); nothing for a table.
    pub fn prepare_for(&self, cavity: &Cavity, up: DVec3, h: f64, v: f64) {
        if self.table.is_none() {
            cavity.prepare_for(up, h, v);
        }
    }

    /// Level for volume `v` (eq. 2.3). `cavity` must be the one the table was built for.
    pub fn level_for_volume(&self, cavity: &Cavity, up: DVec3, v: f64) -> f64 {
        match &self.table {
            Some(t) if up.is_finite() && up != DVec3::ZERO => t.level_for_volume(up, v),
            _ => cavity.level_for_volume(up, v),
        }
    }
}
