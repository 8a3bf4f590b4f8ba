//! The particles' next events in order: an indexed binary min-heap of (step, particle index),
//! so that a step takes the particles due in it without looking at the others, and a
//! particle's event can be moved earlier or later in place. Indices follow the particle store:
//! when the store moves its last particle into a freed slot, the queue does too. Owns the
//! order only; what is due when is `scheduling`'s business. Grows to the particle count and
//! is reused (no allocation once grown).

/// A particle not in the queue.
const OUT: u32 = u32::MAX;

#[derive(Clone, Debug, Default)]
pub(crate) struct DueQueue {
    /// Particle indices, a binary heap on (`step`, index).
    heap: Vec<u32>,
    /// Each particle's due step (meaningful while it is in the heap).
    step: Vec<u64>,
    /// Each particle's place in `heap`, or `OUT`.
    place: Vec<u32>,
}

impl DueQueue {
    /// Makes room for the particle appended to the store, not yet due.
    pub(crate) fn push_particle(&mut self) {
        self.step.push(0);
        self.place.push(OUT);
    }

    /// Particle `i` is next due in `step`.
    pub(crate) fn set(&mut self, i: usize, step: u64) {
        self.step[i] = step;
        match self.place[i] {
            OUT => {
                self.place[i] = self.heap.len() as u32;
                self.heap.push(i as u32);
                self.sift_up(self.heap.len() - 1);
            }
            at => {
                let at = self.sift_up(at as usize);
                self.sift_down(at);
            }
        }
    }

    /// Particle `i`'s due step, if it is in the queue.
    pub(crate) fn due(&self, i: usize) -> Option<u64> {
        (self.place[i] != OUT).then(|| self.step[i])
    }

    /// Takes out the particle due first if it is due by `step`.
    pub(crate) fn pop_due(&mut self, step: u64) -> Option<usize> {
        let &first = self.heap.first()?;
        if self.step[first as usize] > step {
            return None;
        }
        self.take(first as usize);
        Some(first as usize)
    }

    /// Takes particle `i` out of the queue (it stays in the store).
    pub(crate) fn take(&mut self, i: usize) {
        let at = self.place[i];
        if at == OUT {
            return;
        }
        let last = self.heap.pop().expect("a placed particle is in the heap");
        self.place[i] = OUT;
        if last as usize != i {
            self.heap[at as usize] = last;
            self.place[last as usize] = at;
            let at = self.sift_up(at as usize);
            self.sift_down(at);
        }
    }

    /// The store moved its last particle into `i` (which was taken out first).
    pub(crate) fn swap_remove(&mut self, i: usize) {
        self.take(i);
        let last = self.step.len() - 1;
        if i != last {
            self.step[i] = self.step[last];
            self.place[i] = self.place[last];
            if self.place[i] != OUT {
                self.heap[self.place[i] as usize] = i as u32;
            }
        }
        self.step.pop();
        self.place.pop();
    }

    fn before(&self, a: u32, b: u32) -> bool {
        (self.step[a as usize], a) < (self.step[b as usize], b)
    }

    fn swap(&mut self, x: usize, y: usize) {
        self.heap.swap(x, y);
        self.place[self.heap[x] as usize] = x as u32;
        self.place[self.heap[y] as usize] = y as u32;
    }

    fn sift_up(&mut self, mut at: usize) -> usize {
        while at > 0 {
            let parent = (at - 1) / 2;
            if !self.before(self.heap[at], self.heap[parent]) {
                break;
            }
            self.swap(at, parent);
            at = parent;
        }
        at
    }

    fn sift_down(&mut self, mut at: usize) {
        loop {
            let (left, right) = (2 * at + 1, 2 * at + 2);
            let mut first = at;
            if left < self.heap.len() && self.before(self.heap[left], self.heap[first]) {
                first = left;
            }
            if right < self.heap.len() && self.before(self.heap[right], self.heap[first]) {
                first = right;
            }
            if first == at {
                return;
            }
            self.swap(at, first);
            at = first;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pops_in_step_order_through_moves_and_removals() {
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
                    let step = round + next(50);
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
            while let Some(i) = queue.pop_due(round) {
                let step = model[i].take().expect("popped a particle not in the queue");
                assert!(step <= round);
            }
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
