//! Drives salva3d (DFSPH) through the same scenes.
//!
//! Choices, and why:
//! - Each vessel is a static boundary: one layer of boundary particles about one fluid spacing
//!   apart (salva computes their volumes, after Akinci et al.), on the vessel's wall and base
//!   moved out by one particle radius and its top cut one radius lower. Fluid centres rest about
//!   a spacing from the boundary, so a fluid particle's cell, not its centre, meets the nominal
//!   wall: the nominal cavity is what the liquid fills.
//! - Tilting (scenes 1 and 4) turns gravity in the vessel's frame instead of moving the
//!   boundary. At 15°/s the forces this leaves out (centrifugal ω² r, Coriolis on slow flow)
//!   are under 0.1 % of g; salva's moving boundaries need rapier coupling, and a static one is
//!   the fairest setting it has (no wall velocity errors).
//! - Volume in the vessel = fluid particles whose centre lies inside the boundary layer and
//!   below the rim, times salva's volume per particle, `0.8 (2 r)³` (its mass over the rest
//!   density). A lattice of `2 r` is at 80 % of rest density, and such a fluid sinks by a fifth
//!   (measured: the level fell 18 % in scene 2); so liquid is placed and emitted at the rest
//!   spacing `∛0.8 · 2 r`, in rings one spacing inside the boundary, so that it starts at rest.
//! - Particles that left the vessel by more than 20 cm are deleted so that the spilled liquid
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
    /// The fluid's rest spacing: salva gives each particle the volume `0.8 (2 r)³`, so a
    /// lattice of `∛0.8 · 2 r` is at rest density.
    pub fn spacing(&self) -> f64 {
        0.8f64.cbrt() * 2.0 * self.particle_radius_m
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
/// Simulated time a filled vessel settles for before its scene starts (see `Sim::settle`).
const SETTLE_S: f64 = 0.3;

fn v(x: f64, y: f64, z: f64) -> Vector3<f32> {
    Vector3::new(x as f32, y as f32, z as f32)
}

/// A vessel as salva sees it: a solid of revolution, its nominal cavity given by `profile`
/// ((radius, height) points bottom to top, flat base, open top), and its boundary surface: the
/// profile and base moved out by one particle radius, the top cut one radius lower.
#[derive(Clone, Debug)]
struct Vessel {
    profile: Vec<(f64, f64)>,
    /// The boundary's profile, from the base's rim to the top.
    wall: Vec<(f64, f64)>,
    base_y: f64,
}

fn cross(a: (f64, f64), b: (f64, f64)) -> f64 {
    a.0 * b.1 - a.1 * b.0
}

impl Vessel {
    fn new(profile: Vec<(f64, f64)>, r: f64) -> Vessel {
        // Each piece as a line (point, unit direction) moved out along its normal (u.y, -u.x);
        // the base is the line y = -r. The wall's corners are where neighbouring lines meet.
        let mut lines = vec![((0.0, -r), (1.0, 0.0))];
        for w in profile.windows(2) {
            let (d0, d1) = (w[1].0 - w[0].0, w[1].1 - w[0].1);
            let len = d0.hypot(d1);
            let u = (d0 / len, d1 / len);
            lines.push(((w[0].0 + r * u.1, w[0].1 - r * u.0), u));
        }
        let mut wall: Vec<(f64, f64)> = lines
            .windows(2)
            .map(|l| {
                let ((p1, u1), (p2, u2)) = (l[0], l[1]);
                let t = cross((p2.0 - p1.0, p2.1 - p1.1), u2) / cross(u1, u2);
                (p1.0 + t * u1.0, p1.1 + t * u1.1)
            })
            .collect();
        let (p, u) = *lines.last().expect("a profile has a piece");
        let top = profile.last().expect("a profile has points").1 - r;
        let t = (top - p.1) / u.1;
        wall.push((p.0 + t * u.0, top));
        Vessel {
            profile,
            wall,
            base_y: -r,
        }
    }

    fn top(&self) -> f64 {
        self.profile.last().map_or(0.0, |p| p.1)
    }

    fn widest(&self) -> f64 {
        self.wall.iter().map(|p| p.0).fold(0.0, f64::max)
    }

    /// Radius of the polyline `points` at height `y` (clamped to its ends).
    fn radius_at(points: &[(f64, f64)], y: f64) -> f64 {
        if y <= points[0].1 {
            return points[0].0;
        }
        for w in points.windows(2) {
            if y <= w[1].1 {
                let f = (y - w[0].1) / (w[1].1 - w[0].1);
                return w[0].0 + f * (w[1].0 - w[0].0);
            }
        }
        points[points.len() - 1].0
    }

    /// Whether a particle centre is in the vessel: inside its boundary layer, below the rim.
    fn contains(&self, p: &Vector3<f32>) -> bool {
        let (x, y, z) = (p.x as f64, p.y as f64, p.z as f64);
        (self.base_y..=self.top()).contains(&y) && x.hypot(z) <= Vessel::radius_at(&self.wall, y)
    }

    /// The boundary particles, about `spacing` apart: rings on the base and up the wall.
    fn boundary(&self, spacing: f64) -> Vec<Vector3<f32>> {
        let mut points = Vec::new();
        let mut ring = |radius: f64, y: f64, stagger: bool| {
            let n = ((TAU * radius / spacing).round() as usize).max(1);
            let offset = if stagger { 0.5 } else { 0.0 };
            for i in 0..n {
                let a = TAU * (i as f64 + offset) / n as f64;
                points.push(v(radius * a.cos(), y, radius * a.sin()));
            }
        };
        let rim = self.wall[0].0;
        let base_rings = (rim / spacing).round() as usize;
        for k in 0..base_rings {
            ring(rim * k as f64 / base_rings as f64, self.base_y, false);
        }
        let mut count = 0;
        for (i, w) in self.wall.windows(2).enumerate() {
            let ((r0, y0), (r1, y1)) = (w[0], w[1]);
            let n = (((r1 - r0).hypot(y1 - y0) / spacing).round() as usize).max(1);
            let last = i + 2 == self.wall.len();
            // Stagger alternate rings by half a spacing so that no straight gap runs up the wall.
            for j in 0..n + usize::from(last) {
                let f = j as f64 / n as f64;
                ring(r0 + f * (r1 - r0), y0 + f * (y1 - y0), count % 2 == 1);
                count += 1;
            }
        }
        points
    }

    /// Fluid filling the vessel to `height` at rest density, `spacing` apart on average: layers
    /// of concentric rings around a centre particle, the outer ring and the bottom layer about
    /// one spacing inside the boundary (where salva's particles rest against it), so that the
    /// fluid starts near rest. Layer and ring spacings are stretched a little (under half a
    /// spacing over the height or radius) to end where they must, and the spacing along each
    /// ring set so that every particle has the volume `spacing³`.
    fn fill(&self, spacing: f64, height: f64) -> Vec<Vector3<f32>> {
        let r = -self.base_y;
        let layers = (height / spacing).round().max(1.0);
        let dy = height / layers;
        let mut points = Vec::new();
        for k in 0..layers as usize {
            let y = (k as f64 + 0.5) * dy;
            points.push(v(0.0, y, 0.0));
            let outer = Vessel::radius_at(&self.profile, y) + r - spacing;
            let rings = (outer / spacing).round();
            if rings < 1.0 {
                continue;
            }
            let dr = outer / rings;
            let along = spacing.powi(3) / (dy * dr);
            for j in 1..=rings as usize {
                let radius = j as f64 * dr;
                let n = (TAU * radius / along).round() as usize;
                for i in 0..n {
                    // Turn each ring a little so that rings do not line up spoke by spoke.
                    let a = TAU * (i as f64 + 0.37 * (j + k) as f64) / n as f64;
                    points.push(v(radius * a.cos(), y, radius * a.sin()));
                }
            }
        }
        points
    }
}

struct Sim {
    world: LiquidWorld,
    fluid: FluidHandle,
    setting: SalvaSetting,
    vessel: Vessel,
    boundary_particles: usize,
}

impl Sim {
    /// A vessel of nominal `profile`, filled to `fill_height` (0: empty).
    fn new(setting: SalvaSetting, profile: Vec<(f64, f64)>, fill_height: f64) -> Sim {
        let r = setting.particle_radius_m;
        let vessel = Vessel::new(profile, r);
        let solver: DFSPHSolver = DFSPHSolver::with_parameters(DfsphParameters {
            max_density_error: setting.density_tolerance as f32,
            // Enough iterations that the tolerance, not the cap, ends the solve.
            max_pressure_iter: 100,
            ..DfsphParameters::default()
        });
        let mut world: LiquidWorld = LiquidWorld::new(solver, r as f32, SMOOTHING_FACTOR, 1.0);
        let positions = if fill_height > 0.0 {
            vessel.fill(setting.spacing(), fill_height)
        } else {
            Vec::new()
        };
        let mut fluid = Fluid::new(positions, r as f32, 1000.0, InteractionGroups::default());
        fluid
            .nonpressure_forces
            .push(Box::new(XSPHViscosity::new(XSPH_FLUID, 0.0)));
        let fluid = world.add_fluid(fluid);
        let wall = vessel.boundary(setting.spacing());
        let boundary_particles = wall.len();
        let _ = world.add_boundary(Boundary::new(wall, InteractionGroups::default()));
        let mut sim = Sim {
            world,
            fluid,
            setting,
            vessel,
            boundary_particles,
        };
        if fill_height > 0.0 {
            sim.settle();
        }
        sim
    }

    /// Lets the fluid as placed settle upright, its velocities zeroed after every step, so that
    /// it starts at rest at salva's own density (DFSPH removes any density error within one
    /// step, so even a 2 % over-dense start flings the top layer up at metres per second).
    /// Not timed.
    fn settle(&mut self) {
        let steps = (SETTLE_S / self.setting.dt_s).round() as usize;
        for _ in 0..steps {
            self.world.step(self.setting.dt_s as f32, &downward());
            self.fluid_mut()
                .velocities
                .iter_mut()
                .for_each(|v| *v = Vector3::zeros());
        }
    }

    fn fluid(&self) -> &Fluid {
        self.world
            .fluids()
            .get(self.fluid)
            .expect("the fluid exists")
    }

    fn fluid_mut(&mut self) -> &mut Fluid {
        self.world
            .fluids_mut()
            .get_mut(self.fluid)
            .expect("the fluid exists")
    }

    /// Particles in the vessel times salva's own volume per particle (its mass over the rest
    /// density).
    fn volume_ml(&self) -> f64 {
        let count = self
            .fluid()
            .positions
            .iter()
            .filter(|p| self.vessel.contains(p))
            .count();
        count as f64 * self.setting.particle_ml()
    }

    /// The liquid's volume read from its height, for an upright cylinder: 2 × the particles'
    /// mean height is the height of a flat-topped column, times the base's area.
    fn level_volume_ml(&self) -> f64 {
        let heights: Vec<f64> = self
            .fluid()
            .positions
            .iter()
            .filter(|p| self.vessel.contains(p))
            .map(|p| p.y as f64)
            .collect();
        if heights.is_empty() {
            return 0.0;
        }
        let mean = heights.iter().sum::<f64>() / heights.len() as f64;
        let radius = self.vessel.profile[0].0;
        std::f64::consts::PI * radius * radius * 2.0 * mean * 1e6
    }

    fn forget_spilled(&mut self) {
        let (reach, top) = (self.vessel.widest() + FORGET_BEYOND_M, self.vessel.top());
        let far: Vec<usize> = self
            .fluid()
            .positions
            .iter()
            .enumerate()
            .filter(|(_, p)| {
                let (x, y, z) = (p.x as f64, p.y as f64, p.z as f64);
                x.hypot(z) > reach || y < -FORGET_BEYOND_M || y > top + TAP_DROP_M + FORGET_BEYOND_M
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

    fn result(self, trace: Trace, particles: usize, level_drift_ml: f64) -> SalvaResult {
        SalvaResult {
            trace,
            particles,
            boundary_particles: self.boundary_particles,
            level_drift_ml,
        }
    }
}

fn downward() -> Vector3<f32> {
    v(0.0, -GRAVITY_M_PER_S2, 0.0)
}

/// Scenes 1 and 4: the full vessel, gravity turned in its frame as the vessel would tilt.
fn tilt_vessel(setting: SalvaSetting, profile: Vec<(f64, f64)>, final_deg: f64) -> SalvaResult {
    let height = profile.last().map_or(0.0, |p| p.1);
    let mut sim = Sim::new(setting, profile, height);
    let particles = sim.fluid().num_particles();
    let gravity = |t: f64| {
        // Tilting the vessel by θ about z puts world up at (sin θ, cos θ, 0) in its frame.
        let theta = tilt_deg(t, final_deg).to_radians();
        v(
            -GRAVITY_M_PER_S2 * theta.sin(),
            -GRAVITY_M_PER_S2 * theta.cos(),
            0.0,
        )
    };
    let trace = sim.run(
        final_deg / TILT_RATE_DEG_PER_S + TILT_HOLD_S,
        gravity,
        |_, _| {},
    );
    sim.result(trace, particles, 0.0)
}

/// Scene 1: the brim-full cup tilted to 90°.
pub fn tilt(setting: SalvaSetting) -> SalvaResult {
    tilt_vessel(setting, cup_profile(), TILT_FINAL_DEG)
}

/// Scene 4: the full bottle tilted to 120°.
pub fn bottle(setting: SalvaSetting) -> SalvaResult {
    tilt_vessel(setting, bottle_profile(), BOTTLE_FINAL_DEG)
}

/// Scene 2: the cup upright and still, filled to `STILL_FILL_HEIGHT_M`.
pub fn still(setting: SalvaSetting) -> SalvaResult {
    let mut sim = Sim::new(setting, cup_profile(), STILL_FILL_HEIGHT_M);
    let particles = sim.fluid().num_particles();
    let level_before = sim.level_volume_ml();
    let trace = sim.run(STILL_DURATION_S, |_| downward(), |_, _| {});
    let level_drift_ml = sim.level_volume_ml() - level_before;
    sim.result(trace, particles, level_drift_ml)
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
    let mut sim = Sim::new(setting, cup_profile(), 0.0);
    let d = setting.spacing();
    let nozzle_y = CUP_HEIGHT_M + TAP_DROP_M;
    let layer_every = d / TAP_SPEED_M_PER_S;
    let mut next_layer = 0.0;
    let mut emitted = 0usize;
    let per_particle = setting.particle_ml();
    let trace = sim.run(
        TAP_ON_S + TAP_AFTER_S,
        |_| downward(),
        |sim, t| {
            if t >= TAP_ON_S || t < next_layer {
                return;
            }
            next_layer += layer_every;
            let owed =
                (TAP_RATE_ML_PER_S * (t + sim.setting.dt_s).min(TAP_ON_S) / per_particle) as usize;
            let count = owed.saturating_sub(emitted).min(NOZZLE.len());
            let positions: Vec<_> = NOZZLE[..count]
                .iter()
                .map(|&(a, b)| v(a * d, nozzle_y, b * d))
                .collect();
            let velocities = vec![v(0.0, -TAP_SPEED_M_PER_S, 0.0); count];
            sim.fluid_mut().add_particles(&positions, Some(&velocities));
            emitted += count;
        },
    );
    sim.result(trace, emitted, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The boundary sits one radius outside the nominal wall everywhere, the shoulder's
    /// corners included, and the fill holds the nominal volume to within a few per cent.
    #[test]
    fn vessel_walls_are_moved_out_by_a_radius() {
        let r = 0.003;
        let bottle = Vessel::new(bottle_profile(), r);
        assert_eq!(bottle.wall.len(), bottle.profile.len());
        let (x, y) = bottle.wall[0];
        assert!((x - (BOTTLE_BODY_RADIUS_M + r)).abs() < 1e-12 && (y + r).abs() < 1e-12);
        let top = bottle.wall[bottle.wall.len() - 1];
        assert!((top.0 - (BOTTLE_NECK_RADIUS_M + r)).abs() < 1e-12);
        assert!((top.1 - (bottle.top() - r)).abs() < 1e-12);
        // Each corner between two pieces is at distance r from both nominal pieces' lines.
        for (k, corner) in bottle.wall[1..bottle.wall.len() - 1].iter().enumerate() {
            for w in bottle.profile[k..k + 3].windows(2) {
                let (d0, d1) = (w[1].0 - w[0].0, w[1].1 - w[0].1);
                let dist = cross((corner.0 - w[0].0, corner.1 - w[0].1), (d0, d1)) / d0.hypot(d1);
                assert!((dist.abs() - r).abs() < 1e-12, "corner {k}: {dist}");
            }
        }
        for setting in [3.5e-3, 2.5e-3] {
            let setting = SalvaSetting {
                particle_radius_m: setting,
                dt_s: 1e-3,
                density_tolerance: 0.01,
            };
            let cup = Vessel::new(cup_profile(), setting.particle_radius_m);
            let filled =
                cup.fill(setting.spacing(), CUP_HEIGHT_M).len() as f64 * setting.particle_ml();
            let nominal = std::f64::consts::PI * CUP_RADIUS_M * CUP_RADIUS_M * CUP_HEIGHT_M * 1e6;
            assert!(
                (filled / nominal - 1.0).abs() < 0.03,
                "{filled} mL against {nominal} mL"
            );
        }
    }
}
