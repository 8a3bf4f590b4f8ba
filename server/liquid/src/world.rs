//! The world: containers, sources and particles advanced by one fixed step at a time.
//! Owns the order of a step and the ledger; the rules themselves live in `emission`,
//! `capture`, `dipping`, `region_liquid` and `outflow`, each stage handed only the parts of
//! the world it reads and writes. Inputs arrive as plain values between steps.

use crate::broad_phase::Grid;
use crate::bubbles::Bubble;
use crate::build::{self, check_scene};
use crate::composition::{Composition, MAX_SPECIES, SpeciesMl};
use crate::container::{Container, Move};
use crate::dipping::{self, Hosts};
use crate::emission::emit_from_sources;
use crate::events::ParticleEvent;
use crate::flight::{Flight, ParticleCheck};
use crate::hull::Hull;
use crate::ledger::Ledger;
use crate::particles::Particles;
use crate::physics::Physics;
use crate::pose::Pose;
use crate::report::StepReport;
use crate::rng::SplitMix64;
use crate::scene::{Scene, SceneError};
use crate::scheduling::{self, StepClock};
use crate::source::Source;
use crate::species;
use crate::{capture, outflow};
use glam::DVec3;
use std::sync::atomic::AtomicBool;

/// Why an input was refused; the world is unchanged.
#[derive(Clone, Debug, PartialEq)]
pub enum InputError {
    UnknownContainer(usize),
    UnknownSource(usize),
    /// The container is fixed: poses are refused.
    Fixed(String),
    Invalid(SceneError),
}

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            InputError::UnknownContainer(i) => write!(f, "no container with index {i}"),
            InputError::UnknownSource(i) => write!(f, "no source with index {i}"),
            InputError::Fixed(id) => write!(f, "container {id:?} is fixed and cannot be moved"),
            InputError::Invalid(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for InputError {}

/// The particle counts behind the ledger: integers, so that they carry no rounding.
#[derive(Clone, Copy, Debug, Default)]
struct Counts {
    emitted: u64,
    spilled: u64,
    /// `emitted` by species.
    emitted_by_species: [u64; MAX_SPECIES],
}

#[derive(Debug)]
pub struct World {
    physics: Physics,
    time: f64,
    steps: u64,
    containers: Vec<Container>,
    sources: Vec<Source>,
    flight: Flight,
    rng: SplitMix64,
    counts: Counts,
    initial_ml: f64,
    /// The scene's species ids (index = species).
    species: Vec<String>,
    initial_by_species: SpeciesMl,
    report: StepReport,
    grid: Grid,
    hosts: Hosts,
    /// Each container's regions as half-spaces, for particles' events.
    hulls: Vec<Hull>,
    check: ParticleCheck,
    /// Bubbles that entered gas-tight containers in the last step (at most one each).
    bubbles: Vec<Bubble>,
}

/// The side of the columns particles' paths are filed under: the smallest container's
/// enclosing radius, so that a moved container's box spans a few columns and does not reach
/// far beside itself, while a stream's jitter carries a particle across few in its fall.
fn track_column(containers: &[Container]) -> f64 {
    containers
        .iter()
        .map(|c| c.regions.bounding_sphere().radius)
        .fold(f64::INFINITY, f64::min)
        .clamp(1e-3, 1e3)
}

impl World {
    /// Checks everything once: after this, `step` cannot fail.
    pub fn new(scene: &Scene) -> Result<World, SceneError> {
        World::new_cancellable(scene, &AtomicBool::new(false))
    }

    /// [`World::new`] that gives up with [`SceneError::Cancelled`] soon after `cancel` is
    /// set (it is looked at before each container and each region's level model), so that a
    /// server can stop a long build: at shutdown, say.
    pub fn new_cancellable(scene: &Scene, cancel: &AtomicBool) -> Result<World, SceneError> {
        check_scene(scene)?;
        let budget = build::level_budget(scene);
        let containers = scene
            .containers
            .iter()
            .enumerate()
            .map(|(i, spec)| {
                let composition = species::initial_composition(scene, i);
                build::build_container(i, spec, (&budget, composition), &scene.slosh, cancel)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let sources = scene
            .sources
            .iter()
            .enumerate()
            .map(|(i, spec)| build::build_source(i, spec))
            .collect::<Result<Vec<_>, _>>()?;
        let initial_ml = containers.iter().map(Container::volume_ml).sum();
        let mut initial_by_species = SpeciesMl::default();
        for container in &containers {
            initial_by_species.add_all(&container.contents());
        }
        let count = containers.len();
        let hulls: Vec<Hull> = containers.iter().map(|c| Hull::of(&c.regions)).collect();
        let regions: Vec<usize> = hulls.iter().map(Hull::regions).collect();
        let column = track_column(&containers);
        let mut world = World {
            physics: Physics {
                gravity: scene.gravity,
                particles_per_ml: scene.particles_per_ml,
                ground_y: scene.ground_y,
                dt: scene.dt,
                jitter: scene.jitter,
                outflow: scene.outflow,
                teleport_speed: scene.teleport_speed_m_per_s,
            },
            time: 0.0,
            steps: 0,
            containers,
            sources,
            flight: Flight::new(column, &regions),
            rng: SplitMix64::new(scene.seed),
            counts: Counts::default(),
            initial_ml,
            species: species::species_ids(scene),
            initial_by_species,
            report: StepReport::default(),
            grid: Grid::new(count),
            hosts: Hosts::new(count),
            hulls,
            check: ParticleCheck::Events,
            bubbles: Vec::with_capacity(count),
        };
        world.settle_levels();
        Ok(world)
    }

    pub fn time(&self) -> f64 {
        self.time
    }
    pub fn step_count(&self) -> u64 {
        self.steps
    }
    pub fn dt(&self) -> f64 {
        self.physics.dt
    }
    pub fn gravity(&self) -> DVec3 {
        self.physics.gravity
    }
    /// The speed (m/s) above which a pose change in one step is a teleport.
    pub fn teleport_speed(&self) -> f64 {
        self.physics.teleport_speed
    }
    pub fn particles_per_ml(&self) -> f64 {
        self.physics.particles_per_ml
    }
    pub fn ground_y(&self) -> f64 {
        self.physics.ground_y
    }
    pub fn containers(&self) -> &[Container] {
        &self.containers
    }
    pub fn sources(&self) -> &[Source] {
        &self.sources
    }
    pub fn particles(&self) -> &Particles {
        &self.flight.particles
    }
    /// What happened to particles in the last step.
    pub fn events(&self) -> &[ParticleEvent] {
        &self.flight.events
    }
    /// Bubbles that entered gas-tight containers' covered mouths in the last step.
    pub fn bubbles(&self) -> &[Bubble] {
        &self.bubbles
    }
    /// What each particle emitted in the last step is made of, in the order of its
    /// `ParticleEvent::Emitted` in [`World::events`].
    pub fn emitted_compositions(&self) -> impl Iterator<Item = &Composition> + '_ {
        self.flight
            .emitted_mix
            .iter()
            .map(|&m| self.flight.mixes.get(m))
    }
    /// What particle `i` of [`World::particles`] is made of.
    pub fn particle_composition(&self, i: usize) -> &Composition {
        self.flight.mixes.get(self.flight.particles.mix[i])
    }
    pub fn report(&self) -> StepReport {
        self.report
    }
    /// The species ids, in order: a source's `species()` and the contents' indices are into
    /// this.
    pub fn species(&self) -> &[String] {
        &self.species
    }
    pub fn species_index(&self, id: &str) -> Option<usize> {
        self.species.iter().position(|s| s == id)
    }
    pub fn container_index(&self, id: &str) -> Option<usize> {
        self.containers.iter().position(|c| c.id == id)
    }
    pub fn source_index(&self, id: &str) -> Option<usize> {
        self.sources.iter().position(|s| s.id == id)
    }

    /// Where the container goes in the next step: a motion over Δt, or a teleport when its
    /// fastest point would move faster than the scene's `teleport_speed_m_per_s`. Refused (world unchanged) for an unknown
    /// index, a fixed container, or a pose that is not finite or cannot be normalised.
    pub fn set_pose(&mut self, index: usize, pose: Pose) -> Result<(), InputError> {
        let container = self
            .containers
            .get_mut(index)
            .ok_or(InputError::UnknownContainer(index))?;
        if !container.movable {
            return Err(InputError::Fixed(container.id.clone()));
        }
        let pose = build::checked_pose("pose", pose).map_err(InputError::Invalid)?;
        container.pose_target = pose;
        Ok(())
    }

    /// Turns a tap on or off and sets its rate (mL/s).
    pub fn set_source(
        &mut self,
        index: usize,
        on: bool,
        rate_ml_per_s: f64,
    ) -> Result<(), InputError> {
        let source = self
            .sources
            .get_mut(index)
            .ok_or(InputError::UnknownSource(index))?;
        if !rate_ml_per_s.is_finite()
            || !(0.0..=build::MAX_SOURCE_RATE_ML_PER_S).contains(&rate_ml_per_s)
        {
            return Err(InputError::Invalid(SceneError::InvalidNumber {
                field: "rate_ml_per_s".into(),
                reason: format!(
                    "{rate_ml_per_s} is outside [0, {}]",
                    build::MAX_SOURCE_RATE_ML_PER_S
                ),
            }));
        }
        source.on = on;
        source.rate_ml_per_s = rate_ml_per_s;
        Ok(())
    }

    /// Switches a tap to pour species `species` (an index into [`World::species`]) from the
    /// next step; what it poured before stays what it is.
    pub fn set_source_species(&mut self, index: usize, species: usize) -> Result<(), InputError> {
        let count = self.species.len();
        let source = self
            .sources
            .get_mut(index)
            .ok_or(InputError::UnknownSource(index))?;
        species::check_index("species", species, count).map_err(InputError::Invalid)?;
        source.species = species;
        Ok(())
    }

    /// Lowers (or raises) the bound on particles in flight from its default `MAX_PARTICLES`,
    /// for hosts with less memory and for tests that reach the bound quickly.
    pub fn set_max_particles(&mut self, max_particles: usize) {
        self.flight.set_max_particles(max_particles);
    }

    /// Which particles a step tests: by default those due and those near a moved container;
    /// `ParticleCheck::EveryParticle` tests every one (the direct check, for tests and
    /// benchmarks). The world does the same either way, event for event.
    pub fn set_particle_check(&mut self, check: ParticleCheck) {
        // Skins follow their containers only in `Events` steps: one kept across steps of the
        // other check could stand where its container no longer is.
        if check != self.check {
            self.flight.skins.clear();
        }
        self.check = check;
    }

    pub fn ledger(&self) -> Ledger {
        let n = self.physics.particles_per_ml;
        Ledger::new(
            self.initial_ml,
            self.counts.emitted as f64 / n,
            self.containers.iter().map(Container::volume_ml).sum(),
            self.flight.particles.len() as f64 / n + self.poured_carries_ml(),
            self.counts.spilled as f64 / n,
        )
    }

    /// The account of species `species` alone (an index into [`World::species`]): it
    /// balances like the whole, to rounding.
    pub fn species_ledger(&self, species: usize) -> Ledger {
        let n = self.physics.particles_per_ml;
        let (mut in_containers, mut carries) = (SpeciesMl::default(), SpeciesMl::default());
        for container in &self.containers {
            in_containers.add_all(&container.contents());
            carries.add_all(&container.outflow_carry_contents());
        }
        let in_flight = self.flight.mixes.in_flight();
        Ledger::new(
            self.initial_by_species.get(species),
            self.counts.emitted_by_species[species] as f64 / n,
            in_containers.get(species),
            in_flight.get(species) / n + carries.get(species),
            self.flight.spilled(species) / n,
        )
    }

    /// What containers have poured but not yet made into whole particles (mL).
    fn poured_carries_ml(&self) -> f64 {
        self.containers
            .iter()
            .map(Container::outflow_carry_ml)
            .sum()
    }

    /// Advances the world by one step Δt. Never fails, never panics, and does not allocate
    /// once its buffers have grown to the scene's needs.
    pub fn step(&mut self) {
        self.flight.clear_events();
        self.bubbles.clear();
        let start = self.time;
        let end = start + self.physics.dt;
        let gravity = self.physics.gravity.length();
        for (i, container) in self.containers.iter_mut().enumerate() {
            // Dipped or hosting in the last step: the surface stays level (dipping is along
            // gravity).
            let dipped = self.hosts.in_exchange(i);
            match container.move_to_target(
                self.physics.teleport_speed,
                self.physics.dt,
                gravity,
                dipped,
            ) {
                Move::Still => {}
                Move::Moved => self.report.pose_derivations += 1,
                Move::Teleport => {
                    self.report.pose_derivations += 1;
                    self.report.teleports += 1;
                }
            }
        }
        let clock = StepClock {
            step: self.steps,
            start,
            end,
        };
        capture::fill_grid(&self.containers, &mut self.grid);
        self.counts.emitted += emit_from_sources(
            &mut self.sources,
            &mut self.rng,
            &mut self.flight,
            &mut self.report,
            &self.physics,
            start,
            &mut self.counts.emitted_by_species,
        );
        self.schedule_spawned(clock);
        self.counts.spilled += capture::advance_particles(
            &mut self.containers,
            &mut self.flight,
            &mut self.grid,
            &mut self.report,
            capture::Scene {
                hulls: &self.hulls,
                physics: &self.physics,
                check: self.check,
            },
            clock,
        );
        dipping::interact(&mut self.containers, &mut self.hosts, &mut self.grid);
        // Section 4: flow between a concave container's regions and their levels (3.2-3.5,
        // 3.14-3.16) before the outflow from the mouth.
        for container in &mut self.containers {
            container.settle_before_outflow();
        }
        outflow::pour(
            &mut self.containers,
            &self.hosts,
            &mut self.flight,
            &mut self.report,
            &self.physics,
            end,
            &mut self.bubbles,
        );
        // Poured in this step, tested from the next on.
        self.schedule_spawned(clock.next(self.physics.dt));
        self.settle_levels();
        self.time = end;
        self.steps += 1;
        debug_assert!(
            self.ledger().balances(),
            "ledger out of balance: {:?}",
            self.ledger()
        );
        debug_assert!(
            (0..self.species.len()).all(|s| self.species_ledger(s).balances()),
            "a species' ledger is out of balance"
        );
    }

    /// Finds the next event of every particle spawned since the last call, from `clock`'s step.
    fn schedule_spawned(&mut self, clock: StepClock) {
        for i in self.flight.unscheduled_from..self.flight.particles.len() {
            scheduling::schedule(
                &mut self.flight,
                i,
                (&self.containers, &self.hulls, &mut self.grid),
                &self.physics,
                clock,
                false,
            );
        }
        self.flight.unscheduled_from = self.flight.particles.len();
    }

    /// Every container's surface height from its volume, or from the dipping solve.
    fn settle_levels(&mut self) {
        self.report.level_solves += dipping::settle_levels(&mut self.containers, &self.hosts);
    }
}
