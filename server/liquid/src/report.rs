//! The step's counters of what it had to hold back or correct, and of its work, for the
//! server to expose. Owns the counters only; each stage adds to its own.

/// What the steps so far had to hold back or correct, for the server to expose.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    /// Particles a source or container could not emit because the bound on particles in
    /// flight (`MAX_PARTICLES` by default) was reached. A source's are dropped from its
    /// schedule; a container's liquid waits in it and is counted once, in the step it starts
    /// to wait, however many steps it waits.
    pub emissions_deferred: u64,
    /// Particles deflected off an outer wall.
    pub deflections: u64,
    /// Particle paths tested in detail against a container: what the broad phase leaves of
    /// particles × containers.
    pub narrow_phase_tests: u64,
    /// F, V_m and heights recomputed for a container whose pose changed (a container at rest
    /// keeps them).
    pub pose_derivations: u64,
    /// Pose changes faster than the scene's teleport speed: the container jumped and handed
    /// no speed to the liquid.
    pub teleports: u64,
    /// Levels solved from volumes (a container at rest with unchanged liquid keeps its level).
    pub level_solves: u64,
    /// Particles the steps tested: those whose event was due, and those near a container that
    /// moved, each once a step (every particle in flight under `ParticleCheck::EveryParticle`).
    pub particles_touched: u64,
    /// Particles tested because their next event was due.
    pub particle_events_due: u64,
    /// Particles tested, not being due, because their path over the step met the swept box of
    /// a container that moved, found when the container's skin was renewed (while a skin
    /// holds, the particles whose paths are inside it are due instead: `moved_candidates`).
    pub particles_near_moved: u64,
    /// Bubbles that entered gas-tight containers through their covered mouths (the glug).
    pub bubbles: u64,
}
