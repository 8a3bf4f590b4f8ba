//! The particle-volume model of virtual liquid, as `docs/model.md` tells it; equation numbers
//! in comments and tests are that document's (the source document's numbering).
//!
//! Owns: container geometry (exact and tabulated), falling particles as exact parabolas,
//! sources, capture, outflow, displacement and scooping, and the world step with its ledger.
//! Must not touch: IO, threads, clocks, serialisation. Deterministic for a seed and inputs;
//! `World::step` never panics and does not allocate after warm-up.
//!
//! `world` orders a step and hands each stage only the parts it changes: `emission` (sources
//! to particles), `capture` (particles against containers, through `broad_phase`), `dipping`
//! (hosts, inflow and the levels), the concave containers' `region_liquid` (settled through
//! `container`) and `outflow` (through `bubbles` for a gas-tight container's covered mouth). This file only declares and re-exports: modules import the
//! module that defines a type (`crate::pose::Pose`, not `crate::Pose`), so that no import
//! circle runs through the re-exports.

pub mod geometry;
pub mod pose;
pub mod scene;

pub use geometry::{Cavity, MeshError, RegionError, RegionTree};
pub use pose::Pose;

mod broad_phase;
mod bubbles;
mod build;
mod capture;
pub mod composition;
mod container;
mod container_liquid;
mod container_slosh;
mod dipping;
mod due_queue;
mod emission;
pub mod events;
mod flight;
mod group_slosh;
mod hull;
mod joined_surface;
pub mod ledger;
mod mix_table;
mod monotone_root;
mod moved_candidates;
mod outflow;
mod parabola_reach;
pub mod particles;
mod physics;
mod region_frame;
mod region_liquid;
mod region_state;
mod report;
mod rng;
mod scheduling;
mod slosh;
mod source;
pub mod species;
mod tracks;
mod units;
mod world;

pub use bubbles::{BUBBLE_RADIUS_OF_OPENING, Bubble, ENTRY_FROUDE, RISE_FROUDE};
pub use build::{
    DEFAULT_SEGMENTS, MAX_CONTAINERS, MAX_REGIONS, MAX_SOURCE_RATE_ML_PER_S, MAX_SOURCES,
};
pub use composition::{Composition, MAX_SPECIES, SpeciesMl};
pub use container::Container;
pub use events::ParticleEvent;
pub use flight::{MAX_PARTICLES, ParticleCheck};
pub use ledger::Ledger;
pub use region_state::RegionState;
pub use report::StepReport;
pub use scene::{
    BoxRegion, ContainerSpec, OutflowLaw, RegionMesh, Scene, SceneError, Shape, SloshSettings,
    SourceSpec,
};
pub use slosh::{DEFAULT_DAMPING_RATIO, MAX_TILT_TAN};
pub use source::Source;
pub use units::ML_PER_M3;
pub use world::{InputError, World};
