//! The particles' next events in order of step: a wheel of buckets, one per coming step for the
//! next `WHEEL` steps, and a list of those due later, sorted into the wheel a half turn at a
//! time. A step takes its bucket without looking at any other particle; a particle's event
//! moves in O(1). Indices follow the particle store: when the store moves its last particle
//! into a freed slot, the queue does too. Owns the order only; what is due when is
//! `scheduling`'s business. Buckets keep their capacity (no allocation once grown).

/// Steps the wheel holds ahead (a power of two); a particle due later waits in `far`.
const WHEEL: u64 = 4096;
const HALF: u64 = WHEEL / 2;
/// A particle not in the queue.
const OUT: u32 = u32::MAX;

#[derive(Clone, Debug)]
pub(crate) struct DueQueue {
    /// `buckets[s % WHEEL]`: the particles due in step s, for s in `turn .. turn + WHEEL`.
    buckets: Vec<Vec<u32>>,
    /// Particles due in `turn + WHEEL` or later.
    far: Vec<u32>,
    /// The first step of the wheel's current half turn (a multiple of `HALF`).
    turn: u64,
    /// Each particle's due step (meaningful while it is in the queue).
    step: Vec<u64>,
    /// Each particle's place in its bucket or in `far`, or `OUT`.
    place: Vec<u32>,
}

impl Default for DueQueue {
    fn default() -> DueQueue {
        DueQueue {
            buckets: vec![Vec::new(); WHEEL as usize],
            far: Vec::new(),
            turn: 0,
            step: Vec::new(),
            place: Vec::new(),
        }
    }
}

impl DueQueue {
    /// Makes room for the particle appended to the store, not yet due.
    pub(crate) fn push_particle(&mut self) {
        self.step.push(0);
        self.place.push(OUT);
    }

    /// The list a particle due in `step` belongs in.
    fn list(&mut self, step: u64) -> &mut Vec<u32> {
        if step < self.turn + WHEEL {
            &mut self.buckets[(step % WHEEL) as usize]
        } else {
            &mut self.far
        }
    }

    /// Particle `i` is next due in `step` (not before the wheel's current step).
    pub(crate) fn set(&mut self, i: usize, step: u64) {
        self.take(i);
        let step = step.max(self.turn);
        self.step[i] = step;
        let list = self.list(step);
        list.push(i as u32);
        self.place[i] = (list.len() - 1) as u32;
    }

    /// Particle `i`'s due step, if it is in the queue.
    pub(crate) fn due(&self, i: usize) -> Option<u64> {
        (self.place[i] != OUT).then(|| self.step[i])
    }

    /// Takes out every particle due in `step` and hands each to `visit`. Steps come one after
    /// another: each call's step is the one after the last call's.
    pub(crate) fn take_due(&mut self, step: u64, mut visit: impl FnMut(usize)) {
        self.advance_to(step);
        let bucket = (step % WHEEL) as usize;
        let mut due = std::mem::take(&mut self.buckets[bucket]);
        for &i in &due {
            self.place[i as usize] = OUT;
            visit(i as usize);
        }
        due.clear();
        self.buckets[bucket] = due;
    }

    /// Turns the wheel on to the half turn holding `step`, sorting in what became near.
    fn advance_to(&mut self, step: u64) {
        let turn = step - step % HALF;
        if turn <= self.turn {
            return;
        }
        self.turn = turn;
        let mut k = 0;
        while k < self.far.len() {
            let i = self.far[k] as usize;
            if self.step[i] < self.turn + WHEEL {
                self.far.swap_remove(k);
                if let Some(&moved) = self.far.get(k) {
                    self.place[moved as usize] = k as u32;
                }
                let list = &mut self.buckets[(self.step[i] % WHEEL) as usize];
                list.push(i as u32);
                self.place[i] = (list.len() - 1) as u32;
            } else {
                k += 1;
            }
        }
    }

    /// Takes particle `i` out of the queue (it stays in the store).
    pub(crate) fn take(&mut self, i: usize) {
        let at = self.place[i];
        if at == OUT {
            return;
        }
        self.place[i] = OUT;
        let list = self.list(self.step[i]);
        list.swap_remove(at as usize);
        if let Some(&moved) = list.get(at as usize) {
            self.place[moved as usize] = at;
        }
    }

    /// The store moved its last particle into `i` (which leaves the queue).
    pub(crate) fn swap_remove(&mut self, i: usize) {
        self.take(i);
        let last = self.step.len() - 1;
        if i != last {
            self.step[i] = self.step[last];
            self.place[i] = self.place[last];
            if self.place[i] != OUT {
                let at = self.place[i] as usize;
                self.list(self.step[i])[at] = i as u32;
            }
        }
        self.step.pop();
        self.place.pop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn takes_each_particle_in_its_step_through_moves_and_removals() {
        let mut queue = DueQueue::default();
        // A reference: due step per particle, None when out of the queue.
        let mut model: Vec<Option<u64>> = Vec::new();
        let mut seed = 7u64;
        let mut next = |n: u64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) % n
        };
        for round in 0..20_000u64 {
            match next(4) {
                0 | 1 => {
                    queue.push_particle();
                    model.push(None);
                    let i = model.len() - 1;
                    let step = round + next(if round % 7 == 0 { 20_000 } else { 50 });
                    queue.set(i, step);
                    model[i] = Some(step);
                }
                2 if !model.is_empty() => {
                    let i = next(model.len() as u64) as usize;
                    let step = round + next(50);
                    queue.set(i, step);
                    model[i] = Some(step);
                }
                3 if !model.is_empty() => {
                    let i = next(model.len() as u64) as usize;
                    queue.swap_remove(i);
                    model.swap_remove(i);
                }
                _ => {}
            }
            queue.take_due(round, |i| {
                let step = model[i].take().expect("took a particle not in the queue");
                assert_eq!(step, round);
            });
            for (i, due) in model.iter().enumerate() {
                assert_eq!(queue.due(i), *due);
                assert!(
                    due.is_none_or(|s| s > round),
                    "particle {i} due {due:?} left behind"
                );
            }
        }
    }
}
