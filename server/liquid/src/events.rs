//! What happened to particles in the last step, in order, for viewers that draw particles
//! from their parabolas instead of receiving positions.

use glam::DVec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParticleEvent {
    /// A particle started a parabola: from a source, out of a container, or off a wall.
    /// A deflected particle keeps its id and starts a new parabola.
    Emitted {
        id: u64,
        p0: DVec3,
        v0: DVec3,
        t0: f64,
    },
    /// Captured through a container's mouth (index into `World::containers`).
    Captured { id: u64, container: u32 },
    /// Fell below the ground and was removed (spilled).
    Landed { id: u64 },
}
