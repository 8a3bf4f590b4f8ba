//! A concave container's swing per level group (docs/model.md, "Sloshing"): each level group
//! (3.3-3.5) swings on its own, at the first mode of its own liquid, driven by the
//! container's motion; a group that merges takes its parts' swing weighted by their volume,
//! one that splits leaves each part the swing it had. Owns the per-region copies of the
//! groups' swings (`Container::group_slosh`) and the regions' liquid ups they give
//! (`Container::region_up`); must not change the liquid (the region rules read the ups).

use crate::container::Container;
use crate::slosh::Slosh;
use glam::{DVec2, DVec3};

impl Container {
    /// Sets the container's swing from the scene: a concave one gets one per region, sized
    /// here so that the step allocates none.
    pub(crate) fn set_slosh(&mut self, slosh: Slosh) {
        let swings = self.is_concave() && slosh.on;
        let regions = if swings { self.regions.len() } else { 0 };
        self.group_slosh = vec![slosh.clone(); regions];
        self.swing_weight_ml = vec![0.0; regions];
        self.slosh = slosh;
    }

    /// The world normal of region `r`'s liquid surface: its level group's swung normal.
    pub fn region_surface_normal(&self, r: usize) -> DVec3 {
        self.group_slosh
            .get(r)
            .map_or_else(|| self.slosh.normal(), Slosh::normal)
    }

    /// World height, above the container's origin, of region `r`'s plane whose height in
    /// the liquid's terms is `y` (see [`Container::plane_world_y`]).
    pub fn region_plane_world_y(&self, r: usize, y: f64) -> f64 {
        let n = self.region_surface_normal(r);
        if n == DVec3::Y {
            return y;
        }
        let origin_y = self.pose.position.y;
        origin_y + (y - origin_y) / n.y
    }

    /// Each region's liquid up at the current pose: its group's normal in the local frame,
    /// exactly `up_local` at rest; `liquid_up` (the container's) for all without groups that
    /// swing apart.
    pub(crate) fn derive_region_up(&mut self, up_local: DVec3, liquid_up: DVec3) {
        if self.group_slosh.is_empty() {
            self.region_up.fill(liquid_up);
            return;
        }
        for (up, slosh) in self.region_up.iter_mut().zip(&self.group_slosh) {
            let normal = slosh.normal();
            *up = if normal == DVec3::Y {
                up_local
            } else {
                self.pose.local_direction(normal)
            };
        }
    }

    /// A height in region terms: the world height at rest (`up == up_local`), to the bit, else
    /// the origin's world height plus the height along `up`.
    pub(crate) fn region_height(
        &self,
        up: DVec3,
        up_local: DVec3,
        local: DVec3,
        world: DVec3,
    ) -> f64 {
        if up == up_local {
            world.y
        } else {
            self.pose.position.y + up.dot(local)
        }
    }

    /// Advances each level group's swing over the step (as `Container::swing` does the
    /// container's): the groups are the last settle's, each advanced in its first region's
    /// copy at its own frequency and copied to its other regions. A group with no surface
    /// (no liquid) has nothing to swing and follows the group the container shows its surface
    /// in, which is also the container's own swing (its liquid up). Returns whether any
    /// region's normal changed.
    pub(crate) fn swing_groups(
        &mut self,
        velocity: DVec3,
        gravity: f64,
        dt: f64,
        dipped: bool,
    ) -> bool {
        let n = self.regions.len();
        let orientation = self.pose.orientation;
        for r in 0..n {
            let held = self.region_states()[r].volume_ml;
            self.swing_weight_ml[r] = held;
        }
        let shown = self.region_states()[self.shown_region()].level_group as usize;
        let mut slots = std::mem::take(&mut self.group_slosh);
        let mut changed = std::mem::take(&mut self.swing_handed_on);
        for (g, slosh) in slots.iter_mut().enumerate() {
            let head = self.region_states()[g].level_group as usize == g;
            if !head || (g != shown && !self.group_shows(g)) {
                continue;
            }
            changed |= if dipped {
                slosh.hold(velocity)
            } else if slosh.is_quiet(velocity) {
                false
            } else {
                let (up, volume) = (self.region_up[g], self.group_volume_ml(g));
                let omega =
                    slosh.omega(orientation, up, volume, || self.group_frequency(g, gravity));
                if omega.min_element() <= 0.0 {
                    slosh.hold(velocity)
                } else {
                    slosh.advance(velocity, omega, gravity, dt)
                }
            };
        }
        for r in 0..n {
            let group = self.region_states()[r].level_group as usize;
            let source = if group == shown || self.group_shows(group) {
                group
            } else {
                shown
            };
            if source != r {
                let before = slots[r].normal();
                let swing = slots[source].clone();
                slots[r] = swing;
                changed |= slots[r].normal() != before;
            }
        }
        self.slosh = slots[shown].clone();
        self.group_slosh = slots;
        changed
    }

    /// Whether a region of the level group of `g` (its first region) shows a surface.
    fn group_shows(&self, g: usize) -> bool {
        (self.region_states().iter()).any(|s| s.has_surface && s.level_group as usize == g)
    }

    /// The region the container shows its surface in: the mouth's when it has one, else the
    /// first with a surface (the mouth when none has).
    pub(crate) fn shown_region(&self) -> usize {
        let (states, mouth) = (self.region_states(), self.mouth_region());
        if states[mouth].has_surface {
            return mouth;
        }
        states.iter().position(|s| s.has_surface).unwrap_or(mouth)
    }

    /// Whether every group's swing is at rest with nothing to drive it.
    pub(crate) fn groups_settled(&self) -> bool {
        !self.swing_handed_on && self.group_slosh.iter().all(Slosh::settled)
    }

    /// After a settle: a level group whose regions swung apart (groups merged, 3.3-3.5)
    /// takes their swing weighted by the liquid each region held before the step's flows
    /// (`swing_weight_ml`), so that the merged surface carries the momentum of the pools it
    /// joins and an empty region that follows another group weighs nothing; when only one
    /// swing holds liquid, exactly that one. A split needs nothing: each part keeps the copy
    /// it had. Takes effect from the next step's pose.
    pub(crate) fn hand_on_swing(&mut self) {
        if self.group_slosh.is_empty() {
            return;
        }
        let n = self.regions.len();
        for g in 0..n {
            let states = self.region_states();
            if states[g].level_group as usize != g {
                continue;
            }
            let members = || (g..n).filter(move |&k| states[k].level_group as usize == g);
            let first = self.group_slosh[g].swing_state();
            if members().all(|k| self.group_slosh[k].swing_state() == first) {
                continue;
            }
            let weighed = || members().filter(|&k| self.swing_weight_ml[k] > 0.0);
            let (tilt, rate) = match weighed().next().map(|k| self.group_slosh[k].swing_state()) {
                None => first,
                Some(one) if weighed().all(|k| self.group_slosh[k].swing_state() == one) => one,
                Some(_) => {
                    let (mut weight, mut tilt, mut rate) = (0.0, DVec2::ZERO, DVec2::ZERO);
                    for k in weighed() {
                        let (w, (t, r)) =
                            (self.swing_weight_ml[k], self.group_slosh[k].swing_state());
                        weight += w;
                        tilt += w * t;
                        rate += w * r;
                    }
                    (tilt / weight, rate / weight)
                }
            };
            for k in g..n {
                if self.region_states()[k].level_group as usize == g {
                    self.group_slosh[k].hand_on(tilt, rate);
                }
            }
            self.swing_handed_on = true;
        }
    }
}
