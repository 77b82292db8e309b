//! Verlet pair list built from a cell list, with a skin, and the contact history stored in a
//! flat array parallel to the pair list.
//!
//! - The list holds every pair (i < j) closer than 2 R_max + skin, sorted by (i, j). It is
//!   rebuilt only when some grain has moved more than skin/2 since the last build, so no pair
//!   outside it can touch in between.
//! - On a rebuild the history of each pair that is in both lists is carried over by merging
//!   the two sorted lists; new pairs start at zero.
//! - A grain's pairs as i are contiguous (`seg_start`). The grains are cut into blocks of
//!   consecutive indices (`blocks`) such that every pair whose i lies in block b has its j in
//!   block b or b + 1. Pair forces are then accumulated with Newton's third law straight into
//!   the per-grain force arrays, each odd block after its two even neighbours (`pairs`):
//!   even blocks write disjoint grain ranges, as do odd blocks, and every grain receives its
//!   terms in a fixed order (those of its even block before those of its odd block), so
//!   results do not depend on the number of threads. The cut depends only on the pair list.
//!
//! All buffers are kept between builds (no allocation once they have grown).

use super::team::{self, Disjoint, Team};
use super::vec3::{sub, V3};

#[derive(Debug, Clone, Default)]
pub struct Neighbor {
    pub skin: f64,
    cutoff: f64,
    /// Positions at the last build.
    pub x_ref: Vec<V3>,
    pub pairs: Vec<[u32; 2]>,
    /// Tangential displacement history of each pair (zero when not touching).
    pub hist: Vec<V3>,
    /// A copy of `pairs` for the force loop, whose grain indices are below the grain count of
    /// the last build (checked there; the force loop relies on it).
    pub(super) checked: Vec<[u32; 2]>,
    /// Per pair: whether its history may be non-zero (set when it touches, cleared when its
    /// history is zeroed), so the force loop reads a history only for such pairs.
    pub(super) live: Vec<bool>,
    /// The inner list (a second, thinner Verlet level inside this one): per block b, the
    /// indices (relative to the block's first pair) of its pairs closer than
    /// R_i + R_j + `skin_in`, or with a live history, at the last inner build; stored from
    /// `seg_start[blocks[b]]` on, `inner_len[b]` of them. No pair outside it can touch
    /// before some grain has moved `skin_in`/2 from `x_in`.
    pub(super) inner: Vec<u32>,
    pub(super) inner_len: Vec<u32>,
    /// Beside each inner-list entry: its pair (i, j), a copy of the checked list's, and its
    /// live flag (kept equal to `live`), so the force loop reads the inner list in order
    /// without going back to the checked list.
    pub(super) inner_ij: Vec<[u32; 2]>,
    pub(super) inner_live: Vec<bool>,
    /// Positions at the last inner build.
    pub(super) x_in: Vec<V3>,
    pub skin_in: f64,
    /// The inner list must be built by the next pair pass (after a list build, a restore, or
    /// when a grain has moved `skin_in`/2).
    pub(super) inner_stale: bool,
    /// Number of inner builds so far.
    pub inner_builds: u64,
    /// max_i |x_in,i - x_ref,i|^2 (each summed as (d_x^2 + d_y^2) + d_z^2; NaN if any is) at
    /// the last inner build: how far the inner list's positions are from the outer list's
    /// ([`Neighbor::outer_implied`]).
    pub(super) ref_gap2: f64,
    /// Every grain's radius at the last inner build when all are the same
    /// ([`super::filter::equal_radius`]; the radii do not change between builds).
    pub(super) equal_radius: Option<f64>,
    /// Test every listed pair at every pass (no inner list; for verification).
    pub full_scan: bool,
    /// Evaluate the contact law contact by contact even where the CPU runs it four at a time
    /// (`pairs`, and the wall contacts of the per-grain pass; the same bits, for verification).
    pub scalar_law: bool,
    /// Evaluate the pair contact law four contacts at a time even where the CPU runs eight
    /// (`pairs`; the same bits, for verification).
    pub four_lanes: bool,
    /// Test the listed pairs' distances one pair at a time even where the CPU tests four at a
    /// time (`pairs`, [`super::filter`]; the same pairs, for verification).
    pub scalar_filter: bool,
    /// Per team member: the touching pairs of the last pair pass (`pairs`; each on its own
    /// cache lines, as its vectors' lengths are written at every contact).
    pub(super) touching: Vec<team::Line<super::pairs::Touching>>,
    new_pairs: Vec<[u32; 2]>,
    new_hist: Vec<V3>,
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    cell_of: Vec<u32>,
    /// Pairs whose i is grain g: `seg_start[g]..seg_start[g + 1]`.
    pub seg_start: Vec<u32>,
    /// Block boundaries (grain indices, `blocks[0] = 0`, last = N): the pairs of block b
    /// (i in `blocks[b]..blocks[b + 1]`) have j < `blocks[b + 2]`.
    pub blocks: Vec<u32>,
    /// Buffers reused by the re-sort of grains.
    sort_count: Vec<u32>,
    sort_key: Vec<u32>,
    sort_x: Vec<V3>,
    /// After [`Neighbor::renumber`]: the grains' old indices (new -> old); the stored pairs,
    /// histories and segments keep the old numbering until the next rebuild, which looks the
    /// histories up there.
    renumbered: Vec<u32>,
    /// Per team member: the pairs it found in the last build's search (each list's length,
    /// written at every row of cells, on its own cache lines).
    parts: Vec<team::Line<Vec<[u32; 2]>>>,
    /// Number of builds so far.
    pub builds: u64,
}

/// The largest |x - x_ref|^2 over some grains (each summed as (d_x^2 + d_y^2) + d_z^2), and
/// whether any is NaN; merged over ranges in any order to the same value.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Gap {
    max: f64,
    nan: bool,
}

impl Gap {
    /// Copy `x` to `out` (of its length) and measure the gap to `x_ref` (its length too, or
    /// `None`: nothing measured).
    pub(super) fn copy(x: &[V3], out: &mut [V3], x_ref: Option<&[V3]>) -> Self {
        out.copy_from_slice(x);
        let mut g = Self::default();
        for (a, b) in x.iter().zip(x_ref.unwrap_or_default()) {
            let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            // two accumulations the compiler keeps in vector registers (f64::max drops NaN)
            g.max = g.max.max(d2);
            g.nan |= d2.is_nan();
        }
        g
    }

    pub(super) fn merge(self, o: Self) -> Self {
        Self {
            max: self.max.max(o.max),
            nan: self.nan | o.nan,
        }
    }

    /// The gap squared, NaN if any was or if nothing was `measured` (x_ref not of the grains).
    pub(super) fn value(self, measured: bool) -> f64 {
        if self.nan || !measured {
            f64::NAN
        } else {
            self.max
        }
    }
}

impl Neighbor {
    pub fn new(skin: f64, max_radius: f64) -> Self {
        Self {
            skin,
            skin_in: INNER_SKIN * skin,
            inner_stale: true,
            cutoff: 2.0 * max_radius + skin,
            ..Default::default()
        }
    }

    /// The inner list's positions are `x` (at an inner build), and [`Neighbor::outer_implied`]
    /// is measured for them (the pair pass does the same in the members' ranges).
    pub(super) fn set_x_in(&mut self, x: &[V3]) {
        self.x_in.resize(x.len(), [0.0; 3]);
        let x_ref = self.x_ref.get(..).filter(|r| r.len() == x.len());
        self.ref_gap2 = Gap::copy(x, &mut self.x_in, x_ref).value(x_ref.is_some());
    }

    /// Whether every grain that stays within the inner list's skin, |x - x_in|^2 <=
    /// `inner_limit` (skin_in^2/4, as the drift tests it), also passes the outer list's test
    /// |x - x_ref|^2 <= `skin_limit` (skin^2/4) before the next inner build, so that the drift
    /// need not read x_ref for it: by the triangle inequality |x - x_ref| <= |x - x_in| +
    /// |x_in - x_ref|, when sqrt(inner_limit) + max |x_in - x_ref| < sqrt(skin_limit) with a
    /// margin of 1e-9 of each term for the roundings (each test's value is within a few
    /// 1e-16 of its exact square: the differences of two doubles, their squares and sums are
    /// rounded relative to their exact values). The inner list must be built (not stale):
    /// x_in and x_ref change only with a build that marks it stale ([`Neighbor::rebuild`],
    /// the restore of a saved list).
    pub fn outer_implied(&self, skin_limit: f64, inner_limit: f64) -> bool {
        let (slack, margin) = (1.0 + 1e-9, 1.0 - 1e-9);
        !self.inner_stale
            && self.ref_gap2.sqrt() * slack + inner_limit.sqrt() * slack
                < skin_limit.sqrt() * margin
    }

    /// Rebuild the pair list for positions `x`, carrying the history over. The members of
    /// `team` search the partners of equal shares of the grains and carry the histories of
    /// equal shares of the new pairs over; the list and its histories are the same for any
    /// team.
    pub fn rebuild(&mut self, team: &Team, x: &[V3]) {
        let n = x.len();
        self.builds += 1;
        self.x_ref.clear();
        self.x_ref.extend_from_slice(x);
        self.new_pairs.clear();
        self.new_hist.clear();
        if n > 1 {
            self.bin_and_search(team, x);
        }
        self.new_hist.resize(self.new_pairs.len(), [0.0; 3]);
        let (new_pairs, pairs, hist, seg) = (
            &self.new_pairs[..],
            &self.pairs[..],
            &self.hist[..],
            &self.seg_start[..],
        );
        let (old, out) = (&self.renumbered[..], Disjoint::new(&mut self.new_hist));
        let members = team.threads();
        team.run(&|m| {
            let (p0, p1) = team::share(new_pairs.len(), 1, members, m);
            // SAFETY: the members' pair ranges p0..p1 are disjoint.
            let out = unsafe { out.range(p0, p1) };
            let new = &new_pairs[p0..p1];
            if old.is_empty() {
                // both lists sorted by (i, j): merge from the first old pair not below p0's
                let mut k = new.first().map_or(0, |p| pairs.partition_point(|q| q < p));
                for (p, h) in new.iter().zip(out) {
                    while k < pairs.len() && pairs[k] < *p {
                        k += 1;
                    }
                    if k < pairs.len() && pairs[k] == *p {
                        *h = hist[k];
                    }
                }
            } else {
                // the stored list is in the old numbering: find each new pair's old one among
                // the old pairs of its lower old index; a pair whose orientation flipped (old
                // i > old j) gets its history negated, which is exact (the contact law is odd
                // under exchanging the two grains)
                for (p, h) in new.iter().zip(out) {
                    let (a, b) = (old[p[0] as usize], old[p[1] as usize]);
                    let (lo, hi, flip) = if a < b { (a, b, false) } else { (b, a, true) };
                    let seg = match seg.get(lo as usize..lo as usize + 2) {
                        Some(&[s0, s1]) => s0 as usize..s1 as usize,
                        _ => 0..0,
                    };
                    if let Some(k) = pairs[seg.clone()].iter().position(|q| q[1] == hi) {
                        let g = hist[seg.start + k];
                        *h = if flip { [-g[0], -g[1], -g[2]] } else { g };
                    }
                }
            }
        });
        self.renumbered.clear();
        std::mem::swap(&mut self.pairs, &mut self.new_pairs);
        std::mem::swap(&mut self.hist, &mut self.new_hist);
        self.build_csr(n);
    }

    fn bin_and_search(&mut self, team: &Team, x: &[V3]) {
        let n = x.len();
        let mut lo = x[0];
        let mut hi = x[0];
        for p in x {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        // cell edge >= cutoff; at most ~ 2 N + 8 cells
        let mut edge = self.cutoff;
        let dims = |edge: f64| -> [usize; 3] {
            let mut d = [1usize; 3];
            for a in 0..3 {
                d[a] = (((hi[a] - lo[a]) / edge).floor() as usize).max(1);
            }
            d
        };
        let mut dim = dims(edge);
        while (dim[0] * dim[1] * dim[2]) as f64 > 2.0 * n as f64 + 8.0 {
            edge *= 1.26;
            dim = dims(edge);
        }
        let size = [
            (hi[0] - lo[0]) / dim[0] as f64,
            (hi[1] - lo[1]) / dim[1] as f64,
            (hi[2] - lo[2]) / dim[2] as f64,
        ];
        let ncell = dim[0] * dim[1] * dim[2];
        let coord = |p: &V3, a: usize| -> usize {
            if size[a] > 0.0 {
                (((p[a] - lo[a]) / size[a]) as usize).min(dim[a] - 1)
            } else {
                0
            }
        };
        self.cell_of.clear();
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        for p in x {
            let c = (coord(p, 2) * dim[1] + coord(p, 1)) * dim[0] + coord(p, 0);
            self.cell_of.push(c as u32);
            self.cell_start[c + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_items.clear();
        self.cell_items.resize(n, 0);
        // fill using cell_start as a cursor, then restore it
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.cell_start[c as usize];
            self.cell_items[*slot as usize] = i as u32;
            *slot += 1;
        }
        for c in (1..=ncell).rev() {
            self.cell_start[c] = self.cell_start[c - 1];
        }
        self.cell_start[0] = 0;
        let cut2 = self.cutoff * self.cutoff;
        let members = team.threads();
        let mut parts = std::mem::take(&mut self.parts);
        parts.resize_with(members, Default::default);
        let (cell_of, cell_start, cell_items) = (&self.cell_of, &self.cell_start, &self.cell_items);
        let out = Disjoint::new(&mut parts);
        team.run(&|m| {
            // SAFETY: member m takes part m only.
            let part = unsafe { &mut out.range(m, m + 1)[0].0 };
            part.clear();
            let (i0, i1) = team::share(n, 1, members, m);
            for i in i0..i1 {
                let xi = x[i];
                let c = cell_of[i] as usize;
                let (cx, cy, cz) = (c % dim[0], (c / dim[0]) % dim[1], c / (dim[0] * dim[1]));
                let start = part.len();
                let (x0, x1) = (cx.saturating_sub(1), (cx + 1).min(dim[0] - 1));
                for zz in cz.saturating_sub(1)..=(cz + 1).min(dim[2] - 1) {
                    for yy in cy.saturating_sub(1)..=(cy + 1).min(dim[1] - 1) {
                        // the cells x0..=x1 of a row are consecutive: their items are one
                        // range of `cell_items`, in the order of the cells
                        let row = (zz * dim[1] + yy) * dim[0];
                        let items =
                            cell_start[row + x0] as usize..cell_start[row + x1 + 1] as usize;
                        // without branches (half the items are j <= i, and which of the
                        // rest are near is as unpredictable): every item is tested and
                        // written after the pairs found so far, which it joins when it is a
                        // partner (j > i, closer than the cutoff; the same pairs in the same
                        // order as skipping the others)
                        let items = &cell_items[items];
                        part.reserve(items.len());
                        let (ptr, mut len) = (part.as_mut_ptr(), part.len());
                        for &j in items {
                            let d = sub(xi, x[j as usize]);
                            let near = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < cut2;
                            // SAFETY: len is below the length before the loop plus the items
                            // tested so far, so below the capacity reserved
                            unsafe { ptr.add(len).write([i as u32, j]) };
                            len += usize::from(near & (j as usize > i));
                        }
                        // SAFETY: the first len entries are written (those before the loop,
                        // then one per partner)
                        unsafe { part.set_len(len) };
                    }
                }
                part[start..].sort_unstable();
            }
        });
        // the members' parts in order: the pairs sorted by (i, j)
        for part in &parts {
            self.new_pairs.extend_from_slice(&part.0);
        }
        self.parts = parts;
    }

    /// The permutation (new index -> old index, into `perm`) that sorts grains by their cell
    /// of the pair-list grid (ties by old index); deterministic. The axes are ranked by the
    /// extent of the grains (largest first: x or y for a flat bed), so that a slab of cells
    /// across the longest axis is a contiguous index range and pair partners lie at most about
    /// two slabs apart (small blocks, see the module doc).
    pub fn cell_order(&mut self, x: &[V3], perm: &mut Vec<u32>) {
        perm.clear();
        if x.is_empty() {
            return;
        }
        let mut lo = x[0];
        let mut hi = x[0];
        for p in x {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        let mut axes = [0usize, 1, 2];
        axes.sort_by(|&a, &b| (hi[b] - lo[b]).total_cmp(&(hi[a] - lo[a])).then(a.cmp(&b)));
        let e = self.cutoff;
        let c = |p: &V3, a: usize| (((p[a] - lo[a]) / e) as u64).min(0x1f_ffff);
        // cells per ranked axis; the dense key (c0 d1 + c1) d2 + c2 orders the cells as the
        // triple (c0, c1, c2) does
        let d = axes.map(|a| c(&hi, a) + 1);
        let ncell = d[0].saturating_mul(d[1]).saturating_mul(d[2]);
        let n = x.len();
        if ncell > 4 * n as u64 + 1024 {
            // a few far grains: the comparison sort of (key, index)
            let mut keys: Vec<(u64, u32)> = x
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let k = (c(p, axes[0]) << 42) | (c(p, axes[1]) << 21) | c(p, axes[2]);
                    (k, i as u32)
                })
                .collect();
            keys.sort_unstable();
            perm.extend(keys.iter().map(|&(_, i)| i));
            return;
        }
        // counting sort by cell, stable in the old index: the same order
        self.sort_key.clear();
        self.sort_key.extend(
            x.iter()
                .map(|p| ((c(p, axes[0]) * d[1] + c(p, axes[1])) * d[2] + c(p, axes[2])) as u32),
        );
        self.sort_count.clear();
        self.sort_count.resize(ncell as usize + 1, 0);
        for &k in &self.sort_key {
            self.sort_count[k as usize + 1] += 1;
        }
        for k in 0..ncell as usize {
            self.sort_count[k + 1] += self.sort_count[k];
        }
        perm.resize(n, 0);
        for (i, &k) in self.sort_key.iter().enumerate() {
            let slot = &mut self.sort_count[k as usize];
            perm[*slot as usize] = i as u32;
            *slot += 1;
        }
    }

    /// Renumber after the grains were reordered (`perm[new] = old`): the reference positions
    /// move to their new slots (`x_ref[new] = x_ref[perm[new]]`, shared by the team; none before
    /// the first build); the pair list and its histories stay in the old numbering for the next
    /// [`Neighbor::rebuild`] (which must come before any other use of the list), which finds
    /// each new pair's history there.
    pub fn renumber(&mut self, team: &Team, perm: &[u32]) {
        self.renumbered.clear();
        self.renumbered.extend_from_slice(perm);
        if !self.x_ref.is_empty() {
            super::state::permute(team, &mut self.x_ref, perm, 1, &mut self.sort_x);
        }
    }

    /// Rebuild only the per-grain index, the checked copy and the live flags (after restoring a
    /// saved pair list).
    pub fn rebuild_csr_only(&mut self, n: usize) {
        self.build_csr(n);
    }

    /// Grain segments of the pair list and the block cut (see the module doc): greedy, blocks
    /// of at least `min_block(n)` grains, each extended until it holds every j of the block
    /// before it.
    fn build_csr(&mut self, n: usize) {
        self.inner_stale = true;
        self.checked.clear();
        self.checked.extend_from_slice(&self.pairs);
        assert!(
            self.pairs
                .iter()
                .all(|p| p[0] < p[1] && (p[1] as usize) < n),
            "pair list with a grain index beyond {n} or not i < j"
        );
        self.live.clear();
        self.live.extend(
            self.hist
                .iter()
                .map(|h| (h[0].to_bits() | h[1].to_bits() | h[2].to_bits()) != 0),
        );
        // pairs are sorted by i: grain g's own pairs are seg_start[g]..seg_start[g+1]
        self.seg_start.clear();
        self.seg_start.resize(n + 1, 0);
        for p in &self.pairs {
            self.seg_start[p[0] as usize + 1] += 1;
        }
        for i in 0..n {
            self.seg_start[i + 1] += self.seg_start[i];
        }
        // reach(lo, hi): one past the largest j of the pairs with i in lo..hi (at least hi)
        let reach = |pairs: &[[u32; 2]], seg: &[u32], lo: usize, hi: usize| -> usize {
            (lo..hi)
                .filter(|&i| seg[i + 1] > seg[i])
                .map(|i| pairs[seg[i + 1] as usize - 1][1] as usize + 1)
                .max()
                .unwrap_or(0)
                .max(hi)
        };
        let t = min_block(n);
        self.blocks.clear();
        self.blocks.push(0);
        if n == 0 {
            return;
        }
        let mut prev = 0usize;
        let mut cur = t.min(n);
        self.blocks.push(cur as u32);
        while cur < n {
            let next = (cur + t)
                .max(reach(&self.pairs, &self.seg_start, prev, cur))
                .min(n);
            self.blocks.push(next as u32);
            prev = cur;
            cur = next;
        }
    }
}

/// Skin of the inner list as a fraction of the outer skin. In a vibrofluidized bed most
/// listed pairs never touch before the next list build; the inner list holds the few near
/// contact and is rebuilt (one pass over the outer list) when a grain has moved half of it.
/// A thinner inner list is tested at every step but rebuilt more often: on the vibrated bench
/// beds (`shaker bench dem`) the step's instruction count (callgrind) is lowest from 0.03 to
/// 0.1 of the skin, 11 % (N = 500, 2600, 10 000: 10.6, 11.2, 11.7 %) below that of 0.25, where
/// the inner list is rebuilt every 14 steps at N = 2600 instead of every 53; one thread ran
/// 15-19 % more steps per second in four paired runs. The forces do not depend on it.
pub const INNER_SKIN: f64 = 0.06;

/// Smallest block of the pair-force cut for n grains: a fixed fraction of n (never the
/// thread count), so that there are blocks enough to share among a few threads.
fn min_block(n: usize) -> usize {
    (n / 64).max(32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The list holds exactly the pairs closer than the cutoff (brute force), sorted, and the
    /// block cut keeps every j of block b below `blocks[b + 2]`, with and without the cell
    /// re-sort.
    #[test]
    fn list_is_complete_and_blocks_hold_their_partners() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let n = 3000;
        let x: Vec<V3> = (0..n)
            .map(|_| {
                [
                    rng.random_range(-0.045..0.045),
                    rng.random_range(-0.045..0.045),
                    rng.random_range(0.0..0.02),
                ]
            })
            .collect();
        for (sorted, threads) in [(false, 1), (true, 1), (false, 2), (true, 3)] {
            let mut nb = Neighbor::new(0.0004, 0.002);
            let mut x = x.clone();
            if sorted {
                let mut perm = Vec::new();
                nb.cell_order(&x, &mut perm);
                x = perm.iter().map(|&o| x[o as usize]).collect();
            }
            nb.rebuild(&Team::new(threads).expect("team"), &x);
            let cut2 = nb.cutoff * nb.cutoff;
            let mut brute = Vec::new();
            for i in 0..n {
                for j in i + 1..n {
                    let d = sub(x[i], x[j]);
                    if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < cut2 {
                        brute.push([i as u32, j as u32]);
                    }
                }
            }
            assert_eq!(nb.pairs, brute);
            let b = &nb.blocks;
            assert_eq!((b[0], *b.last().unwrap()), (0, n as u32));
            assert!(b.windows(2).all(|w| w[0] < w[1]));
            for k in 0..b.len() - 1 {
                let top = b.get(k + 2).copied().unwrap_or(n as u32);
                for p in &nb.pairs
                    [nb.seg_start[b[k] as usize] as usize..nb.seg_start[b[k + 1] as usize] as usize]
                {
                    assert!(
                        p[0] >= b[k] && p[0] < b[k + 1] && p[1] < top,
                        "{p:?} block {k}"
                    );
                }
            }
            if sorted {
                // spatial order keeps blocks small: many blocks to share among threads
                assert!(b.len() > 8, "{} blocks", b.len() - 1);
            }
        }
    }

    /// The histories carried over by a rebuild, after moves and after a re-sort (the lookup in
    /// the old numbering, flipped pairs negated), are the same bits for teams of 1, 2 and 3.
    #[test]
    fn any_team_carries_the_same_histories() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let n = 2000;
        let x0: Vec<V3> = (0..n)
            .map(|_| {
                [
                    rng.random_range(-0.03..0.03),
                    rng.random_range(-0.03..0.03),
                    rng.random_range(0.0..0.02),
                ]
            })
            .collect();
        let moved: Vec<V3> = x0
            .iter()
            .map(|p| std::array::from_fn(|a| p[a] + rng.random_range(-2e-4..2e-4)))
            .collect();
        let mut results = Vec::new();
        for threads in [1, 2, 3] {
            let team = Team::new(threads).expect("team");
            let mut nb = Neighbor::new(0.0004, 0.002);
            nb.rebuild(&team, &x0);
            // a history per pair, from its grains' indices
            nb.hist = nb
                .pairs
                .iter()
                .map(|p| [p[0] as f64, -(p[1] as f64), 1e-3 * (p[0] + p[1]) as f64])
                .collect();
            nb.rebuild(&team, &moved);
            let carried = nb.hist.clone();
            let mut perm = Vec::new();
            nb.cell_order(&moved, &mut perm);
            nb.renumber(&team, &perm);
            let sorted: Vec<V3> = perm.iter().map(|&o| moved[o as usize]).collect();
            nb.rebuild(&team, &sorted);
            let bits = |h: &[V3]| h.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
            results.push((nb.pairs.clone(), bits(&carried), bits(&nb.hist)));
        }
        let nonzero = results[0].2.iter().filter(|&&b| b != 0).count();
        assert!(nonzero > 1000, "{nonzero} history components carried");
        for r in &results[1..] {
            assert!(*r == results[0]);
        }
    }

    /// Where `outer_implied` claims it, every position that passes the inner test passes the
    /// outer one: inner-list positions at up to the largest gap to x_ref it allows (one grain
    /// exactly there), positions at the inner limit (within rounding) in the worst direction
    /// (along the gap) and at random; not claimed a little beyond that gap, with a NaN, or
    /// with the inner list stale.
    #[test]
    fn the_inner_test_implies_the_outer_where_claimed() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
        let skin = 0.0004;
        let mut nb = Neighbor::new(skin, 0.001);
        let (skin_limit, inner_limit) = (0.25 * skin * skin, 0.25 * nb.skin_in * nb.skin_in);
        let widest = skin_limit.sqrt() - inner_limit.sqrt();
        let n = 2000;
        nb.x_ref = (0..n)
            .map(|_| std::array::from_fn(|_| rng.random_range(-0.05..0.05)))
            .collect();
        let unit = |rng: &mut rand_xoshiro::Xoshiro256PlusPlus| -> V3 {
            let u: V3 = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let r = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
            u.map(|c| c / r)
        };
        let d2 = |a: V3, b: V3| {
            let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
            d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
        };
        let mut tight = 0;
        for (f, claim) in [(0.5, true), (1.0 - 1e-6, true), (1.0 + 1e-6, false)] {
            let gap = widest * f;
            let dir: Vec<V3> = (0..n).map(|_| unit(&mut rng)).collect();
            let x_in: Vec<V3> = (0..n)
                .map(|i| {
                    let l = if i == 7 {
                        gap
                    } else {
                        gap * rng.random_range(0.9..1.0)
                    };
                    std::array::from_fn(|c| nb.x_ref[i][c] + dir[i][c] * l)
                })
                .collect();
            nb.set_x_in(&x_in);
            nb.inner_stale = false;
            assert_eq!(
                nb.outer_implied(skin_limit, inner_limit),
                claim,
                "gap {f} of widest"
            );
            if !claim {
                continue;
            }
            for i in 0..n {
                for k in 0..20 {
                    // along the gap (the worst case) at the limit within a few roundings, or
                    // in a random direction
                    let (u, e) = if k < 10 {
                        (dir[i], 1.0 + (k as f64 - 5.0) * 2e-16)
                    } else {
                        (unit(&mut rng), rng.random_range(0.5..1.0))
                    };
                    let l = inner_limit.sqrt() * e;
                    let x: V3 = std::array::from_fn(|c| x_in[i][c] + u[c] * l);
                    if d2(x, x_in[i]) <= inner_limit {
                        assert!(d2(x, nb.x_ref[i]) <= skin_limit, "grain {i}, sample {k}");
                        tight += usize::from(k < 10 && f > 0.9);
                    }
                }
            }
        }
        assert!(tight > 5000, "{tight} samples at the edge");
        // a NaN position, or a stale inner list: not claimed
        let mut x_in = nb.x_ref.clone();
        nb.set_x_in(&x_in);
        nb.inner_stale = false;
        assert!(nb.outer_implied(skin_limit, inner_limit));
        x_in[3][1] = f64::NAN;
        nb.set_x_in(&x_in);
        assert!(!nb.outer_implied(skin_limit, inner_limit));
        nb.set_x_in(&nb.x_ref.clone());
        nb.inner_stale = true;
        assert!(!nb.outer_implied(skin_limit, inner_limit));
    }
}
