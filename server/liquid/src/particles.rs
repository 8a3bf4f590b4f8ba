//! Falling liquid as particles (section 1.1): each particle is an exact parabola given by its
//! emission (p0, v0, t0), stored as a structure of arrays. Owns the store only: who emits,
//! captures or removes particles is the world's business.

use glam::DVec3;

/// Marks a particle that came from a source, not out of a container.
pub const NO_ORIGIN: u32 = u32::MAX;

#[derive(Clone, Debug, Default)]
pub struct Particles {
    pub id: Vec<u64>,
    pub p0: Vec<DVec3>,
    pub v0: Vec<DVec3>,
    pub t0: Vec<f64>,
    /// The container it was poured out of (`NO_ORIGIN` for a source): that mouth may not
    /// recapture it at once (section 2.2.5).
    pub origin: Vec<u32>,
    /// What it is made of: an entry of the world's table of compositions in flight
    /// (`mix_table`), so that a particle carries its species in four bytes.
    pub mix: Vec<u32>,
}

impl Particles {
    pub fn with_capacity(capacity: usize) -> Particles {
        Particles {
            id: Vec::with_capacity(capacity),
            p0: Vec::with_capacity(capacity),
            v0: Vec::with_capacity(capacity),
            t0: Vec::with_capacity(capacity),
            origin: Vec::with_capacity(capacity),
            mix: Vec::with_capacity(capacity),
        }
    }

    pub fn len(&self) -> usize {
        self.id.len()
    }

    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    pub fn push(&mut self, id: u64, p0: DVec3, v0: DVec3, t0: f64, origin: u32, mix: u32) {
        self.id.push(id);
        self.p0.push(p0);
        self.v0.push(v0);
        self.t0.push(t0);
        self.origin.push(origin);
        self.mix.push(mix);
    }

    /// Removes particle `i` in O(1); the last particle takes its place.
    pub fn swap_remove(&mut self, i: usize) {
        self.id.swap_remove(i);
        self.p0.swap_remove(i);
        self.v0.swap_remove(i);
        self.t0.swap_remove(i);
        self.origin.swap_remove(i);
        self.mix.swap_remove(i);
    }

    pub fn clear(&mut self) {
        self.id.clear();
        self.p0.clear();
        self.v0.clear();
        self.t0.clear();
        self.origin.clear();
        self.mix.clear();
    }

    /// Reads particle `i`'s entry in each array and returns their bits mixed, for the caller
    /// to keep: a loop of these over many particles brings in their cache lines together
    /// (`Flight::preload_touched`). A 24-byte entry may straddle two lines: its first and last
    /// words are read.
    pub(crate) fn read_lines(&self, i: usize) -> u64 {
        let (p0, v0) = (self.p0[i], self.v0[i]);
        self.id[i]
            ^ p0.x.to_bits()
            ^ p0.z.to_bits()
            ^ v0.x.to_bits()
            ^ v0.z.to_bits()
            ^ self.t0[i].to_bits()
            ^ u64::from(self.origin[i])
            ^ u64::from(self.mix[i])
    }

    /// Eq. 2.1 in closed form: with constant g, Verlet integration is this parabola exactly.
    pub fn position_at(&self, i: usize, t: f64, gravity: DVec3) -> DVec3 {
        let age = t - self.t0[i];
        self.p0[i] + self.v0[i] * age + 0.5 * gravity * age * age
    }

    pub fn velocity_at(&self, i: usize, t: f64, gravity: DVec3) -> DVec3 {
        self.v0[i] + gravity * (t - self.t0[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_matches_verlet_eq_2_1() {
        let g = DVec3::new(0.0, -9.81, 0.0);
        let mut store = Particles::default();
        store.push(
            0,
            DVec3::new(0.1, 1.0, 0.0),
            DVec3::new(0.5, 0.2, -0.1),
            0.0,
            NO_ORIGIN,
            0,
        );
        let dt = 1e-3;
        let mut before = store.position_at(0, -dt, g);
        let mut now = store.position_at(0, 0.0, g);
        for k in 1..=1000 {
            let next = 2.0 * now - before + g * dt * dt;
            before = now;
            now = next;
            let exact = store.position_at(0, k as f64 * dt, g);
            assert!((now - exact).length() < 1e-9, "step {k}: {now} vs {exact}");
        }
    }
}
