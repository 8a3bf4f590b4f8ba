//! Sources to particles: each tap's particles due in a step, spread over the step with the
//! emission jitter. Owns nothing; the schedule is the source's, the store the flight's.

use crate::composition::MAX_SPECIES;
use crate::flight::Flight;
use crate::mix_table::MixTable;
use crate::particles::NO_ORIGIN;
use crate::physics::Physics;
use crate::report::StepReport;
use crate::rng::SplitMix64;
use crate::source::Source;
use glam::DVec3;

/// Emits every source's particles due in the step that starts at `start`; returns how many,
/// and counts them by species into `by_species`.
pub(crate) fn emit_from_sources(
    sources: &mut [Source],
    rng: &mut SplitMix64,
    flight: &mut Flight,
    report: &mut StepReport,
    physics: &Physics,
    start: f64,
    by_species: &mut [u64; MAX_SPECIES],
) -> u64 {
    let mut emitted = 0;
    for source in sources.iter_mut() {
        let due = source.particles_due(physics.dt, physics.particles_per_ml);
        for k in 0..due {
            if flight.is_full() {
                report.emissions_deferred += due - k;
                break;
            }
            // Spread a step's particles over the step so a fast tap makes a stream, not clumps.
            let t0 = start + physics.dt * (k as f64 + 0.5) / due as f64;
            let jitter = DVec3::new(rng.next_normal(), rng.next_normal(), rng.next_normal());
            let v0 = source.velocity + physics.jitter * jitter;
            flight.spawn(
                source.position,
                v0,
                t0,
                NO_ORIGIN,
                MixTable::pure(source.species),
            );
            by_species[source.species] += 1;
            emitted += 1;
        }
    }
    emitted
}
