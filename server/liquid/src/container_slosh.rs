//! A container's side of sloshing: its velocity and free surface handed to `slosh`, and the
//! swung plane read back in world terms. Owns no state (the swing is `Container::slosh`) and
//! must not change the liquid: the container derives F, V_m and the level from the normal.

use crate::container::Container;
use crate::slosh::{self, Slosh};
use crate::units::ML_PER_M3;
use glam::{DVec2, DVec3};

impl Container {
    /// The world normal of the liquid surface: `[0, 1, 0]` at rest or with sloshing off.
    pub fn surface_normal(&self) -> DVec3 {
        if self.group_slosh.is_empty() {
            return self.slosh.normal();
        }
        self.region_surface_normal(self.shown_region())
    }

    /// Whether the surface is swinging (tilted off level): exactly level at rest and with
    /// sloshing off.
    pub(crate) fn surface_swinging(&self) -> bool {
        self.slosh.normal() != DVec3::Y
    }

    /// World height, above the container's origin, of the plane whose height in the
    /// liquid's terms (origin's height plus the height along the normal) is `y`.
    pub fn plane_world_y(&self, y: f64) -> f64 {
        let n = self.surface_normal();
        if n == DVec3::Y {
            return y;
        }
        let origin_y = self.pose.position.y;
        origin_y + (y - origin_y) / n.y
    }

    /// The liquid's up in the container's frame: the swung normal, exactly `up_local` (world
    /// up there) at rest.
    pub(crate) fn liquid_up(&self, up_local: DVec3) -> DVec3 {
        let normal = self.slosh.normal();
        if normal == DVec3::Y {
            up_local
        } else {
            self.pose.local_direction(normal)
        }
    }

    /// The height, in the liquid's terms (the origin's world height plus the height along
    /// `liquid_up` above it), of the local point `local` at `world`: its world height at rest,
    /// to the bit.
    pub(crate) fn liquid_height(&self, liquid_up: DVec3, local: DVec3, world: DVec3) -> f64 {
        if self.slosh.normal() == DVec3::Y {
            world.y
        } else {
            self.pose.position.y + liquid_up.dot(local)
        }
    }

    /// The cavity's lowest world height and point along gravity (`up_local`): kept when only
    /// the surface swung; else from the vertices' runs, which leave the exact kernel along
    /// the normal that orients the liquid.
    pub(crate) fn lowest_along_gravity(&self, up_local: DVec3) -> (f64, DVec3) {
        if !self.moved() {
            return (self.derived.bottom_y, self.derived.lowest_world);
        }
        let lowest_local = self.regions.lowest_vertex(up_local);
        (
            self.pose.position.y + up_local.dot(lowest_local),
            self.pose.to_world(lowest_local),
        )
    }

    /// Advances the surface's swing over the step just moved (velocity of the liquid's rough
    /// centre, `liquid_centre_local`, from the poses at its start and end: zero after a
    /// teleport, so a jump kicks nothing); held level while dipped or hosting (dipping measures along gravity). Returns
    /// whether the normal changed.
    pub(crate) fn swing(&mut self, gravity: f64, dt: f64, dipped: bool) -> bool {
        if !self.slosh.on || (!self.moved() && self.slosh.settled() && self.groups_settled()) {
            return false;
        }
        let velocity = self.point_velocity(self.liquid_centre_local(), dt);
        if !self.group_slosh.is_empty() {
            return self.swing_groups(velocity, gravity, dt, dipped);
        }
        if dipped {
            return self.slosh.hold(velocity);
        }
        if self.slosh.is_quiet(velocity) {
            return false;
        }
        let (orientation, up, volume) = (
            self.pose.orientation,
            self.derived.liquid_up_local,
            self.volume_ml,
        );
        let mut slosh = std::mem::replace(&mut self.slosh, Slosh::new(false, 0.0));
        let omega = slosh.omega(orientation, up, volume, || self.group_frequency(0, gravity));
        let changed = if omega.min_element() <= 0.0 {
            slosh.hold(velocity)
        } else {
            slosh.advance(velocity, omega, gravity, dt)
        };
        self.slosh = slosh;
        changed
    }

    /// Where the liquid's mass sits, roughly, in the container's frame: from the cavity's
    /// centre (full) down along the surface normal to the bottom of its bounding sphere
    /// (empty), in proportion to the fill. Its acceleration drives the swing, so turning a cup
    /// about its base jolts a little liquid at the bottom less than the cup's rim; and it moves
    /// smoothly with fill and normal, so choosing it kicks nothing.
    fn liquid_centre_local(&self) -> DVec3 {
        let sphere = self.regions.bounding_sphere();
        let fill = (self.volume_ml / self.capacity_ml()).clamp(0.0, 1.0);
        sphere.center - self.derived.liquid_up_local * (sphere.radius * (1.0 - fill))
    }

    /// The first mode's frequency along world x and z for the surface of the level group
    /// of region `g` (its first region) as it stood after the last step (docs/model.md,
    /// "Sloshing"): separate surfaces of one level group (a U-tube's arms) swing as a
    /// column, one surface by its shape and mean depth.
    pub(crate) fn group_frequency(&self, g: usize, gravity: f64) -> DVec2 {
        let states = self.region_states();
        let group = states[g].level_group;
        let shows = |k: usize| states[k].has_surface && states[k].level_group == group;
        let mouth = self.mouth_region();
        let surface = if shows(mouth) {
            Some(mouth)
        } else {
            (0..states.len()).find(|&k| shows(k))
        };
        let Some(surface) = surface else {
            return DVec2::ZERO;
        };
        let volume_m3 = self.group_volume_ml(surface) / ML_PER_M3;
        let up = self.region_up[g];
        let height = |y: f64| y - self.pose.position.y;
        let (mut area, mut arms) = (0.0, false);
        for (k, state) in states.iter().enumerate() {
            let (true, Some(y)) = (
                state.has_surface && state.level_group == group,
                state.surface_y,
            ) else {
                continue;
            };
            arms |= state.surface_group != states[surface].surface_group;
            area += self.regions.regions()[k].cavity.section_area(up, height(y));
        }
        if arms {
            return slosh::column_frequency(area, volume_m3, gravity);
        }
        let Some(y) = states[surface].surface_y else {
            return DVec2::ZERO;
        };
        let cavity = &self.regions.regions()[surface].cavity;
        let (width, area) = slosh::surface_shape(
            cavity.vertices(),
            cavity.triangles(),
            up,
            height(y),
            self.pose.orientation,
        );
        slosh::surface_frequency(width, area, volume_m3, gravity)
    }
}
