//! Liquid in flight: the particle store, the events of the current step, the next particle id,
//! and beside the store each particle's next event and whether the current step tests it
//! (`due_queue`) and its filed path (`tracks`). Every change to a particle goes with its event here,
//! so that viewers that draw particles from their parabolas see every change, and the store
//! and what stands beside it move together. Owns the bound on particles in flight; knows
//! nothing of containers or sources (when a particle is due is `scheduling`'s business).

use crate::composition::{MAX_SPECIES, SpeciesMl};
use crate::due_queue::DueQueue;
use crate::events::ParticleEvent;
use crate::mix_table::MixTable;
use crate::moved_candidates::Skins;
use crate::particles::Particles;
use crate::tracks::Tracks;
use glam::DVec3;

/// The default bound on particles in flight, beyond which sources pause and pouring waits: a
/// bound on memory that no classroom scene reaches (a 100 mL/s tap at N = 10 fills it in
/// 2,000 s of free fall). `World::set_max_particles` lowers it (tests reach it that way).
pub const MAX_PARTICLES: usize = 2_000_000;

/// From this many particles in flight on, a step reads its particles' entries ahead
/// (`Flight::preload_touched`): about 2.5 MB of store, queue and filing, more than a core's
/// own caches hold.
const PRELOAD_FROM: usize = 16_384;

/// Which particles a step tests.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ParticleCheck {
    /// Those due in the step and those near a container that moved in it (the world's way).
    #[default]
    Events,
    /// Every particle in flight, every step: the direct check the event-driven one must match
    /// event for event, kept as the tests' oracle and the benchmarks' baseline.
    EveryParticle,
}

#[derive(Debug)]
pub(crate) struct Flight {
    pub particles: Particles,
    /// The compositions the particles refer to.
    pub mixes: MixTable,
    /// Particles of a mix that reached the ground, by species (particles, not mL); those of
    /// a pure species are counted in `spilled_pure`, as integers.
    spilled_mixed: SpeciesMl,
    spilled_pure: [u64; MAX_SPECIES],
    /// What happened to particles in the current step, in order.
    pub events: Vec<ParticleEvent>,
    /// The `mixes` entry of each `Emitted` event in `events`, in order.
    pub emitted_mix: Vec<u32>,
    next_id: u64,
    /// The bound on particles in flight (`MAX_PARTICLES` unless the world was given another).
    max_particles: usize,
    /// Each particle's next event, and the step that last tested it.
    pub due: DueQueue,
    /// Each particle's coming path, by column.
    pub tracks: Tracks,
    column: f64,
    /// The current step's particles to test.
    pub touched: Vec<u32>,
    /// Particles found near a moved container, before they are sorted out.
    pub candidates: Vec<u32>,
    /// The moving containers' skins, which bound the events of the particles near them.
    pub skins: Skins,
    /// By container and region, the plane that last decided when a new path can enter the
    /// region (`scheduling` begins the next path's rounds there): only where the rounds
    /// begin, so any value gives the same time to rounding (each an early bound).
    pub deciding_planes: Vec<Vec<u32>>,
    /// Particles from this index on were spawned since the last scheduling.
    pub unscheduled_from: usize,
}

impl Flight {
    /// `column` is the side (m) of the columns paths are filed under: about a container's
    /// size, so that a moved container looks at a few. `regions` holds each container's count
    /// of convex regions: the skins and the deciding planes are sized here, not in a step.
    pub(crate) fn new(column: f64, regions: &[usize]) -> Flight {
        let mut skins = Skins::default();
        skins.size_for(regions.len());
        Flight {
            particles: Particles::with_capacity(4096),
            mixes: MixTable::default(),
            spilled_mixed: SpeciesMl::default(),
            spilled_pure: [0; MAX_SPECIES],
            events: Vec::with_capacity(1024),
            emitted_mix: Vec::with_capacity(1024),
            next_id: 0,
            max_particles: MAX_PARTICLES,
            due: DueQueue::default(),
            tracks: Tracks::new(column),
            column,
            touched: Vec::with_capacity(1024),
            candidates: Vec::with_capacity(1024),
            skins,
            deciding_planes: regions.iter().map(|&n| vec![0; n]).collect(),
            unscheduled_from: 0,
        }
    }

    pub(crate) fn tracks_column(&self) -> f64 {
        self.column
    }

    /// Particle `i` joins the list of particles step `step` tests.
    pub(crate) fn touch(&mut self, i: usize, step: u64) {
        self.due.mark_tested(i, step);
        self.touched.push(i as u32);
    }

    pub(crate) fn is_touched(&self, i: usize, step: u64) -> bool {
        self.due.is_tested(i, step)
    }

    /// The particles filed near the ground-plane box `lo..hi`, into `candidates`.
    pub(crate) fn collect_near(&mut self, lo: DVec3, hi: DVec3) {
        self.candidates.clear();
        let candidates = &mut self.candidates;
        self.tracks
            .for_each_near(lo, hi, |i| candidates.push(i as u32));
    }

    /// Reads what testing and removing each particle of the step's list reads first (its store
    /// entries and its filing) in one tight loop of independent loads. In a large store the
    /// particles a step tests are scattered, and each test is hundreds of instructions long,
    /// so the cache misses of one particle's first reads would otherwise be waited for one
    /// after another; here they overlap. A smaller store stays in cache, and it would only
    /// cost reads.
    pub(crate) fn preload_touched(&self) {
        if self.particles.len() < PRELOAD_FROM {
            return;
        }
        let bits = self.touched.iter().fold(0, |bits, &i| {
            bits ^ self.particles.read_lines(i as usize) ^ self.tracks.read_lines(i as usize)
        });
        std::hint::black_box(bits);
    }

    /// Sets the bound on particles in flight; particles already beyond it stay in flight.
    pub(crate) fn set_max_particles(&mut self, max_particles: usize) {
        self.max_particles = max_particles;
    }

    /// Whether the bound on particles in flight is reached.
    pub(crate) fn is_full(&self) -> bool {
        self.particles.len() >= self.max_particles
    }

    /// How many more particles may be emitted.
    pub(crate) fn room(&self) -> usize {
        self.max_particles.saturating_sub(self.particles.len())
    }

    /// A new particle on the parabola (p0, v0, t0); `origin` is the container it was poured
    /// out of (`NO_ORIGIN` for a source), `mix` its entry in `mixes`.
    pub(crate) fn spawn(&mut self, p0: DVec3, v0: DVec3, t0: f64, origin: u32, mix: u32) {
        let id = self.next_id;
        self.next_id += 1;
        self.mixes.retain(mix);
        self.particles.push(id, p0, v0, t0, origin, mix);
        self.emitted_mix.push(mix);
        self.due.push_particle();
        self.tracks.push_particle();
        self.events.push(ParticleEvent::Emitted { id, p0, v0, t0 });
    }

    /// A new step's events start.
    pub(crate) fn clear_events(&mut self) {
        self.events.clear();
        self.emitted_mix.clear();
    }

    /// Particles of species `s` that reached the ground (not mL).
    pub(crate) fn spilled(&self, s: usize) -> f64 {
        self.spilled_pure[s] as f64 + self.spilled_mixed.get(s)
    }

    /// Particle `i` enters the liquid of `container`; the last particle takes its index.
    pub(crate) fn capture(&mut self, i: usize, container: u32) {
        let id = self.particles.id[i];
        self.events.push(ParticleEvent::Captured { id, container });
        self.remove(i);
    }

    /// Particle `i` reaches the ground; the last particle takes its index.
    pub(crate) fn land(&mut self, i: usize) {
        let id = self.particles.id[i];
        let mix = self.particles.mix[i];
        match self.spilled_pure.get_mut(mix as usize) {
            Some(count) => *count += 1,
            None => self.spilled_mixed.add(self.mixes.get(mix), 1.0),
        }
        self.events.push(ParticleEvent::Landed { id });
        self.remove(i);
    }

    /// Removes particle `i` from the store and from all beside it; the last takes its index.
    fn remove(&mut self, i: usize) {
        self.due.swap_remove(i);
        self.tracks.swap_remove(i);
        self.mixes.release(self.particles.mix[i]);
        self.particles.swap_remove(i);
        self.unscheduled_from = self.unscheduled_from.min(self.particles.len());
    }

    /// Particle `i` continues on a new parabola (p0, v0, t0), as after a deflection.
    pub(crate) fn restart(&mut self, i: usize, p0: DVec3, v0: DVec3, t0: f64) {
        let id = self.particles.id[i];
        self.particles.p0[i] = p0;
        self.particles.v0[i] = v0;
        self.particles.t0[i] = t0;
        self.emitted_mix.push(self.particles.mix[i]);
        self.events.push(ParticleEvent::Emitted { id, p0, v0, t0 });
    }
}
