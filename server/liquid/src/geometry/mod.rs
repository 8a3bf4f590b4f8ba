//! Container geometry: a validated closed cavity mesh and exact queries on it, plus the
//! per-container choice between the exact kernel and a look-up table (thesis 2.1.4).
//!
//! - [`mesh`]: validation of a cavity mesh and everything precomputed from it.
//! - [`clip`]: clipping the cavity by a half-space (the reference volume and section area,
//!   the section polygon) and a segment by the faces (capture, 2.2.1).
//! - [`orientation`]: the exact kernel along one up direction: one pass prepares it, then the
//!   volume below any level (2.4) and its derivatives sweep the runs of faces without clipping.
//! - [`level`]: the level for a volume (2.3), the outflow point (2.2) and the maximum volume.
//! - [`shapes`]: built-in containers.
//! - [`level_model`]: [`LevelModel`], the choice between the exact kernel and a table;
//!   [`table`] holds the look-up tables, [`kernel`] sweeps one direction's levels to build
//!   them and [`table_check`] checks a table against the [`LevelBudget`].
//! - [`regions`] and [`concave_shapes`]: concave cavities as trees of convex regions;
//!   [`polygon_join`] joins their sections on one plane into one polygon (a joined surface).
//! - `primitives` (planes, spheres, the mouth) and `mesh_error`: the values they share;
//!   `vertex_runs`: the vertices in runs with spheres, for fast convexity checks;
//!   `face_runs`: the faces in runs with boxes and sums, for the exact kernel's passes.
//!
//! This file only declares and re-exports; the modules import each other directly, never
//! through it, so that no import circle runs through the re-exports.

mod clip;
pub mod concave_shapes;
mod face_runs;
mod kernel;
mod level;
mod level_model;
mod mesh;
mod mesh_error;
mod orientation;
pub mod polygon_join;
mod primitives;
pub mod regions;
pub mod shapes;
mod table;
mod table_check;
mod vertex_runs;

pub use level_model::{EXACT_FACE_LIMIT, LevelMethod, LevelModel};
pub use mesh::Cavity;
pub use mesh_error::MeshError;
pub use primitives::{Mouth, Plane, SegmentEntry, Sphere};
pub use regions::{Connection, Region, RegionError, RegionTree};
pub use table_check::LevelBudget;
