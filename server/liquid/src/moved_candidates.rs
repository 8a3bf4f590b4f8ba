//! Each moving container's skin: its swept box grown by a margin, kept from step to step while
//! the container's swept box stays inside it (a Verlet list's skin), so that the particles
//! filed near a moving container are looked at once when the skin is renewed, not every step.
//! While a skin holds, every particle's next event comes no later than the step its path can
//! enter the skin (`scheduling` makes it so when the skin is renewed, and whenever it
//! schedules a particle), so the skin stands in for every pose the container takes inside it.
//!
//! The margin follows the container's speed: a skin lasts about `SKIN_STEPS` steps of the
//! motion that made it. A wider skin is renewed less often but makes more particles due (all
//! those whose paths are inside it, each step).
//!
//! Owns the skins only: boxes by container index, nothing of particles, paths or containers'
//! shapes. A skin is dropped when its container rests. Sized once for the scene's containers.

use glam::DVec3;

/// Steps of its current motion a container takes to cross its skin's margin.
const SKIN_STEPS: f64 = 32.0;
/// The margin's floor, a fraction of the container's enclosing radius: a container turning
/// about its centre hardly moves its box, and rounding alone must not renew its skin.
const MIN_MARGIN_PER_RADIUS: f64 = 1.0 / 256.0;
/// The margin's ceiling, a fraction of the container's enclosing radius: a skin much wider
/// than its container makes more particles due than renewing it costs.
const MAX_MARGIN_PER_RADIUS: f64 = 0.5;

/// What a moving container's skin does in a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Skin {
    /// The swept box is inside the skin: the particles' events already allow for it.
    Kept,
    /// A new skin, this box: the particles filed near it must be looked at.
    Renewed((DVec3, DVec3)),
}

#[derive(Clone, Debug, Default)]
pub(crate) struct Skins {
    /// Each container's skin, if it has one.
    boxes: Vec<Option<(DVec3, DVec3)>>,
    /// The containers with a skin, in the order they got it.
    active: Vec<u32>,
}

impl Skins {
    /// Makes room for `containers` containers, none with a skin.
    pub(crate) fn size_for(&mut self, containers: usize) {
        if self.boxes.len() < containers {
            self.boxes.resize(containers, None);
            self.active.reserve(containers);
        }
    }

    /// Container `c` moved in this step, sweeping `swept` (the broad phase's box: its
    /// enclosing sphere's box at its poses before and after the step, `radius` the sphere's):
    /// keeps its skin while the box is inside it, or grows a new one around the box.
    pub(crate) fn follow(&mut self, c: usize, swept: (DVec3, DVec3), radius: f64) -> Skin {
        let (lo, hi) = swept;
        if let Some((skin_lo, skin_hi)) = self.boxes[c] {
            if lo.cmpge(skin_lo).all() && hi.cmple(skin_hi).all() {
                return Skin::Kept;
            }
        } else {
            self.active.push(c as u32);
        }
        // The box is the sphere's box stretched by the step's shift of its centre.
        let shift = ((hi - lo) - DVec3::splat(2.0 * radius))
            .max_element()
            .max(0.0);
        let margin = (SKIN_STEPS * shift).clamp(
            MIN_MARGIN_PER_RADIUS * radius,
            MAX_MARGIN_PER_RADIUS * radius,
        );
        let skin = (lo - DVec3::splat(margin), hi + DVec3::splat(margin));
        self.boxes[c] = Some(skin);
        Skin::Renewed(skin)
    }

    /// Container `c` did not move in this step: it keeps no skin.
    pub(crate) fn rest(&mut self, c: usize) {
        if self.boxes[c].take().is_some() {
            let place = self.active.iter().position(|&a| a as usize == c);
            if let Some(place) = place {
                self.active.remove(place);
            }
        }
    }

    /// Drops every skin: the next move of each container grows a new one.
    pub(crate) fn clear(&mut self) {
        for c in self.active.drain(..) {
            self.boxes[c as usize] = None;
        }
    }

    /// Whether container `c` has a skin (then the skin, not its pose, bounds the particles'
    /// events).
    pub(crate) fn has_skin(&self, c: usize) -> bool {
        self.boxes.get(c).is_some_and(Option::is_some)
    }

    /// Whether any container has a skin.
    pub(crate) fn any(&self) -> bool {
        !self.active.is_empty()
    }

    /// Whether `p` is inside a skin grown by `margin`.
    pub(crate) fn hold(&self, p: DVec3, margin: f64) -> bool {
        self.each().any(|(_, (lo, hi))| {
            (p + DVec3::splat(margin)).cmpge(lo).all() && (p - DVec3::splat(margin)).cmple(hi).all()
        })
    }

    /// The skins, by container.
    pub(crate) fn each(&self) -> impl Iterator<Item = (usize, (DVec3, DVec3))> + '_ {
        self.active.iter().filter_map(|&c| {
            let c = c as usize;
            self.boxes[c].map(|skin| (c, skin))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(centre: f64, half: f64) -> (DVec3, DVec3) {
        (DVec3::splat(centre - half), DVec3::splat(centre + half))
    }

    #[test]
    fn a_skin_is_kept_while_the_box_stays_inside_and_renewed_when_it_leaves() {
        let mut skins = Skins::default();
        skins.size_for(2);
        let radius = 0.1;
        // A box moving 0.1 mm a step: a margin of 32 steps of it.
        let Skin::Renewed(skin) = skins.follow(1, cube(0.0, radius + 1e-4), radius) else {
            panic!("a first move grows a skin");
        };
        let margin = skin.1.x - (radius + 1e-4);
        assert!((margin - SKIN_STEPS * 2e-4).abs() < 1e-12, "{margin}");
        assert!(skins.any() && skins.has_skin(1) && !skins.has_skin(0));
        let mut kept = 0;
        let mut at = 0.0;
        loop {
            at += 2e-4;
            match skins.follow(1, cube(at, radius + 1e-4), radius) {
                Skin::Kept => kept += 1,
                Skin::Renewed(new) => {
                    assert!(new.0.cmple(DVec3::splat(at - radius)).all());
                    break;
                }
            }
        }
        assert!((25..=32).contains(&kept), "kept {kept} steps");
        assert_eq!(skins.each().map(|(c, _)| c).collect::<Vec<_>>(), vec![1]);
        let inside = DVec3::splat(at);
        assert!(skins.hold(inside, 0.0));
        assert!(!skins.hold(inside + DVec3::X, 0.1) && skins.hold(inside + DVec3::X, 1.0));
        skins.rest(1);
        assert!(!skins.has_skin(1));
        assert!(!skins.any() && skins.each().next().is_none());
    }

    #[test]
    fn the_margin_stays_within_its_floor_and_ceiling() {
        let mut skins = Skins::default();
        skins.size_for(1);
        let radius = 0.1;
        let Skin::Renewed(still) = skins.follow(0, cube(0.0, radius), radius) else {
            panic!("a first move grows a skin");
        };
        assert!((still.1.x - radius - MIN_MARGIN_PER_RADIUS * radius).abs() < 1e-15);
        skins.rest(0);
        let Skin::Renewed(jump) = skins.follow(0, cube(0.0, radius + 0.5), radius) else {
            panic!("a first move grows a skin");
        };
        assert!((jump.1.x - radius - 0.5 - MAX_MARGIN_PER_RADIUS * radius).abs() < 1e-15);
    }
}
