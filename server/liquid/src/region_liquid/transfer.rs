//! Liquid into and out of a container's regions, with what it is made of: added to a region,
//! taken from a region's level group or poured from the mouth's, and a level group mixed into
//! one liquid when its regions join. Moves volumes between the regions and the outside only;
//! where the liquid then stands is the settling's (`RegionLiquid::settle`).

use super::*;

impl RegionLiquid {
    /// Adds `ml` of liquid of `composition` to region `r`.
    pub(crate) fn add(&mut self, r: usize, ml: f64, composition: &Composition) {
        if self.composition[r] != *composition {
            self.composition[r] = self.composition[r].mixed(self.volume_ml[r], composition, ml);
        }
        self.volume_ml[r] += ml;
    }

    /// What region `r`'s liquid is made of.
    pub(crate) fn composition(&self, r: usize) -> &Composition {
        &self.composition[r]
    }

    /// Region `r`'s liquid by species (mL).
    pub(crate) fn contents(&self, r: usize) -> SpeciesMl {
        SpeciesMl::of(&self.composition[r], self.volume_ml[r])
    }

    /// Makes the level group of `g` (its first region) one liquid: each region takes the
    /// group's composition by volume. Each species' total is unchanged.
    pub(super) fn mix_group(&mut self, g: u32) {
        let first = &self.composition[g as usize];
        let uniform =
            (0..self.volume_ml.len()).all(|k| self.groups[k] != g || self.composition[k] == *first);
        if uniform {
            return;
        }
        let mut amounts = SpeciesMl::default();
        for k in (0..self.volume_ml.len()).filter(|&k| self.groups[k] == g) {
            amounts.add(&self.composition[k], self.volume_ml[k]);
        }
        let mixed = amounts.composition_or(*first);
        for k in (0..self.volume_ml.len()).filter(|&k| self.groups[k] == g) {
            self.composition[k] = mixed;
        }
    }

    /// Takes `ml` (at most what the regions hold) out of region `r`'s level group: from `r`
    /// first, then its group's other regions in order (they share one level, which the next
    /// settle finds again). Returns what it took, by species.
    pub(crate) fn take_from_group(&mut self, r: usize, ml: f64) -> SpeciesMl {
        let group = self.groups[r];
        let mut taken = SpeciesMl::default();
        let mut left = ml;
        let take = left.min(self.volume_ml[r]);
        self.volume_ml[r] -= take;
        taken.add(&self.composition[r], take);
        left -= take;
        for k in 0..self.volume_ml.len() {
            if left <= 0.0 {
                break;
            }
            if k != r && self.groups[k] == group {
                let take = left.min(self.volume_ml[k]);
                self.volume_ml[k] -= take;
                taken.add(&self.composition[k], take);
                left -= take;
            }
        }
        if left > 0.0 {
            // The group held less than asked (rounding): take it from any region.
            for (v, composition) in self.volume_ml.iter_mut().zip(&self.composition) {
                let take = left.min(*v);
                *v -= take;
                taken.add(composition, take);
                left -= take;
            }
        }
        taken
    }

    /// Takes up to `ml` of poured liquid (eq. 2.19) from each region of the mouth's level
    /// group, what it holds above what it keeps (its share of V_m), in region order, adding
    /// it by species to `taken`. Returns what is left to take.
    pub(crate) fn take_poured(&mut self, mouth: usize, ml: f64, taken: &mut SpeciesMl) -> f64 {
        let g0 = self.groups[mouth];
        let mut left = ml;
        for k in 0..self.volume_ml.len() {
            if left <= 0.0 {
                break;
            }
            if self.groups[k] == g0 {
                let surplus = (self.volume_ml[k] - self.derived[k].keep_ml).max(0.0);
                let take = left.min(surplus);
                self.volume_ml[k] -= take;
                taken.add(&self.composition[k], take);
                left -= take;
            }
        }
        left
    }
}
