//! One container's state: its cavity, pose over the current step, the liquid it holds, and
//! what the step derives from those (outflow point, maximum volume, level). Owns no rules of
//! interaction: capture, dipping and outflow live in their own modules, and the liquid between
//! a concave container's regions is `region_liquid`'s (the container keeps the total).

use crate::bubbles::Glug;
use crate::composition::{Composition, SpeciesMl};
use crate::geometry::{Cavity, LevelMethod, LevelModel, RegionTree, Sphere};
use crate::pose::Pose;
use crate::region_frame::RegionFrame;
use crate::region_liquid::RegionLiquid;
use crate::region_state::RegionState;
use crate::slosh::Slosh;
use crate::units::ML_PER_M3;
use glam::DVec3;

/// A container holding this fraction of its capacity or less short of it counts as full.
const FULL: f64 = 1e-9;

/// What a container's pose did at the start of a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Move {
    Still,
    /// Moved at most at the teleport speed: its point velocity is the pose change over Δt.
    Moved,
    /// Jumped faster than the teleport speed: it is at its new pose at rest.
    Teleport,
}

#[derive(Clone, Debug)]
pub struct Container {
    pub(crate) id: String,
    pub(crate) movable: bool,
    /// The cavity as convex regions (one for a convex container), section 4.
    pub(crate) regions: RegionTree,
    /// The mouth region.
    pub(crate) root: usize,
    /// One level model per region.
    pub(crate) level_models: Vec<LevelModel>,
    /// Pose at the start and at the end of the current step: capture is tested in the
    /// container's moving frame between the two (section 2.2.1, note).
    pub(crate) pose_before: Pose,
    pub(crate) pose: Pose,
    /// The pose the next step moves to (set by inputs between steps).
    pub(crate) pose_target: Pose,
    /// The liquid held (mL): the sum of the regions' liquid, kept as its own number so that
    /// the ledger sees only the changes made to it.
    pub(crate) volume_ml: f64,
    /// Walls that pass no gas (3.14-3.16).
    gas_tight: bool,
    /// Each region's liquid, level group and surface.
    pub(crate) liquid: RegionLiquid,
    /// The bubble entering its mouth, or letting liquid out (gas-tight walls, `bubbles`).
    pub(crate) glug: Glug,
    /// Liquid that has left the volume but is less than one whole particle (section 1.2,
    /// note): out of the cavity, counted by the ledger as in flight until it makes up a
    /// particle.
    pub(crate) outflow_carry_ml: f64,
    /// What the carry is made of.
    pub(crate) outflow_carry_composition: Composition,
    /// Particles the outflow wanted to emit in the last step but could not for the bound on
    /// particles in flight; their liquid waits in the volume. Kept so that a deferral is
    /// counted once, when it starts, not again every step it waits.
    pub(crate) outflow_waiting_particles: u64,
    pub(crate) derived: Derived,
    /// Whether the pose changed in the current step: unchanged containers keep F and V_m.
    moved: bool,
    /// The volume the surface was last derived from alone (no dipping), and whether the
    /// container was under its host then, so that a container at rest with unchanged liquid
    /// does not solve for its level again.
    level_of_volume: Option<(f64, bool)>,
    /// V_m of the pose alone (a concave container's as its regions last settled);
    /// `derived.max_volume_ml` is raised above it to `dipped_hold_ml` while the container is
    /// dipped with its mouth under its host's surface.
    pose_max_volume_ml: f64,
    dipped_hold_ml: f64,
    /// Whether the host's surface stands above the whole cavity this step (set by dipping):
    /// then a full container's liquid is the host's and it draws no surface (2.17).
    under_host: bool,
    /// The surface's swing (`slosh`) and whether its normal changed in the current step:
    /// then F, V_m and the level are derived again even at rest.
    pub(crate) slosh: Slosh,
    pub(crate) surface_swung: bool,
    /// A concave container's swing per level group (`group_slosh`): one per region, each
    /// region holding its group's (the group's first region's is the one advanced); empty
    /// for a convex container or with sloshing off.
    pub(crate) group_slosh: Vec<Slosh>,
    /// Each region's liquid when its group's swing last advanced: what a merge weighs the
    /// swings it joins by.
    pub(crate) swing_weight_ml: Vec<f64>,
    /// Each region's liquid up in the local frame: its level group's swung normal, world up
    /// at rest; what the region rules measure heights along.
    pub(crate) region_up: Vec<DVec3>,
    /// Whether a merge handed a swing on since the last step (its regions' ups are stale).
    pub(crate) swing_handed_on: bool,
}

/// What the step computes from pose and volume; valid after each step.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Derived {
    /// World up in the local frame: what the rules along gravity read (capture, dipping).
    pub up_local: DVec3,
    /// The swung surface normal in the local frame (`up_local` at rest): the liquid's up for
    /// the level, F, V_m, the outflow and the regions' rules. Their heights are the
    /// origin's world height plus the height along it above the origin.
    pub liquid_up_local: DVec3,
    /// F's height in those terms (its world height at rest).
    pub outflow_height: f64,
    /// Outflow point F (eq. 2.2), local and world.
    pub outflow_local: DVec3,
    pub outflow_world: DVec3,
    /// V_m (mL) at this pose.
    pub max_volume_ml: f64,
    /// World height of the liquid surface; `None` when empty.
    pub surface_y: Option<f64>,
    /// World-space sphere enclosing the cavity at the end of the step.
    pub sphere: Sphere,
    /// Lowest world height of the cavity, and a cavity point at that height.
    pub bottom_y: f64,
    pub lowest_world: DVec3,
}

impl Container {
    pub(crate) fn new(
        id: String,
        movable: bool,
        regions: RegionTree,
        level_models: Vec<LevelModel>,
        pose: Pose,
        (volume_ml, composition): (f64, Composition),
        gas_tight: bool,
    ) -> Container {
        let root = regions.root() as usize;
        let region_up = vec![DVec3::Y; regions.len()];
        let liquid = RegionLiquid::new(&regions, volume_ml, composition);
        let mut container = Container {
            id,
            movable,
            root,
            level_models,
            pose_before: pose,
            pose,
            pose_target: pose,
            volume_ml,
            gas_tight,
            liquid,
            glug: Glug::default(),
            regions,
            outflow_carry_ml: 0.0,
            outflow_carry_composition: composition,
            outflow_waiting_particles: 0,
            moved: true,
            level_of_volume: None,
            pose_max_volume_ml: 0.0,
            dipped_hold_ml: 0.0,
            under_host: false,
            // Level until the builder sets the scene's swing (`build::build_container`).
            slosh: Slosh::new(false, crate::slosh::DEFAULT_DAMPING_RATIO),
            surface_swung: false,
            group_slosh: Vec::new(),
            swing_weight_ml: Vec::new(),
            region_up,
            swing_handed_on: false,
            derived: Derived {
                up_local: DVec3::Y,
                liquid_up_local: DVec3::Y,
                outflow_height: 0.0,
                outflow_local: DVec3::ZERO,
                outflow_world: DVec3::ZERO,
                max_volume_ml: 0.0,
                surface_y: None,
                sphere: Sphere {
                    center: DVec3::ZERO,
                    radius: 0.0,
                },
                bottom_y: 0.0,
                lowest_world: DVec3::ZERO,
            },
        };
        container.derive_pose();
        container.derive_level(None);
        container
    }

    pub fn id(&self) -> &str {
        &self.id
    }
    pub fn movable(&self) -> bool {
        self.movable
    }
    /// The mouth region's cavity (the whole cavity for a convex container).
    pub fn cavity(&self) -> &Cavity {
        self.regions.root_cavity()
    }
    /// The cavity as convex regions (section 4); one region for a convex container.
    pub fn regions(&self) -> &RegionTree {
        &self.regions
    }
    /// Each region's liquid: volume, level, surface and groups, valid after each step.
    pub fn region_states(&self) -> &[RegionState] {
        self.liquid.states()
    }
    /// Whether walls pass no gas (3.14-3.16).
    pub fn gas_tight_walls(&self) -> bool {
        self.gas_tight
    }
    /// Whether the container has more than one region.
    pub fn is_concave(&self) -> bool {
        self.regions.len() > 1
    }
    pub fn pose(&self) -> Pose {
        self.pose
    }
    /// The liquid held: never more than the capacity, nor (under the instant law, with room
    /// in flight) than V_m after a step. The fraction of a particle owed to the outflow is
    /// not in it (`outflow_carry_ml`).
    pub fn volume_ml(&self) -> f64 {
        self.volume_ml
    }
    /// Liquid poured out but less than one whole particle (mL): out of the cavity, counted
    /// in the ledger's `in_flight_ml`.
    pub fn outflow_carry_ml(&self) -> f64 {
        self.outflow_carry_ml
    }
    /// The liquid held, by species (mL): each region's volume times its composition.
    pub fn contents(&self) -> SpeciesMl {
        if !self.is_concave() {
            return SpeciesMl::of(self.liquid.composition(0), self.volume_ml);
        }
        let mut total = SpeciesMl::default();
        for r in 0..self.regions.len() {
            total.add_all(&self.liquid.contents(r));
        }
        total
    }
    /// Region `r`'s liquid by species (mL).
    pub fn region_contents(&self, r: usize) -> SpeciesMl {
        if !self.is_concave() {
            return self.contents();
        }
        self.liquid.contents(r)
    }
    /// The outflow carry by species (mL), counted in flight.
    pub fn outflow_carry_contents(&self) -> SpeciesMl {
        SpeciesMl::of(&self.outflow_carry_composition, self.outflow_carry_ml)
    }
    pub fn capacity_ml(&self) -> f64 {
        self.regions.volume() * ML_PER_M3
    }
    pub fn max_volume_ml(&self) -> f64 {
        self.derived.max_volume_ml
    }
    /// World height of the liquid surface above the container's origin (the swung plane
    /// passes through it with normal [`Container::surface_normal`]), `None` when empty.
    pub fn surface_y(&self) -> Option<f64> {
        self.derived.surface_y.map(|y| self.plane_world_y(y))
    }
    pub fn outflow_point(&self) -> DVec3 {
        self.derived.outflow_world
    }
    /// The mouth region's level method.
    pub fn level_method(&self) -> LevelMethod {
        self.level_models[self.root].method()
    }
    /// The worst measured level error over the regions.
    pub fn level_error_m(&self) -> f64 {
        self.level_models
            .iter()
            .map(LevelModel::measured_error_m)
            .fold(0.0, f64::max)
    }
    /// Each region's level model, with its measured errors and what choosing it cost.
    pub fn level_models(&self) -> &[LevelModel] {
        &self.level_models
    }
    pub fn bounding_sphere(&self) -> Sphere {
        self.derived.sphere
    }

    /// The liquid surface as a polygon in world coordinates (empty when there is none, or when
    /// the container is full under its host's surface). For a concave container: the surface
    /// of the region `surface_y` belongs to (see [`Container::region_surface_polygon`] for
    /// every region's).
    pub fn surface_polygon(&self, out: &mut Vec<DVec3>) {
        out.clear();
        // A convex container's one region shows what the container shows.
        let region = if self.is_concave() {
            self.liquid.surface_region(self.root)
        } else {
            Some(0)
        };
        if let Some(r) = region {
            self.region_surface_polygon(r, out);
        }
    }

    /// Region `region`'s surface as a polygon in world coordinates (empty when it has none,
    /// 3.8-3.13); regions sharing a `surface_group` draw as one surface.
    pub fn region_surface_polygon(&self, region: usize, out: &mut Vec<DVec3>) {
        out.clear();
        let Some(state) = self.liquid.states().get(region) else {
            return;
        };
        let (true, Some(y)) = (state.has_surface, state.surface_y) else {
            return;
        };
        let cavity = &self.regions.regions()[region].cavity;
        let up = self.region_up[region];
        let (lo, hi) = cavity.height_range(up);
        // A region full exactly to its top shows its top (a section just below it).
        let inset = 1e-9 * cavity.bounding_sphere().radius;
        let h = (y - self.pose.position.y).clamp(lo + inset, hi - inset);
        cavity.section_polygon(up, h, out);
        for p in out.iter_mut() {
            *p = self.pose.to_world(*p);
        }
    }

    /// World height of the highest liquid surface over its regions, `None` when empty: where
    /// a bubble rising through its liquid reaches the air.
    pub(crate) fn highest_surface_y(&self) -> Option<f64> {
        if !self.is_concave() {
            return self.derived.surface_y;
        }
        self.liquid
            .states()
            .iter()
            .filter_map(|s| s.surface_y.filter(|_| s.volume_ml > 0.0))
            .reduce(f64::max)
    }

    pub(crate) fn lowest_point_world(&self) -> DVec3 {
        self.derived.lowest_world
    }

    /// World height of the mouth's highest point: once liquid covers it from inside, the air
    /// above it cannot get out (the air cap of a dipped container).
    pub(crate) fn mouth_top_world_y(&self) -> f64 {
        let up = self.derived.up_local;
        let top = self
            .cavity()
            .mouth()
            .boundary
            .iter()
            .fold(f64::NEG_INFINITY, |m, p| m.max(up.dot(*p)));
        self.pose.position.y + top
    }

    /// World height of the cavity's highest point (over all its regions).
    pub(crate) fn top_world_y(&self) -> f64 {
        (0..self.regions.len()).fold(f64::NEG_INFINITY, |m, r| {
            m.max(self.liquid.derived(r).top_y)
        })
    }

    /// Ends the last step's dipped state: V_m is the pose's again and no host covers it.
    pub(crate) fn end_dipped_state(&mut self) {
        self.under_host = false;
        self.dipped_hold_ml = 0.0;
        self.derived.max_volume_ml = self.pose_max_volume_ml;
        self.liquid.set_mouth_dipped(false);
    }

    /// A container dipped with its mouth under its host's surface holds `held_ml` this
    /// step without pouring it (its liquid stands level with the host's or under trapped air),
    /// and is `under` the host when the host's surface is above its whole cavity.
    pub(crate) fn hold_while_dipped(&mut self, held_ml: f64, under: bool) {
        self.under_host = under;
        self.dipped_hold_ml = held_ml;
        self.liquid.set_mouth_dipped(true);
        self.derived.max_volume_ml = self.pose_max_volume_ml.max(held_ml);
    }

    /// Whether the pose changed in the current step.
    pub(crate) fn moved(&self) -> bool {
        self.moved
    }

    /// Starts a step: the pose at its start is the last step's end, and the container moves
    /// to its target. A move faster than `teleport_speed` (m/s, see [`Container::move_speed`])
    /// is a teleport, not a motion: the container arrives at rest (its pose at the start of
    /// the step is taken to be the new one too), so its point velocity over the step is zero
    /// and the liquid it pours or deflects is handed no speed from the jump.
    /// The surface then swings with the motion (`swing`: `gravity` |g|, held level while
    /// `dipped`).
    pub(crate) fn move_to_target(
        &mut self,
        teleport_speed: f64,
        dt: f64,
        gravity: f64,
        dipped: bool,
    ) -> Move {
        self.moved = self.pose_target != self.pose;
        // A move at the teleport speed, to rounding, is still a motion.
        let teleport =
            self.moved && self.move_speed(self.pose_target, dt) > teleport_speed * (1.0 + 1e-9);
        self.pose_before = if teleport || !self.moved {
            self.pose_target
        } else {
            self.pose
        };
        self.pose = self.pose_target;
        self.surface_swung = self.swing(gravity, dt, dipped);
        if self.moved || self.surface_swung {
            self.derive_pose();
        }
        match (self.moved, teleport) {
            (false, _) => Move::Still,
            (true, false) => Move::Moved,
            (true, true) => Move::Teleport,
        }
    }

    /// A bound on the speed of the container's fastest point (any point of its bounding
    /// sphere) if it went from its pose to `to` in `seconds`: what `move_to_target` compares
    /// with the teleport speed.
    pub fn move_speed(&self, to: Pose, seconds: f64) -> f64 {
        let sphere = self.regions.bounding_sphere();
        self.pose
            .fastest_point_speed(&to, sphere.center, sphere.radius, seconds)
    }

    /// Recomputes F, V_m and the world sphere after the pose changed or the surface swung;
    /// for regions, their heights, outflow points and the connection faces' low_ab and
    /// high_ab.
    fn derive_pose(&mut self) {
        let up_local = self.pose.local_direction(DVec3::Y);
        let liquid_up = self.liquid_up(up_local);
        let local_sphere = self.regions.bounding_sphere();
        self.derive_region_up(up_local, liquid_up);
        // F is the mouth's, along its level group's normal.
        let outflow_up = self.region_up[self.root];
        let outflow_local = self.cavity().outflow_point(outflow_up);
        let max_volume_ml = if self.is_concave() {
            self.derived.max_volume_ml
        } else {
            // One pass over the faces for V_m and the level's first guess (`derive_level`).
            let (model, outflow_h) = (&self.level_models[0], liquid_up.dot(outflow_local));
            model.prepare_for(
                self.cavity(),
                liquid_up,
                outflow_h,
                self.volume_ml / ML_PER_M3,
            );
            model.volume_below(self.cavity(), liquid_up, outflow_h) * ML_PER_M3
        };
        // After V_m: at rest the kernel is oriented along gravity and holds the lowest point.
        let (bottom_y, lowest_world) = self.lowest_along_gravity(up_local);
        let outflow_world = self.pose.to_world(outflow_local);
        let outflow_height = if self.is_concave() {
            self.region_height(outflow_up, up_local, outflow_local, outflow_world)
        } else {
            self.liquid_height(liquid_up, outflow_local, outflow_world)
        };
        if !self.is_concave() {
            self.pose_max_volume_ml = max_volume_ml;
        }
        self.derived = Derived {
            up_local,
            liquid_up_local: liquid_up,
            outflow_height,
            outflow_local,
            outflow_world,
            max_volume_ml,
            surface_y: self.derived.surface_y,
            sphere: Sphere {
                center: self.pose.to_world(local_sphere.center),
                radius: local_sphere.radius,
            },
            bottom_y,
            lowest_world,
        };
        self.liquid
            .derive_pose(&self.regions, &self.region_up, &self.pose, outflow_local);
    }

    /// Sets the surface height: `known` (a region of the host and the surface height that
    /// dipping solved over its level group) when an interaction solved it, else from the
    /// volumes; for a concave container, after flow and unification between its regions.
    /// Returns whether it had to solve (false: at rest with unchanged liquid).
    pub(crate) fn derive_level(&mut self, known: Option<(usize, f64)>) -> bool {
        if self.is_concave() {
            let solve = known.is_some() || !self.liquid.is_settled_at(self.volume_ml);
            if solve {
                self.settle_regions();
            }
            let under = self.under_host;
            let (frame, liquid) = self.frame_and_liquid();
            if let Some((r, y)) = known {
                liquid.apply_host_level(&frame, r, y);
            }
            liquid.cover_by_host(&frame, under);
            // Covered, it shows no surface but its liquid still stands at the mouth's level.
            let surface = self.liquid.surface_region(self.root).unwrap_or(self.root);
            self.derived.surface_y = self.liquid.states()[surface].surface_y;
            return solve;
        }
        let at = (self.volume_ml, self.under_host);
        let still = !self.moved && !self.surface_swung;
        if known.is_none() && still && self.level_of_volume == Some(at) {
            return false;
        }
        self.level_of_volume = known.is_none().then_some(at);
        self.liquid.set_single_volume(self.volume_ml);
        self.derived.surface_y = if self.volume_ml <= 0.0 {
            None
        } else {
            Some(known.map_or_else(|| self.level_world(self.volume_ml), |k| k.1))
        };
        let outflow_point = self.derived.outflow_world;
        // Full under the host's surface, its liquid is the host's: no surface (2.17).
        let covered = self.under_host && self.volume_ml >= self.capacity_ml() * (1.0 - FULL);
        self.liquid.set_single_state(RegionState {
            volume_ml: self.volume_ml,
            capacity_ml: self.capacity_ml(),
            surface_y: self.derived.surface_y,
            has_surface: self.derived.surface_y.is_some() && !covered,
            level_group: 0,
            surface_group: self.derived.surface_y.map(|_| 0),
            outflow_point,
        });
        true
    }

    /// The concave container's flows, levels and surfaces (section 4), before the outflow.
    /// Convex containers have nothing to settle.
    pub(crate) fn settle_before_outflow(&mut self) {
        if self.is_concave() && !self.liquid.is_settled_at(self.volume_ml) {
            self.settle_regions();
        }
    }

    /// Settles the regions' liquid (`RegionLiquid::settle`) and takes V_m from it, raised to
    /// what it holds while dipped.
    fn settle_regions(&mut self) {
        let volume_ml = self.volume_ml;
        let (frame, liquid) = self.frame_and_liquid();
        let max_volume_ml = liquid.settle(&frame, volume_ml);
        self.pose_max_volume_ml = max_volume_ml;
        self.derived.max_volume_ml = max_volume_ml.max(self.dipped_hold_ml);
        self.hand_on_swing();
    }

    /// The regions at the current pose, as the region rules read them.
    pub(crate) fn frame(&self) -> RegionFrame<'_> {
        RegionFrame {
            regions: &self.regions,
            level_models: &self.level_models,
            up_local: &self.region_up,
            origin_y: self.pose.position.y,
            outflow_y: self.derived.outflow_height,
            mouth: self.root,
            gas_tight: self.gas_tight,
        }
    }

    /// `frame` beside the regions' liquid, for the rules that change it.
    fn frame_and_liquid(&mut self) -> (RegionFrame<'_>, &mut RegionLiquid) {
        let frame = RegionFrame {
            regions: &self.regions,
            level_models: &self.level_models,
            up_local: &self.region_up,
            origin_y: self.pose.position.y,
            outflow_y: self.derived.outflow_height,
            mouth: self.root,
            gas_tight: self.gas_tight,
        };
        (frame, &mut self.liquid)
    }

    /// World velocity of the local point `local` over the step (zero after a teleport).
    pub(crate) fn point_velocity(&self, local: DVec3, dt: f64) -> DVec3 {
        (self.pose.to_world(local) - self.pose_before.to_world(local)) / dt
    }
}
