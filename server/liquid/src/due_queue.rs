//! The particles' next events in order of step: a wheel of buckets, one per coming step for the
//! next `WHEEL` steps, and a list of those due later, sorted into the wheel a half turn at a
//! time. A step takes its bucket without looking at any other particle; a particle's event
//! moves in O(1). Buckets are doubly linked lists through one record per particle beside the
//! particle store (its step, list and neighbours together, so that queueing a particle touches
//! one record and its neighbours'), so nothing grows but with the particles. Indices follow the
//! store: when it moves its last particle into a freed slot, the queue does too. Owns the order
//! only; what is due when is `scheduling`'s business.

/// Steps the wheel holds ahead (a power of two); a particle due later waits in the far list.
const WHEEL: u64 = 4096;
const HALF: u64 = WHEEL / 2;
/// No particle: the end of a list.
const NONE: u32 = u32::MAX;
/// The list of particles due beyond the wheel, after the wheel's buckets.
const FAR: usize = WHEEL as usize;

/// A particle's place in the queue.
#[derive(Clone, Copy, Debug)]
struct Queued {
    /// Its due step (meaningful while it is queued).
    step: u64,
    /// Its list, or `NONE` when it is not queued.
    list: u32,
    /// Its neighbours in its list.
    prev: u32,
    next: u32,
}

const UNQUEUED: Queued = Queued {
    step: 0,
    list: NONE,
    prev: NONE,
    next: NONE,
};

#[derive(Clone, Debug)]
pub(crate) struct DueQueue {
    /// `heads[s % WHEEL]`: the first particle due in step s, for s in `turn .. turn + WHEEL`;
    /// `heads[FAR]`: the first due later.
    heads: Vec<u32>,
    /// The first step of the wheel's current half turn (a multiple of `HALF`).
    turn: u64,
    /// Each particle's place.
    queued: Vec<Queued>,
}

impl Default for DueQueue {
    fn default() -> DueQueue {
        DueQueue {
            heads: vec![NONE; FAR + 1],
            turn: 0,
            queued: Vec::new(),
        }
    }
}

impl DueQueue {
    /// Makes room for the particle appended to the store, not yet due.
    pub(crate) fn push_particle(&mut self) {
        self.queued.push(UNQUEUED);
    }

    /// The list a particle due in `step` belongs in.
    fn list_of(&self, step: u64) -> usize {
        if step < self.turn + WHEEL {
            (step % WHEEL) as usize
        } else {
            FAR
        }
    }

    fn link(&mut self, i: usize, list: usize) {
        let head = self.heads[list];
        if head != NONE {
            self.queued[head as usize].prev = i as u32;
        }
        self.heads[list] = i as u32;
        let queued = &mut self.queued[i];
        (queued.list, queued.prev, queued.next) = (list as u32, NONE, head);
    }

    /// Around a particle of `list` between `prev` and `next`: `prev`'s next (or the list's
    /// head) becomes `after`, and `next`'s prev becomes `before`.
    fn point(&mut self, list: u32, prev: u32, next: u32, after: u32, before: u32) {
        if prev == NONE {
            self.heads[list as usize] = after;
        } else {
            self.queued[prev as usize].next = after;
        }
        if next != NONE {
            self.queued[next as usize].prev = before;
        }
    }

    /// Takes particle `i` out of the queue (it stays in the store).
    pub(crate) fn take(&mut self, i: usize) {
        let Queued {
            list, prev, next, ..
        } = self.queued[i];
        if list == NONE {
            return;
        }
        self.point(list, prev, next, next, prev);
        self.queued[i].list = NONE;
    }

    /// Particle `i` is next due in `step` (not before the wheel's current half turn).
    pub(crate) fn set(&mut self, i: usize, step: u64) {
        let step = step.max(self.turn);
        let list = self.list_of(step);
        if self.queued[i].list as usize != list {
            self.take(i);
            self.link(i, list);
        }
        self.queued[i].step = step;
    }

    /// Particle `i`'s due step, if it is queued.
    pub(crate) fn due(&self, i: usize) -> Option<u64> {
        let queued = &self.queued[i];
        (queued.list != NONE).then_some(queued.step)
    }

    /// Takes out every particle due in `step` and hands each to `visit`. Steps come one after
    /// another: each call's step is the one after the last call's.
    pub(crate) fn take_due(&mut self, step: u64, mut visit: impl FnMut(usize)) {
        self.advance_to(step);
        let bucket = (step % WHEEL) as usize;
        let mut i = self.heads[bucket];
        self.heads[bucket] = NONE;
        while i != NONE {
            let queued = &mut self.queued[i as usize];
            let next = queued.next;
            queued.list = NONE;
            visit(i as usize);
            i = next;
        }
    }

    /// Turns the wheel on to the half turn holding `step`, sorting in what became near.
    fn advance_to(&mut self, step: u64) {
        let turn = step - step % HALF;
        if turn <= self.turn {
            return;
        }
        self.turn = turn;
        let mut i = self.heads[FAR];
        while i != NONE {
            let Queued { step, next, .. } = self.queued[i as usize];
            let list = self.list_of(step);
            if list != FAR {
                self.take(i as usize);
                self.link(i as usize, list);
            }
            i = next;
        }
    }

    /// The store moved its last particle into `i` (which leaves the queue).
    pub(crate) fn swap_remove(&mut self, i: usize) {
        self.take(i);
        let last = self.queued.len() - 1;
        if i != last {
            let moved = self.queued[last];
            if moved.list != NONE {
                let to = i as u32;
                self.point(moved.list, moved.prev, moved.next, to, to);
            }
            self.queued[i] = moved;
        }
        self.queued.pop();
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
