//! Where particles will be: each particle's coming path, as the box it stays in until its
//! filing ends (its next event comes no later), filed once: under the square column of space
//! that holds the low corner of the box's ground-plane (x, z) extent, in the list of boxes
//! that span as many columns each way as it does (one or two), so that a container that moves
//! finds the particles whose paths cross its columns without looking at the others. A query
//! reads its columns' lists and, one column lower each way, the lists of boxes that reach over
//! into them. One whose box is wider (too fast, or bent sideways by a tilted gravity) is
//! "wide", a candidate for every query. Columns wrap into a fixed table of buckets (two columns
//! that share one only add candidates); each list is doubly linked through one record per
//! particle that also holds its box, so that filing or unfiling a particle touches its record
//! and its neighbours' (filed about when it was, so mostly in cache), and the structure grows
//! with the particles only (no allocation per step). A filed box may be narrowed to what is left of the path
//! (`narrow`), so that a particle that has passed a container stops being its candidate.
//! Indices follow the particle store, as in `due_queue`. Owns the filing only; how long a box
//! holds is `scheduling`'s business. Grows to the particle count and is reused.

use glam::DVec3;

/// Columns per side of the square the column table wraps around (a power of two).
const SIDE: usize = 64;
const BUCKETS: usize = SIDE * SIDE;
/// Lists per bucket, by the box's span: bit 0 set when it spans two columns along x, bit 1
/// along z.
const SPANS: usize = 4;
const SPANS_X: usize = 1;
const SPANS_Z: usize = 2;
/// The list of the wide, after the buckets' lists.
const WIDE: usize = BUCKETS * SPANS;
const NONE: u32 = u32::MAX;

/// A particle's filing: its list (`NONE` for nowhere), its neighbours there, until when its
/// box holds and the box (min, max), together so that filing one touches one record.
#[derive(Clone, Copy, Debug)]
struct Filed {
    list: u32,
    prev: u32,
    next: u32,
    until: f64,
    lo: DVec3,
    hi: DVec3,
}

const NOWHERE: Filed = Filed {
    list: NONE,
    prev: NONE,
    next: NONE,
    until: f64::INFINITY,
    lo: DVec3::ZERO,
    hi: DVec3::ZERO,
};

#[derive(Clone, Debug)]
pub(crate) struct Tracks {
    /// Columns per metre: the reciprocal of their side.
    per_metre: f64,
    /// The first particle of each list: `SPANS` lists for each of the `BUCKETS` buckets of
    /// columns, then the wide.
    heads: Vec<u32>,
    /// Each particle's filing.
    filed: Vec<Filed>,
    /// The last query that read each list, so that a list two columns of a query share is
    /// read once (a particle is filed in one list, so it is then visited once).
    list_seen: Vec<u64>,
    query: u64,
}

impl Tracks {
    pub(crate) fn new(column: f64) -> Tracks {
        Tracks {
            per_metre: 1.0 / column,
            heads: vec![NONE; WIDE + 1],
            filed: Vec::new(),
            list_seen: vec![0; WIDE],
            query: 0,
        }
    }

    /// Makes room for the particle appended to the store, filed nowhere yet.
    pub(crate) fn push_particle(&mut self) {
        self.filed.push(NOWHERE);
    }

    fn columns(&self, lo: DVec3, hi: DVec3) -> (i64, i64, i64, i64) {
        // `floor` without a call into libm: the cast truncates towards zero.
        let at = |v: f64| {
            let columns = v * self.per_metre;
            let whole = columns as i64;
            whole - i64::from((whole as f64) > columns)
        };
        (at(lo.x), at(lo.z), at(hi.x), at(hi.z))
    }

    /// Columns wrap around a square of `SIDE` × `SIDE`: near columns never share a bucket.
    fn bucket(x: i64, z: i64) -> usize {
        (x as usize & (SIDE - 1)) | ((z as usize & (SIDE - 1)) * SIDE)
    }

    /// Files particle `i` with the box `lo..hi`, which its path keeps to until world time
    /// `until`, in place of where it was filed; a box over more than 2 × 2 columns makes it
    /// wide.
    pub(crate) fn file(&mut self, i: usize, (lo, hi): (DVec3, DVec3), until: f64) {
        let (x0, z0, x1, z1) = self.columns(lo, hi);
        let list = if x1 - x0 > 1 || z1 - z0 > 1 {
            WIDE
        } else {
            let spans = if x1 > x0 { SPANS_X } else { 0 } | if z1 > z0 { SPANS_Z } else { 0 };
            Self::bucket(x0, z0) * SPANS + spans
        };
        self.put(i, list, lo, hi, until);
    }

    /// Files particle `i` as wide: a candidate for every query.
    pub(crate) fn file_wide(&mut self, i: usize) {
        self.put(i, WIDE, DVec3::ZERO, DVec3::ZERO, f64::INFINITY);
    }

    fn put(&mut self, i: usize, list: usize, lo: DVec3, hi: DVec3, until: f64) {
        if self.filed[i].list as usize != list {
            self.unfile(i);
            let head = self.heads[list];
            if head != NONE {
                self.filed[head as usize].prev = i as u32;
            }
            self.heads[list] = i as u32;
            self.filed[i].list = list as u32;
            self.filed[i].next = head;
        }
        let filed = &mut self.filed[i];
        (filed.until, filed.lo, filed.hi) = (until, lo, hi);
    }

    /// Reads particle `i`'s filing (where it is listed, until when) and its neighbours' in its
    /// list, which unfiling it rewrites, and returns their bits mixed, for the caller to keep
    /// (`Flight::preload_touched`).
    pub(crate) fn read_lines(&self, i: usize) -> u64 {
        let filed = &self.filed[i];
        let neighbour = |j: u32| self.filed.get(j as usize).map_or(0, |f| f.prev);
        u64::from(filed.list ^ neighbour(filed.prev) ^ neighbour(filed.next))
            ^ filed.until.to_bits()
    }

    /// Until when particle `i`'s filed box holds (infinite when filed wide or for ever).
    pub(crate) fn filed_until(&self, i: usize) -> f64 {
        self.filed[i].until
    }

    /// Particle `i`'s path keeps to `lo..hi` for the rest of its filing too: its box becomes
    /// the part of it within that (its column stays).
    pub(crate) fn narrow(&mut self, i: usize, lo: DVec3, hi: DVec3) {
        let filed = &mut self.filed[i];
        filed.lo = filed.lo.max(lo);
        filed.hi = filed.hi.min(hi);
    }

    /// Particle `i` is filed nowhere.
    pub(crate) fn unfile(&mut self, i: usize) {
        let Filed {
            list, prev, next, ..
        } = self.filed[i];
        if list == NONE {
            return;
        }
        self.point(list, prev, next, next, prev);
        // Its box is left as it was: read only while filed, and rewritten when filed again.
        let filed = &mut self.filed[i];
        (filed.list, filed.prev, filed.next, filed.until) = (NONE, NONE, NONE, f64::INFINITY);
    }

    /// Around a particle of `list` between `prev` and `next`: `prev`'s next (or the list's
    /// head) becomes `after`, and `next`'s prev becomes `before`.
    fn point(&mut self, list: u32, prev: u32, next: u32, after: u32, before: u32) {
        if prev == NONE {
            self.heads[list as usize] = after;
        } else {
            self.filed[prev as usize].next = after;
        }
        if next != NONE {
            self.filed[next as usize].prev = before;
        }
    }

    /// The store moved its last particle into `i`.
    pub(crate) fn swap_remove(&mut self, i: usize) {
        self.unfile(i);
        let last = self.filed.len() - 1;
        if i != last {
            let moved = self.filed[last];
            if moved.list != NONE {
                let to = i as u32;
                self.point(moved.list, moved.prev, moved.next, to, to);
            }
            self.filed[i] = moved;
        }
        self.filed.pop();
    }

    /// Calls `visit` once for each particle whose filed box meets the box `lo..hi`, and for
    /// each wide particle.
    pub(crate) fn for_each_near(&mut self, lo: DVec3, hi: DVec3, mut visit: impl FnMut(usize)) {
        self.query += 1;
        let (x0, z0, x1, z1) = self.columns(lo, hi);
        let filed = &self.filed;
        let mut visit_list = |head: u32| {
            let mut i = head;
            while i != NONE {
                let f = &filed[i as usize];
                if !(hi.cmplt(f.lo).any() || lo.cmpgt(f.hi).any()) {
                    visit(i as usize);
                }
                i = f.next;
            }
        };
        // A box over more columns than there are buckets reads every list once.
        if (x1 - x0 + 2).saturating_mul(z1 - z0 + 2) >= BUCKETS as i64 {
            for &head in &self.heads[..WIDE] {
                visit_list(head);
            }
        } else {
            // From the column left of and below the query's on, whose boxes may reach over.
            for z in z0 - 1..=z1 {
                for x in x0 - 1..=x1 {
                    let bucket = Self::bucket(x, z);
                    for spans in 0..SPANS {
                        let list = bucket * SPANS + spans;
                        let reaches =
                            (x >= x0 || spans & SPANS_X != 0) && (z >= z0 || spans & SPANS_Z != 0);
                        if reaches && self.list_seen[list] != self.query {
                            self.list_seen[list] = self.query;
                            visit_list(self.heads[list]);
                        }
                    }
                }
            }
        }
        let mut i = self.heads[WIDE];
        while i != NONE {
            visit(i as usize);
            i = self.filed[i as usize].next;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn near(tracks: &mut Tracks, lo: DVec3, hi: DVec3) -> Vec<usize> {
        let mut found = Vec::new();
        tracks.for_each_near(lo, hi, |i| found.push(i));
        found.sort();
        found
    }

    #[test]
    fn finds_every_particle_whose_box_meets_the_query_through_moves() {
        let mut tracks = Tracks::new(0.1);
        let mut boxes: Vec<(DVec3, DVec3)> = Vec::new();
        let mut seed = 3u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for round in 0..3_000 {
            let lo = DVec3::new(next() * 4.0 - 2.0, 0.0, next() * 4.0 - 2.0);
            let size = if round % 50 == 0 { 0.5 } else { next() * 0.1 };
            let hi = lo + DVec3::new(size, next(), size * next());
            if next() < 0.6 || boxes.is_empty() {
                tracks.push_particle();
                boxes.push((lo, hi));
                tracks.file(boxes.len() - 1, (lo, hi), f64::INFINITY);
            } else if next() < 0.5 {
                let i = (next() * boxes.len() as f64) as usize;
                boxes[i] = (lo, hi);
                tracks.file(i, (lo, hi), f64::INFINITY);
            } else {
                let i = (next() * boxes.len() as f64) as usize;
                tracks.swap_remove(i);
                boxes.swap_remove(i);
            }
            let q_lo = DVec3::new(next() * 4.0 - 2.0, 0.0, next() * 4.0 - 2.0);
            let mut q_hi = q_lo + DVec3::splat(next() * 0.3);
            if round % 10 == 0 {
                // Longer than the column table wraps: its columns share buckets.
                q_hi.x += 8.0;
            }
            let found = near(&mut tracks, q_lo, q_hi);
            assert!(
                found.windows(2).all(|w| w[0] != w[1]),
                "round {round}: a particle visited twice"
            );
            for (i, (lo, hi)) in boxes.iter().enumerate() {
                let meets = !(q_hi.cmplt(*lo).any() || q_lo.cmpgt(*hi).any());
                let wide = (hi.x - lo.x).max(hi.z - lo.z) > 0.2;
                assert!(
                    found.contains(&i) == meets || wide,
                    "round {round}: particle {i} {} its box meets the query",
                    if meets {
                        "missed though"
                    } else {
                        "found though not"
                    }
                );
            }
        }
    }
}
