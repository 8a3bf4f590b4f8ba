//! The particles' next events in order of step: a wheel of buckets, one per coming step for the
//! next `WHEEL` steps, and a bucket of those due later, sorted into the wheel a half turn at a
//! time. A step takes its bucket without looking at any other particle; a particle's event
//! moves in O(1). A bucket is a chain of chunks of particle indices, filled at its first chunk
//! and emptied by moving that chunk's last entry into the gap, so that a step reads its
//! particles straight through (no chasing from particle to particle) and a particle's record
//! says where it stands. The chunks come from one pool, kept at least as large as any filling
//! can need (a part-filled chunk per bucket, the rest full) as particles are added, so nothing
//! grows but with the particles. Indices follow the store: when it moves its last particle
//! into a freed slot, the queue does too. Owns the order only; what is due when is
//! `scheduling`'s business.

/// Steps the wheel holds ahead (a power of two); a particle due later waits in the far bucket.
const WHEEL: u64 = 4096;
const HALF: u64 = WHEEL / 2;
/// No particle, chunk or bucket.
const NONE: u32 = u32::MAX;
/// The bucket of particles due beyond the wheel, after the wheel's buckets.
const FAR: usize = WHEEL as usize;
const BUCKETS: usize = FAR + 1;
/// Particle indices per chunk: a chunk fills one 64-byte cache line.
const CHUNK: usize = 14;

/// Up to `CHUNK` particles of a bucket, and the bucket's next chunk.
#[derive(Clone, Copy, Debug)]
struct Chunk {
    particles: [u32; CHUNK],
    len: u32,
    next: u32,
}

const EMPTY: Chunk = Chunk {
    particles: [NONE; CHUNK],
    len: 0,
    next: NONE,
};

/// A particle's place in the queue.
#[derive(Clone, Copy, Debug)]
struct Queued {
    /// Its due step (meaningful while it is queued).
    step: u64,
    /// Its bucket, or `NONE` when it is not queued, and where in it.
    bucket: u32,
    chunk: u32,
    slot: u32,
    /// The step (plus one) in which it was last taken into a step's particles to test (0:
    /// never): kept here, beside what a step reads of it anyway.
    tested_in: u64,
}

const UNQUEUED: Queued = Queued {
    step: 0,
    bucket: NONE,
    chunk: NONE,
    slot: NONE,
    tested_in: 0,
};

#[derive(Clone, Debug)]
pub(crate) struct DueQueue {
    /// `heads[s % WHEEL]`: the first chunk of the bucket of step s, for s in
    /// `turn .. turn + WHEEL`; `heads[FAR]`: of those due later.
    heads: Vec<u32>,
    /// The first step of the wheel's current half turn (a multiple of `HALF`).
    turn: u64,
    /// Each particle's place.
    queued: Vec<Queued>,
    chunks: Vec<Chunk>,
    /// The first unused chunk; unused chunks are chained through `next`.
    free: u32,
}

impl Default for DueQueue {
    fn default() -> DueQueue {
        let mut queue = DueQueue {
            heads: vec![NONE; BUCKETS],
            turn: 0,
            queued: Vec::new(),
            chunks: Vec::new(),
            free: NONE,
        };
        queue.reserve_chunks();
        queue
    }
}

impl DueQueue {
    /// Makes room for the particle appended to the store, not yet due.
    pub(crate) fn push_particle(&mut self) {
        self.queued.push(UNQUEUED);
        self.reserve_chunks();
    }

    /// Grows the pool to what the particles can fill: every bucket's first chunk part-filled,
    /// all others full.
    fn reserve_chunks(&mut self) {
        let need = self.queued.len().div_ceil(CHUNK) + BUCKETS;
        while self.chunks.len() < need {
            let chunk = self.chunks.len() as u32;
            self.chunks.push(Chunk {
                next: self.free,
                ..EMPTY
            });
            self.free = chunk;
        }
    }

    /// The bucket a particle due in `step` belongs in.
    fn bucket_of(&self, step: u64) -> usize {
        if step < self.turn + WHEEL {
            (step % WHEEL) as usize
        } else {
            FAR
        }
    }

    /// Puts particle `i` (not queued) into `bucket`.
    fn insert(&mut self, i: usize, bucket: usize) {
        let mut head = self.heads[bucket];
        if head == NONE || self.chunks[head as usize].len as usize == CHUNK {
            // The pool holds enough: `reserve_chunks`.
            let chunk = self.free;
            self.free = self.chunks[chunk as usize].next;
            self.chunks[chunk as usize] = Chunk {
                next: head,
                ..EMPTY
            };
            self.heads[bucket] = chunk;
            head = chunk;
        }
        let chunk = &mut self.chunks[head as usize];
        let slot = chunk.len;
        chunk.particles[slot as usize] = i as u32;
        chunk.len += 1;
        let queued = &mut self.queued[i];
        (queued.bucket, queued.chunk, queued.slot) = (bucket as u32, head, slot);
    }

    fn release(&mut self, chunk: u32) {
        self.chunks[chunk as usize].next = self.free;
        self.free = chunk;
    }

    /// Takes particle `i` out of the queue (it stays in the store).
    pub(crate) fn take(&mut self, i: usize) {
        let Queued {
            bucket,
            chunk,
            slot,
            ..
        } = self.queued[i];
        if bucket == NONE {
            return;
        }
        // The bucket's last entry fills the gap.
        let head = self.heads[bucket as usize];
        let first = &mut self.chunks[head as usize];
        first.len -= 1;
        let moved = first.particles[first.len as usize];
        let emptied = first.len == 0;
        let next = first.next;
        self.chunks[chunk as usize].particles[slot as usize] = moved;
        let place = &mut self.queued[moved as usize];
        (place.chunk, place.slot) = (chunk, slot);
        if emptied {
            self.heads[bucket as usize] = next;
            self.release(head);
        }
        self.queued[i].bucket = NONE;
    }

    /// Particle `i` is next due in `step` (not before the wheel's current half turn).
    pub(crate) fn set(&mut self, i: usize, step: u64) {
        let step = step.max(self.turn);
        let bucket = self.bucket_of(step);
        if self.queued[i].bucket as usize != bucket {
            self.take(i);
            self.insert(i, bucket);
        }
        self.queued[i].step = step;
    }

    /// Particle `i` is taken into step `step`'s particles to test.
    pub(crate) fn mark_tested(&mut self, i: usize, step: u64) {
        self.queued[i].tested_in = step + 1;
    }

    /// Whether particle `i` was taken into step `step`'s particles to test.
    pub(crate) fn is_tested(&self, i: usize, step: u64) -> bool {
        self.queued[i].tested_in == step + 1
    }

    /// Particle `i`'s due step, if it is queued.
    pub(crate) fn due(&self, i: usize) -> Option<u64> {
        let queued = &self.queued[i];
        (queued.bucket != NONE).then_some(queued.step)
    }

    /// Takes out every particle due in `step`, marks it tested in `step` and appends it to
    /// `into`; returns how many. Steps come one after another: each call's step is the one
    /// after the last call's.
    pub(crate) fn take_due(&mut self, step: u64, into: &mut Vec<u32>) -> u64 {
        self.advance_to(step);
        let first = into.len();
        let bucket = (step % WHEEL) as usize;
        let mut chunk = self.heads[bucket];
        self.heads[bucket] = NONE;
        // Listed first, each record read as it is: the reads are independent, so in a large
        // queue the misses of scattered records overlap, and the marking below finds them in
        // cache instead of waiting on each in turn.
        let mut bits = 0;
        while chunk != NONE {
            let Chunk {
                particles,
                len,
                next,
            } = self.chunks[chunk as usize];
            for &i in &particles[..len as usize] {
                bits ^= self.queued[i as usize].step;
                into.push(i);
            }
            self.release(chunk);
            chunk = next;
        }
        std::hint::black_box(bits);
        for &i in &into[first..] {
            let queued = &mut self.queued[i as usize];
            (queued.bucket, queued.tested_in) = (NONE, step + 1);
        }
        (into.len() - first) as u64
    }

    /// Turns the wheel on to the half turn holding `step`, sorting in what became near.
    fn advance_to(&mut self, step: u64) {
        let turn = step - step % HALF;
        if turn <= self.turn {
            return;
        }
        self.turn = turn;
        let mut chunk = self.heads[FAR];
        self.heads[FAR] = NONE;
        while chunk != NONE {
            let Chunk {
                particles,
                len,
                next,
            } = self.chunks[chunk as usize];
            // Released first, so that sorting its particles in needs no more chunks.
            self.release(chunk);
            for &i in &particles[..len as usize] {
                let bucket = self.bucket_of(self.queued[i as usize].step);
                self.insert(i as usize, bucket);
            }
            chunk = next;
        }
    }

    /// The store moved its last particle into `i` (which leaves the queue).
    pub(crate) fn swap_remove(&mut self, i: usize) {
        self.take(i);
        let last = self.queued.len() - 1;
        if i != last {
            let moved = self.queued[last];
            if moved.bucket != NONE {
                self.chunks[moved.chunk as usize].particles[moved.slot as usize] = i as u32;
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
            let mut taken = Vec::new();
            queue.take_due(round, &mut taken);
            for i in taken {
                let step = model[i as usize]
                    .take()
                    .expect("took a particle not in the queue");
                assert_eq!(step, round);
                assert!(queue.is_tested(i as usize, round));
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
