//! The liquid of a container's convex regions (section 4): each region's volume and level,
//! the level groups and surfaces the regions form, and settling them: flow between regions
//! (3.2.1), level unification (3.3-3.5) with air inflow (3.14-3.16), V_m of the mouth's level
//! group (3.2.2) and the surfaces (3.6-3.13). Owns those numbers and the rules that move liquid
//! between regions. Must not touch the container's pose or its total volume (the ledger's
//! number, which the container keeps and passes in): it reads both through a
//! [`RegionFrame`]. `transfer` adds and takes liquid by region and group; `surfaces` finds
//! which regions show a surface.

mod surfaces;
mod transfer;

use crate::composition::{Composition, SpeciesMl};
use crate::geometry::RegionTree;
use crate::monotone_root;
use crate::pose::Pose;
use crate::region_frame::RegionFrame;
use crate::region_state::RegionState;
use crate::units::ML_PER_M3;
use glam::DVec3;

/// Levels within this of a connection face's lowest or highest vertex count as at it (m):
/// the closed comparisons of 3.1-3.16 are made with it, so that a level left exactly at
/// low_ab or high_ab by a flow does not flicker between states from rounding.
const LEVEL_EPS_M: f64 = 1e-9;
/// Volumes below this (mL) count as empty, and flows below it are not made.
const EMPTY_ML: f64 = 1e-12;
/// A region holding less than this fraction of its capacity shows no surface.
const SLIVER: f64 = 1e-9;
/// Bound on the flow-and-unify passes per settle (each pass moves liquid one face further).
const MAX_PASSES: usize = 64;

/// Per region, from the pose: world heights and the outflow point of its parent face (for
/// the mouth region, of the mouth), and its level.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct RegionDerived {
    pub bottom_y: f64,
    pub top_y: f64,
    pub outflow_world: DVec3,
    /// World height of its liquid surface (its bottom when empty).
    pub level_y: f64,
    /// What it keeps when the mouth's level group pours down to F (its share of V_m).
    pub keep_ml: f64,
    /// For a level group's first region: whether liquid crossed into or out of the group in
    /// this flow pass (a group's volumes are stale until the next unification).
    pub flowed: bool,
}

/// Each region's liquid, its level group and its surface.
#[derive(Clone, Debug)]
pub(crate) struct RegionLiquid {
    /// Liquid per region (mL).
    volume_ml: Vec<f64>,
    /// What each region's liquid is made of: mixed by volume as liquid enters it, mixed over
    /// a level group when the group unifies (it is one body of liquid), unchanged as liquid
    /// leaves it.
    composition: Vec<Composition>,
    derived: Vec<RegionDerived>,
    /// Per connection: heights of its face's lowest and highest vertex (low_ab, high_ab)
    /// along the parent region's liquid up, and along the child's (the same unless the two
    /// are in level groups that swing apart, docs/model.md "Sloshing").
    connection_range: Vec<(f64, f64)>,
    child_connection_range: Vec<(f64, f64)>,
    states: Vec<RegionState>,
    /// Union-find over regions (level groups), and for surfaces.
    groups: Vec<u32>,
    surface_groups: Vec<u32>,
    /// The volume the regions were last settled at for this pose (concave containers), and
    /// whether the mouth was dipped then.
    settled_at: Option<(f64, bool)>,
    /// Whether the mouth is under a host's surface this step: the mouth then pours nothing,
    /// so the mouth group's liquid runs on into regions below it (`flow_between_regions`).
    mouth_dipped: bool,
    /// Whether the surfaces of full regions are hidden because a host's liquid covers the
    /// whole container (`cover_by_host`).
    covered_by_host: bool,
}

impl RegionLiquid {
    /// `volume_ml` of initial liquid, filling the regions from the lowest up (upright), as it
    /// would settle; what is beyond their capacity goes to the mouth region.
    pub(crate) fn new(
        regions: &RegionTree,
        volume_ml: f64,
        composition: Composition,
    ) -> RegionLiquid {
        let n = regions.len();
        let root = regions.root() as usize;
        let mut region_ml = vec![0.0; n];
        let mut order: Vec<usize> = (0..n).collect();
        let lows: Vec<f64> = regions
            .regions()
            .iter()
            .map(|r| r.cavity.height_range(DVec3::Y).0)
            .collect();
        order.sort_by(|&a, &b| lows[a].total_cmp(&lows[b]).then(a.cmp(&b)));
        let mut left = volume_ml;
        for &r in &order {
            let take = left.min(regions.regions()[r].cavity.volume() * ML_PER_M3);
            region_ml[r] = take;
            left -= take;
        }
        region_ml[root] += left.max(0.0);
        RegionLiquid {
            volume_ml: region_ml,
            composition: vec![composition; n],
            derived: vec![RegionDerived::default(); n],
            connection_range: vec![(0.0, 0.0); regions.connections().len()],
            child_connection_range: vec![(0.0, 0.0); regions.connections().len()],
            states: vec![
                RegionState {
                    volume_ml: 0.0,
                    capacity_ml: 0.0,
                    surface_y: None,
                    has_surface: false,
                    level_group: 0,
                    surface_group: None,
                    outflow_point: DVec3::ZERO,
                };
                n
            ],
            groups: vec![0; n],
            surface_groups: vec![0; n],
            settled_at: None,
            mouth_dipped: false,
            covered_by_host: false,
        }
    }

    fn is_concave(&self) -> bool {
        self.volume_ml.len() > 1
    }

    pub(crate) fn states(&self) -> &[RegionState] {
        &self.states
    }

    /// Region `r`'s heights and level at the current pose.
    pub(crate) fn derived(&self, r: usize) -> &RegionDerived {
        &self.derived[r]
    }

    /// Whether the regions were settled at `volume_ml` for the current pose.
    pub(crate) fn is_settled_at(&self, volume_ml: f64) -> bool {
        self.settled_at == Some((volume_ml, self.mouth_dipped))
    }

    /// Whether the mouth is under a host's surface (set by dipping each step).
    pub(crate) fn set_mouth_dipped(&mut self, dipped: bool) {
        self.mouth_dipped = dipped;
    }

    /// The region whose surface the container reports: the mouth region's when it has one,
    /// else the first region with a surface.
    pub(crate) fn surface_region(&self, mouth: usize) -> Option<usize> {
        if self.states[mouth].has_surface {
            return Some(mouth);
        }
        self.states.iter().position(|s| s.has_surface)
    }

    /// A convex container's one region holds what the container holds.
    pub(crate) fn set_single_volume(&mut self, volume_ml: f64) {
        self.volume_ml[0] = volume_ml;
    }

    /// A convex container's one region shows what the container shows.
    pub(crate) fn set_single_state(&mut self, state: RegionState) {
        self.states[0] = state;
    }

    /// The regions' heights (each along its own liquid up, `up_local[r]`), outflow points
    /// (the mouth region's is `mouth_outflow`, local, found by the container) and the
    /// connection faces' low_ab and high_ab, seen from each side, at a new pose; what was
    /// settled is stale.
    pub(crate) fn derive_pose(
        &mut self,
        regions: &RegionTree,
        up_local: &[DVec3],
        pose: &Pose,
        mouth_outflow: DVec3,
    ) {
        let y0 = pose.position.y;
        let mouth = regions.root() as usize;
        for (r, region) in regions.regions().iter().enumerate() {
            let (lo, hi) = region.cavity.height_range(up_local[r]);
            let d = &mut self.derived[r];
            d.bottom_y = y0 + lo;
            d.top_y = y0 + hi;
            let outflow = if r == mouth {
                mouth_outflow
            } else {
                region.cavity.outflow_point(up_local[r])
            };
            d.outflow_world = pose.to_world(outflow);
        }
        for c in 0..self.connection_range.len() {
            let connection = &regions.connections()[c];
            let (parent_up, child_up) = (
                up_local[connection.parent as usize],
                up_local[connection.child as usize],
            );
            let (lo, hi) = regions.connection_range(c, parent_up);
            self.connection_range[c] = (y0 + lo, y0 + hi);
            self.child_connection_range[c] = if child_up == parent_up {
                self.connection_range[c]
            } else {
                let (lo, hi) = regions.connection_range(c, child_up);
                (y0 + lo, y0 + hi)
            };
        }
        self.settled_at = None;
    }

    /// What the mouth's level group, with `displaced_ml` more from a dipped container, holds
    /// beyond its capacity (mL).
    pub(crate) fn over_capacity_ml(&self, frame: &RegionFrame, displaced_ml: f64) -> f64 {
        let g = self.groups[frame.mouth];
        let (volume, capacity) = (0..self.volume_ml.len())
            .filter(|&k| !self.is_concave() || self.groups[k] == g)
            .fold((displaced_ml, 0.0), |(v, c), k| {
                (v + self.volume_ml[k], c + frame.capacity_ml(k))
            });
        (volume - capacity).max(0.0)
    }

    /// Whether regions `a` and `b` share one level group.
    pub(crate) fn same_group(&self, a: usize, b: usize) -> bool {
        self.groups[a] == self.groups[b]
    }

    /// Surface height over region `r` (its level group's), `None` when it holds no liquid.
    pub(crate) fn surface_y_of_region(&self, r: usize) -> Option<f64> {
        (self.volume_ml[r] > EMPTY_ML).then_some(self.derived[r].level_y)
    }

    /// Liquid (mL) in region `r`'s level group.
    pub(crate) fn group_volume_ml(&self, r: usize) -> f64 {
        let g = self.groups[r];
        (0..self.volume_ml.len())
            .filter(|&k| self.groups[k] == g)
            .map(|k| self.volume_ml[k])
            .sum()
    }

    /// Volume (mL) of region `r`'s level group below `world_y`.
    pub(crate) fn group_volume_below(&self, frame: &RegionFrame, r: usize, world_y: f64) -> f64 {
        let g = self.groups[r];
        (0..self.volume_ml.len())
            .filter(|&k| self.groups[k] == g)
            .map(|k| frame.volume_below(k, world_y))
            .sum()
    }

    /// World height range of region `r`'s level group.
    pub(crate) fn group_height_range(&self, r: usize) -> (f64, f64) {
        let g = self.groups[r];
        (0..self.volume_ml.len())
            .filter(|&k| self.groups[k] == g)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), k| {
                let d = &self.derived[k];
                (lo.min(d.bottom_y), hi.max(d.top_y))
            })
    }

    /// Flow between regions (3.2.1) and level unification (3.3-3.5, with air inflow
    /// 3.14-3.16), repeated until no liquid moves; then V_m of the mouth's level group and the
    /// surfaces (3.6-3.13). `volume_ml` is the container's liquid, which the regions' add up
    /// to exactly afterwards. Returns V_m (mL). Allocates nothing: every buffer is sized at
    /// build.
    pub(crate) fn settle(&mut self, frame: &RegionFrame, volume_ml: f64) -> f64 {
        let mut converged = false;
        for _ in 0..MAX_PASSES {
            self.region_levels(frame);
            self.join_groups(frame);
            self.unify_levels(frame);
            if !self.flow_between_regions(frame) {
                converged = true;
                break;
            }
        }
        if !converged {
            self.region_levels(frame);
            self.join_groups(frame);
            self.unify_levels(frame);
        }
        // Keep Σ V_i = V exactly: the rounding of the redistribution goes to the mouth region.
        let sum: f64 = self.volume_ml.iter().sum();
        let root = frame.mouth;
        self.volume_ml[root] = (self.volume_ml[root] + volume_ml - sum).max(0.0);
        // V_m (3.2.2, 2.18): the mouth's level group, computed as a whole, holds what lies
        // below F, except that a region keeps what lies below the highest connection
        // outflow point on its way to the mouth (as the level falls to F, the group splits
        // there); regions of other groups keep all they hold.
        let f_y = frame.outflow_y;
        let g0 = self.groups[root];
        let mut max_volume = 0.0;
        for k in 0..self.volume_ml.len() {
            let keep = if self.groups[k] == g0 {
                let mut cut = f_y;
                let mut at = k;
                while let Some(c) = frame.regions.regions()[at].parent_connection {
                    cut = cut.max(self.connection_range[c as usize].0);
                    at = frame.regions.connections()[c as usize].parent as usize;
                }
                frame.volume_below(k, cut).min(self.volume_ml[k])
            } else {
                self.volume_ml[k]
            };
            self.derived[k].keep_ml = keep;
            max_volume += keep;
        }
        self.update_states(frame);
        self.settled_at = converged.then_some((volume_ml, self.mouth_dipped));
        max_volume
    }

    fn region_levels(&mut self, frame: &RegionFrame) {
        for r in 0..self.volume_ml.len() {
            let v = self.volume_ml[r];
            self.derived[r].level_y = if v <= EMPTY_ML {
                self.derived[r].bottom_y
            } else {
                frame.level(r, v)
            };
        }
    }

    /// Whether connection `c`'s two regions share one level: its face submerged on both
    /// sides (3.1-3.2; this covers 3.3-3.4, whose upper bounds a region's volume saturating at
    /// its capacity enforces), or with gas-tight walls both levels within [low_ab, high_ab]
    /// (3.14-3.15). Closed comparisons, widened by `LEVEL_EPS_M`.
    fn joined(&self, frame: &RegionFrame, c: usize) -> bool {
        let connection = &frame.regions.connections()[c];
        let a = self.derived[connection.parent as usize].level_y;
        let b = self.derived[connection.child as usize].level_y;
        // Each side's level against the face as seen along that side's liquid up.
        let at_least = |s: f64, (low, _): (f64, f64)| s >= low - LEVEL_EPS_M;
        let within = |s: f64, range: (f64, f64)| at_least(s, range) && s <= range.1 + LEVEL_EPS_M;
        let (parent_range, child_range) =
            (self.connection_range[c], self.child_connection_range[c]);
        if frame.gas_tight {
            within(a, parent_range) && within(b, child_range)
        } else {
            at_least(a, parent_range) && at_least(b, child_range)
        }
    }

    fn find(groups: &mut [u32], mut r: usize) -> usize {
        while groups[r] as usize != r {
            let up = groups[groups[r] as usize];
            groups[r] = up;
            r = up as usize;
        }
        r
    }

    /// Union-find over the joined connections; each region's group is then the smallest
    /// region index in it.
    fn join_groups(&mut self, frame: &RegionFrame) {
        let n = self.volume_ml.len();
        for r in 0..n {
            self.groups[r] = r as u32;
        }
        for c in 0..self.connection_range.len() {
            if self.joined(frame, c) {
                let connection = &frame.regions.connections()[c];
                let a = Self::find(&mut self.groups, connection.parent as usize);
                let b = Self::find(&mut self.groups, connection.child as usize);
                let (low, high) = (a.min(b), a.max(b));
                self.groups[high] = low as u32;
            }
        }
        for r in 0..n {
            let g = Self::find(&mut self.groups, r);
            self.groups[r] = g as u32;
        }
    }

    /// Level unification (3.5) over each group of joined regions at once: the one height H
    /// with Σ v_i(H) = Σ V_i, a monotone root (`monotone_root::increasing_root`), then V_i = v_i(H),
    /// the widest section at H taking the remainder (the root's residual, which moves a level
    /// least there: given to a sliver at its lowest vertex, 1e-10 mL put it a nanometre off its
    /// volume's level), so that the total is conserved exactly. Every region holding liquid
    /// shows H, even below its exact bottom (a table may hold liquid there); an empty one its
    /// bottom.
    fn unify_levels(&mut self, frame: &RegionFrame) {
        let n = self.volume_ml.len();
        for g in 0..n {
            if self.groups[g] as usize != g {
                continue;
            }
            let (mut count, mut last, mut total) = (0, g, 0.0);
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for k in g..n {
                if self.groups[k] as usize == g {
                    count += 1;
                    last = k;
                    total += self.volume_ml[k];
                    lo = lo.min(self.derived[k].bottom_y);
                    hi = hi.max(self.derived[k].top_y);
                }
            }
            if count < 2 {
                continue;
            }
            self.mix_group(g as u32);
            let h = if total <= EMPTY_ML {
                lo
            } else {
                monotone_root::increasing_root(
                    |y| {
                        (g..n)
                            .filter(|&k| self.groups[k] as usize == g)
                            .map(|k| frame.volume_below(k, y))
                            .sum::<f64>()
                            - total
                    },
                    lo,
                    hi,
                )
            };
            // The widest section at H (none: H at the group's top or bottom, the last region).
            let mut widest = (last, 0.0);
            for k in (g..n).filter(|&k| self.groups[k] as usize == g) {
                let area = frame.section_area(k, h);
                if area > widest.1 {
                    widest = (k, area);
                }
            }
            let mut assigned = 0.0;
            for k in (g..n).filter(|&k| self.groups[k] as usize == g && k != widest.0) {
                self.volume_ml[k] = frame.volume_below(k, h);
                assigned += self.volume_ml[k];
            }
            self.volume_ml[widest.0] = (total - assigned).max(0.0);
            for k in (g..n).filter(|&k| self.groups[k] as usize == g) {
                let d = &mut self.derived[k];
                d.level_y = if self.volume_ml[k] > EMPTY_ML {
                    h
                } else {
                    h.max(d.bottom_y)
                }
            }
        }
    }

    /// Flow between regions (3.2.1): liquid of a region above a connection face's outflow
    /// point low_ab, whose neighbour is not joined to it, runs into the neighbour by volume
    /// alone, until the region is down to low_ab or the neighbour up to it (then they join);
    /// not while the mouth is lower than low_ab (the mouth takes it, as particles) unless the
    /// mouth is dipped under a host's surface (it pours nothing then), and with
    /// gas-tight walls only while air can get in (the receiving side of the face not covered to
    /// high_ab, 3.16). Returns whether anything moved.
    fn flow_between_regions(&mut self, frame: &RegionFrame) -> bool {
        let mut moved = false;
        let f_y = frame.outflow_y;
        let root_group = self.groups[frame.mouth];
        for d in &mut self.derived {
            d.flowed = false;
        }
        for c in 0..self.connection_range.len() {
            let connection = &frame.regions.connections()[c];
            let (p, ch) = (connection.parent as usize, connection.child as usize);
            let (gp, gc) = (self.groups[p] as usize, self.groups[ch] as usize);
            if gp == gc || self.derived[gp].flowed || self.derived[gc].flowed {
                continue;
            }
            let (parent_range, child_range) =
                (self.connection_range[c], self.child_connection_range[c]);
            for (from, to, (low, _), (to_low, high)) in [
                (p, ch, parent_range, child_range),
                (ch, p, child_range, parent_range),
            ] {
                let (s_from, s_to) = (self.derived[from].level_y, self.derived[to].level_y);
                if s_from <= low + LEVEL_EPS_M || self.volume_ml[from] <= EMPTY_ML {
                    continue;
                }
                if frame.gas_tight && s_to >= high - LEVEL_EPS_M {
                    continue;
                }
                if !self.mouth_dipped && self.groups[from] == root_group && f_y < low - LEVEL_EPS_M
                {
                    continue;
                }
                // Whole level groups, not single regions: a group shares one level, so what
                // lies above `low` is the group's and it drains in one pass (taking a region's
                // share only, the next unification refills the region and the flow creeps).
                // Gas-tight, with the neighbour's level within [low_ab, high_ab): it fills to
                // high_ab at most, the region drains to the neighbour's level at most.
                // Sides that swing apart (docs/model.md "Sloshing") see the face at different
                // heights: the neighbour's level is carried over by its height above the face.
                let (drain_to, fill_to) = if s_to < to_low {
                    (low, to_low)
                } else if to_low == low {
                    (s_to.max(low), high)
                } else {
                    (low + (s_to - to_low).max(0.0), high)
                };
                let spare =
                    self.group_volume_ml(from) - self.group_volume_below(frame, from, drain_to);
                let room = self.group_volume_below(frame, to, fill_to) - self.group_volume_ml(to);
                let amount = spare.min(room);
                if amount > EMPTY_ML {
                    self.move_between_groups(frame, from, drain_to, to, fill_to, amount);
                    self.derived[gp].flowed = true;
                    self.derived[gc].flowed = true;
                    moved = true;
                    break;
                }
            }
        }
        moved
    }

    /// Moves `amount` mL from the level group of `from` (taken from its regions' liquid above
    /// `drain_to`) into the group of `to` (given to its regions' room below `fill_to`), so that
    /// every region stays within [0, its capacity]; `amount` is at most both totals.
    fn move_between_groups(
        &mut self,
        frame: &RegionFrame,
        from: usize,
        drain_to: f64,
        to: usize,
        fill_to: f64,
        amount: f64,
    ) {
        let (g_from, g_to) = (self.groups[from], self.groups[to]);
        let mut amounts = SpeciesMl::default();
        let mut left = amount;
        for k in 0..self.volume_ml.len() {
            if self.groups[k] == g_from && left > 0.0 {
                let spare = (self.volume_ml[k] - frame.volume_below(k, drain_to)).max(0.0);
                let take = spare.min(left).min(self.volume_ml[k]);
                self.volume_ml[k] -= take;
                amounts.add(&self.composition[k], take);
                left -= take;
            }
        }
        // The flow carries what it took from the group it left.
        let flowing = amounts.composition_or(self.composition[from]);
        let taken = amount - left;
        let mut left = taken;
        for k in 0..self.volume_ml.len() {
            if self.groups[k] == g_to && left > 0.0 {
                let room = (frame.volume_below(k, fill_to) - self.volume_ml[k]).max(0.0);
                let give = room.min(left);
                self.add(k, give, &flowing);
                left -= give;
            }
        }
        // Rounding between the two sums: the rest goes back where it came from.
        self.add(from, left, &flowing);
    }

    /// The host's group (of region `r`) at the level dipping solved: V_k = v_k(y) for the
    /// group's other regions, region `r` holds the rest (it holds the dipped container).
    pub(crate) fn apply_host_level(&mut self, frame: &RegionFrame, r: usize, y: f64) {
        let g = self.groups[r];
        self.mix_group(g);
        let total = self.group_volume_ml(r);
        let mut assigned = 0.0;
        for k in 0..self.volume_ml.len() {
            if k != r && self.groups[k] == g {
                let v = frame.volume_below(k, y).min(total - assigned).max(0.0);
                self.volume_ml[k] = v;
                assigned += v;
                self.derived[k].level_y = y.max(self.derived[k].bottom_y);
            }
        }
        self.volume_ml[r] = (total - assigned).max(0.0);
        self.derived[r].level_y = y;
        self.update_states(frame);
    }
}
