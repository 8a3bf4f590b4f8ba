//! One container's state: its cavity, pose over the current step, the liquid it holds, and
//! what the step derives from those (outflow point, maximum volume, level). Owns no rules of
//! interaction: capture, dipping and outflow live in their own modules.

use crate::Pose;
use crate::geometry::{Cavity, LevelMethod, LevelModel, Sphere};
use glam::DVec3;

/// Cubic metres to millilitres: the geometry speaks m³, the liquid mL.
pub const ML_PER_M3: f64 = 1e6;

#[derive(Clone, Debug)]
pub struct Container {
    pub(crate) id: String,
    pub(crate) movable: bool,
    pub(crate) cavity: Cavity,
    pub(crate) level_model: LevelModel,
    /// Pose at the start and at the end of the current step: capture is tested in the
    /// container's moving frame between the two (section 2.2.1, note).
    pub(crate) pose_before: Pose,
    pub(crate) pose: Pose,
    /// The pose the next step moves to (set by inputs between steps).
    pub(crate) pose_target: Pose,
    pub(crate) volume_ml: f64,
    /// Liquid that has left the volume but is less than one whole particle (section 1.2,
    /// note): still counted as the container's until it makes up a particle.
    pub(crate) outflow_carry_ml: f64,
    pub(crate) derived: Derived,
    /// Whether the pose changed in the current step: unchanged containers keep F and V_m.
    pub(crate) moved: bool,
    /// The volume the surface was last derived from alone (no dipping), so that a container
    /// at rest with unchanged liquid does not solve for its level again.
    level_of_volume: Option<f64>,
}

/// What the step computes from pose and volume; valid after each step.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Derived {
    /// World up in the local frame.
    pub up_local: DVec3,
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
        cavity: Cavity,
        level_model: LevelModel,
        pose: Pose,
        volume_ml: f64,
    ) -> Container {
        let mut container = Container {
            id,
            movable,
            cavity,
            level_model,
            pose_before: pose,
            pose,
            pose_target: pose,
            volume_ml,
            outflow_carry_ml: 0.0,
            moved: true,
            level_of_volume: None,
            derived: Derived {
                up_local: DVec3::Y,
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
    pub fn cavity(&self) -> &Cavity {
        &self.cavity
    }
    pub fn pose(&self) -> Pose {
        self.pose
    }
    /// The liquid held, including the fraction of a particle owed to the outflow.
    pub fn volume_ml(&self) -> f64 {
        self.volume_ml + self.outflow_carry_ml
    }
    pub fn capacity_ml(&self) -> f64 {
        self.cavity.volume() * ML_PER_M3
    }
    pub fn max_volume_ml(&self) -> f64 {
        self.derived.max_volume_ml
    }
    /// World height of the liquid surface, `None` when the container is empty.
    pub fn surface_y(&self) -> Option<f64> {
        self.derived.surface_y
    }
    pub fn outflow_point(&self) -> DVec3 {
        self.derived.outflow_world
    }
    pub fn level_method(&self) -> LevelMethod {
        self.level_model.method()
    }
    pub fn level_error_m(&self) -> f64 {
        self.level_model.measured_error_m()
    }
    pub fn bounding_sphere(&self) -> Sphere {
        self.derived.sphere
    }

    /// The liquid surface as a polygon in world coordinates (empty when there is none).
    pub fn surface_polygon(&self, out: &mut Vec<DVec3>) {
        out.clear();
        if let Some(y) = self.derived.surface_y {
            let local_h = y - self.pose.position.y;
            self.cavity
                .section_polygon(self.derived.up_local, local_h, out);
            for p in out.iter_mut() {
                *p = self.pose.to_world(*p);
            }
        }
    }

    pub(crate) fn lowest_point_world(&self) -> DVec3 {
        self.derived.lowest_world
    }

    /// Local height of the world plane `y = world_y` along `up_local`.
    pub(crate) fn local_height(&self, world_y: f64) -> f64 {
        world_y - self.pose.position.y
    }

    /// Volume (mL) of the cavity below world height `world_y` at the current pose.
    pub(crate) fn volume_below_world(&self, world_y: f64) -> f64 {
        let h = self.local_height(world_y);
        self.level_model
            .volume_below(&self.cavity, self.derived.up_local, h)
            * ML_PER_M3
    }

    /// World height of the surface that `volume_ml` of liquid would have (eq. 2.3).
    pub(crate) fn level_world(&self, volume_ml: f64) -> f64 {
        let h = self.level_model.level_for_volume(
            &self.cavity,
            self.derived.up_local,
            volume_ml / ML_PER_M3,
        );
        self.pose.position.y + h
    }

    /// Recomputes F, V_m and the world sphere after the pose changed.
    pub(crate) fn derive_pose(&mut self) {
        let up_local = self.pose.local_direction(DVec3::Y);
        let outflow_local = self.cavity.outflow_point(up_local);
        let local_sphere = self.cavity.bounding_sphere();
        let lowest_local = self
            .cavity
            .vertices()
            .iter()
            .copied()
            .min_by(|a, b| up_local.dot(*a).total_cmp(&up_local.dot(*b)))
            .unwrap_or(DVec3::ZERO);
        let max_volume_ml =
            self.level_model
                .volume_below(&self.cavity, up_local, up_local.dot(outflow_local))
                * ML_PER_M3;
        self.derived = Derived {
            up_local,
            outflow_local,
            outflow_world: self.pose.to_world(outflow_local),
            max_volume_ml,
            surface_y: self.derived.surface_y,
            sphere: Sphere {
                center: self.pose.to_world(local_sphere.center),
                radius: local_sphere.radius,
            },
            bottom_y: self.pose.position.y + up_local.dot(lowest_local),
            lowest_world: self.pose.to_world(lowest_local),
        };
    }

    /// Sets the surface height: `known` when an interaction solved it, else from the volume.
    pub(crate) fn derive_level(&mut self, known: Option<f64>) {
        if known.is_none() && !self.moved && self.level_of_volume == Some(self.volume_ml) {
            return;
        }
        self.level_of_volume = if known.is_none() {
            Some(self.volume_ml)
        } else {
            None
        };
        self.derived.surface_y = if self.volume_ml <= 0.0 {
            None
        } else {
            Some(known.unwrap_or_else(|| self.level_world(self.volume_ml)))
        };
    }

    /// World velocity of the local point `local` over the step.
    pub(crate) fn point_velocity(&self, local: DVec3, dt: f64) -> DVec3 {
        (self.pose.to_world(local) - self.pose_before.to_world(local)) / dt
    }
}
