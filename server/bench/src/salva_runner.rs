//! Drives salva3d (DFSPH) through the same scenes.
//!
//! Choices, and why:
//! - The cup is a static boundary: one layer of boundary particles one fluid spacing (2 r)
//!   apart, as salva's own surface sampling makes them (its volumes follow Akinci et al.), on
//!   the cup's wall and base moved out by one particle radius. Fluid centres then stop about a radius inside the
//!   nominal wall, and a fluid particle's cell, not its centre, meets the wall: the nominal
//!   cavity is what the liquid fills.
//! - Tilting (scene 1) turns gravity in the cup's frame instead of moving the boundary. At
//!   30°/s the forces this leaves out are under 0.3 % of g (centrifugal ω² r) and Coriolis on
//!   slow flow; salva's moving boundaries need rapier coupling, and a static one is the
//!   fairest setting it has (no wall velocity errors).
//! - Volume in the cup = fluid particles whose centre lies inside the boundary layer and below
//!   the rim, times salva's rest volume per particle, `0.8 (2 r)³` (its mass over the rest
//!   density). A lattice of spacing `2 r` is at 80 % of rest density (salva says: "so that
//!   there is no pressure when the cuboids are aligned"), and such a fluid sinks by a fifth
//!   before it pushes back; so liquid is placed and emitted at its rest spacing,
//!   `∛0.8 · 2 r`, and a brim-full cup starts brim-full.
//! - Particles that left the cup by more than 20 cm are deleted so that the spilled liquid
//!   costs nothing; they are counted as lost either way.

use crate::report::Trace;
use crate::scenes::*;
use nalgebra::Vector3;
use salva3d::LiquidWorld;
use salva3d::object::interaction_groups::InteractionGroups;
use salva3d::object::{Boundary, Fluid, FluidHandle};
use salva3d::solver::{DFSPHSolver, DfsphParameters, XSPHViscosity};
use std::f64::consts::TAU;
use std::time::Instant;

#[derive(Clone, Copy, Debug)]
pub struct SalvaSetting {
    pub particle_radius_m: f64,
    pub dt_s: f64,
    /// DFSPH's average density error at which the pressure solve stops (a fraction).
    pub density_tolerance: f64,
}

impl SalvaSetting {
    /// The fluid's rest spacing: salva's fluid is at rest density on a lattice of `2 r`.
    pub fn spacing(&self) -> f64 {
        2.0 * self.particle_radius_m
    }
    pub fn particle_ml(&self) -> f64 {
        self.spacing().powi(3) * 1e6
    }
    pub fn name(&self) -> String {
        format!(
            "r {:.2} mm, dt {:.2} ms, tol {:.1} %",
            self.particle_radius_m * 1e3,
            self.dt_s * 1e3,
            self.density_tolerance * 100.0
        )
    }
}

pub struct SalvaResult {
    pub trace: Trace,
    /// Particles in the fluid at the start (scene 1-2) or at the end (scene 3).
    pub particles: usize,
    pub boundary_particles: usize,
    /// Scene 2: the volume read from the liquid's height (2 × mean height of its particles
    /// times the cup's area) at the end minus at the start: compression, which a particle count
    /// cannot see.
    pub level_drift_ml: f64,
}

/// Kernel radius = 4 particle radii (salva's smoothing factor 2), the usual DFSPH choice.
const SMOOTHING_FACTOR: f32 = 2.0;
/// Mild XSPH smoothing keeps coarse particles from jittering; no wall friction.
const XSPH_FLUID: f32 = 0.05;
const SAMPLE_EVERY_S: f64 = 0.01;
const FORGET_BEYOND_M: f64 = 0.2;

fn v(x: f64, y: f64, z: f64) -> Vector3<f32> {
    Vector3::new(x as f32, y as f32, z as f32)
}

/// The cup's wall and base as boundary particles, `spacing` apart, at radius `radius` and
/// base height `base_y`, the wall up to `top_y`.
fn cup_boundary(radius: f64, base_y: f64, top_y: f64, spacing: f64) -> Vec<Vector3<f32>> {
    let mut points = Vec::new();
    let around = |r: f64| ((TAU * r / spacing).round() as usize).max(1);
    let rings = ((top_y - base_y) / spacing).round() as usize;
    let n = around(radius);
    for j in 0..=rings {
        let y = base_y + (top_y - base_y) * j as f64 / rings as f64;
        // Stagger alternate rings by half a spacing so that no straight gap runs up the wall.
        let offset = if j % 2 == 0 { 0.0 } else { 0.5 };
        for i in 0..n {
            let a = TAU * (i as f64 + offset) / n as f64;
            points.push(v(radius * a.cos(), y, radius * a.sin()));
        }
    }
    let base_rings = (radius / spacing).round() as usize;
    for k in 0..base_rings {
        let r = radius * k as f64 / base_rings as f64;
        let m = around(r);
        for i in 0..m {
            let a = TAU * i as f64 / m as f64;
            points.push(v(r * a.cos(), base_y, r * a.sin()));
        }
    }
    points
}

/// Fluid particles on a lattice of `spacing` filling the cup to `height`: in each layer the
/// cells nearest the axis, as many as make up the disc's area, so that `count × spacing³`
/// is π r² height to within one cell per layer.
fn cup_fill(spacing: f64, height: f64) -> Vec<Vector3<f32>> {
    let n = (CUP_RADIUS_M / spacing).ceil() as i64 + 1;
    let mut cells: Vec<(f64, f64)> = (-n..n)
        .flat_map(|i| (-n..n).map(move |j| ((i as f64 + 0.5) * spacing, (j as f64 + 0.5) * spacing)))
        .collect();
    cells.sort_by(|a, b| (a.0.hypot(a.1)).total_cmp(&b.0.hypot(b.1)));
    let per_layer = (std::f64::consts::PI * CUP_RADIUS_M * CUP_RADIUS_M / (spacing * spacing)).round() as usize;
    cells.truncate(per_layer);
    let layers = (height / spacing).round() as i64;
    (0..layers)
        .flat_map(|k| cells.iter().map(move |&(x, z)| v(x, (k as f64 + 0.5) * spacing, z)))
        .collect()
}

struct Sim {
    world: LiquidWorld,
    fluid: FluidHandle,
    setting: SalvaSetting,
    boundary_particles: usize,
}

impl Sim {
    fn new(setting: SalvaSetting, fluid_positions: Vec<Vector3<f32>>) -> Sim {
        let r = setting.particle_radius_m;
        let solver: DFSPHSolver = DFSPHSolver::with_parameters(DfsphParameters {
            max_density_error: setting.density_tolerance as f32,
            // Enough iterations that the tolerance, not the cap, ends the solve.
            max_pressure_iter: 100,
            ..DfsphParameters::default()
        });
        let mut world: LiquidWorld = LiquidWorld::new(solver, r as f32, SMOOTHING_FACTOR, 1.0);
        let mut fluid = Fluid::new(fluid_positions, r as f32, 1000.0, InteractionGroups::default());
        fluid
            .nonpressure_forces
            .push(Box::new(XSPHViscosity::new(XSPH_FLUID, 0.0)));
        let fluid = world.add_fluid(fluid);
        let wall = cup_boundary(CUP_RADIUS_M + r, -r, CUP_HEIGHT_M, 2.0 * r);
        let boundary_particles = wall.len();
        let _ = world.add_boundary(Boundary::new(wall, InteractionGroups::default()));
        Sim { world, fluid, setting, boundary_particles }
    }

    fn fluid(&self) -> &Fluid {
        self.world.fluids().get(self.fluid).expect("the fluid exists")
    }

    fn fluid_mut(&mut self) -> &mut Fluid {
        self.world.fluids_mut().get_mut(self.fluid).expect("the fluid exists")
    }

    fn in_cup(&self, p: &Vector3<f32>) -> bool {
        let r = self.setting.particle_radius_m;
        let (x, y, z) = (p.x as f64, p.y as f64, p.z as f64);
        let wall = CUP_RADIUS_M + r;
        x * x + z * z <= wall * wall && (-r..=CUP_HEIGHT_M).contains(&y)
    }

    fn volume_ml(&self) -> f64 {
        let count = self.fluid().positions.iter().filter(|p| self.in_cup(p)).count();
        count as f64 * self.setting.particle_ml()
    }

    /// The liquid's volume read from its height: 2 × the particles' mean height is the height
    /// of a flat-topped column on the nominal base (y = 0).
    fn level_volume_ml(&self) -> f64 {
        let inside: Vec<f64> = self
            .fluid()
            .positions
            .iter()
            .filter(|p| self.in_cup(p))
            .map(|p| p.y as f64)
            .collect();
        if inside.is_empty() {
            return 0.0;
        }
        let mean = inside.iter().sum::<f64>() / inside.len() as f64;
        std::f64::consts::PI * CUP_RADIUS_M * CUP_RADIUS_M * 2.0 * mean * 1e6
    }

    fn forget_spilled(&mut self) {
        let far: Vec<usize> = self
            .fluid()
            .positions
            .iter()
            .enumerate()
            .filter(|(_, p)| {
                let (x, y, z) = (p.x as f64, p.y as f64, p.z as f64);
                x * x + z * z > (CUP_RADIUS_M + FORGET_BEYOND_M).powi(2)
                    || y < -FORGET_BEYOND_M
                    || y > CUP_HEIGHT_M + TAP_DROP_M + FORGET_BEYOND_M
            })
            .map(|(i, _)| i)
            .collect();
        let fluid = self.fluid_mut();
        for i in far {
            fluid.delete_particle_at_next_timestep(i);
        }
    }

    /// Steps for `duration`; `gravity(t)` and `before_step(sim, t)` are read at each step's start.
    fn run(
        &mut self,
        duration: f64,
        gravity: impl Fn(f64) -> Vector3<f32>,
        mut before_step: impl FnMut(&mut Sim, f64),
    ) -> Trace {
        let dt = self.setting.dt_s;
        let steps = (duration / dt).round() as u64;
        let sample_every = ((SAMPLE_EVERY_S / dt).round() as u64).max(1);
        let mut trace = Trace::default();
        trace.push(0.0, self.volume_ml());
        let start = Instant::now();
        for step in 0..steps {
            let t = step as f64 * dt;
            before_step(self, t);
            self.world.step(dt as f32, &gravity(t));
            if (step + 1) % sample_every == 0 {
                self.forget_spilled();
                trace.push((step + 1) as f64 * dt, self.volume_ml());
            }
        }
        trace.wall_s = start.elapsed().as_secs_f64();
        trace.simulated_s = steps as f64 * dt;
        trace
    }
}

fn downward() -> Vector3<f32> {
    v(0.0, -GRAVITY_M_PER_S2, 0.0)
}

/// Scene 1: the brim-full cup, gravity turned in its frame as the cup would tilt.
pub fn tilt(setting: SalvaSetting) -> SalvaResult {
    let mut sim = Sim::new(setting, cup_fill(setting.spacing(), CUP_HEIGHT_M));
    let particles = sim.fluid().num_particles();
    let gravity = |t: f64| {
        // Tilting the cup by θ about z puts world up at (sin θ, cos θ, 0) in the cup's frame.
        let theta = tilt_deg(t).to_radians();
        v(-GRAVITY_M_PER_S2 * theta.sin(), -GRAVITY_M_PER_S2 * theta.cos(), 0.0)
    };
    let trace = sim.run(TILT_DURATION_S + TILT_HOLD_S, gravity, |_, _| {});
    SalvaResult { trace, particles, boundary_particles: sim.boundary_particles, level_drift_ml: 0.0 }
}

/// Scene 2: the cup upright and still, filled to `STILL_FILL_HEIGHT_M`.
pub fn still(setting: SalvaSetting) -> SalvaResult {
    let mut sim = Sim::new(setting, cup_fill(setting.spacing(), STILL_FILL_HEIGHT_M));
    let particles = sim.fluid().num_particles();
    let level_before = sim.level_volume_ml();
    let trace = sim.run(STILL_DURATION_S, |_| downward(), |_, _| {});
    let level_drift_ml = sim.level_volume_ml() - level_before;
    SalvaResult { trace, particles, boundary_particles: sim.boundary_particles, level_drift_ml }
}

/// The nozzle's slots, centre first, on a 3 × 3 grid one spacing apart.
const NOZZLE: [(f64, f64); 9] = [
    (0.0, 0.0),
    (1.0, 0.0),
    (-1.0, 0.0),
    (0.0, 1.0),
    (0.0, -1.0),
    (1.0, 1.0),
    (-1.0, -1.0),
    (1.0, -1.0),
    (-1.0, 1.0),
];

/// Scene 3: a tap over the empty cup. The stream is emitted as layers one spacing apart at
/// the nozzle speed, each with as many particles (up to 9) as the rate owes.
pub fn tap(setting: SalvaSetting) -> SalvaResult {
    let mut sim = Sim::new(setting, Vec::new());
    let d = setting.spacing();
    let nozzle_y = CUP_HEIGHT_M + TAP_DROP_M;
    let layer_every = d / TAP_SPEED_M_PER_S;
    let mut next_layer = 0.0;
    let mut emitted = 0usize;
    let per_particle = setting.particle_ml();
    let trace = sim.run(TAP_ON_S + TAP_AFTER_S, |_| downward(), |sim, t| {
        if t >= TAP_ON_S || t < next_layer {
            return;
        }
        next_layer += layer_every;
        let owed = (TAP_RATE_ML_PER_S * (t + sim.setting.dt_s).min(TAP_ON_S) / per_particle) as usize;
        let count = owed.saturating_sub(emitted).min(NOZZLE.len());
        let positions: Vec<_> =
            NOZZLE[..count].iter().map(|&(a, b)| v(a * d, nozzle_y, b * d)).collect();
        let velocities = vec![v(0.0, -TAP_SPEED_M_PER_S, 0.0); count];
        sim.fluid_mut().add_particles(&positions, Some(&velocities));
        emitted += count;
    });
    SalvaResult {
        particles: emitted,
        trace,
        boundary_particles: sim.boundary_particles,
        level_drift_ml: 0.0,
    }
}
