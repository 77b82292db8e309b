//! Grain-grain contact forces over the Verlet list, accumulated with Newton's third law into
//! the per-grain force and torque arrays (from per-member buffers of the touching pairs only,
//! [`Touching`]; no slot per listed pair).
//!
//! For a listed pair (i, j) with d = x_i - x_j, r = |d|, delta = R_i + R_j - r > 0:
//! n = d / r, R* = R_i R_j / (R_i + R_j), m* = m_i m_j / (m_i + m_j), the contact law of
//! [`contact::evaluate`] gives F on i; then F_i += F, F_j -= F, and the torques
//! T_i += -(R_i - delta/2) n x F_t, T_j += -(R_j - delta/2) n x F_t (lever to the contact
//! point, physics.md section 5). A listed pair that does not touch only has its history
//! zeroed (the test costs one distance; the contact law runs only for touching pairs).
//!
//! A member of the team does its blocks in three phases: it collects the touching pairs of
//! all of them ([`block`]), evaluates their contact law in groups of four ([`Touching`]:
//! four at once with AVX2, which keeps the law's long chain of square roots and divisions
//! busy), then adds the forces block by block as below (no phase before the last writes a
//! force, so only the last waits for a neighbour).
//!
//! The pairs are processed by the blocks of [`Neighbor::blocks`]: block b writes the grains of
//! blocks b and b + 1, so even blocks write pairwise disjoint ranges, and so do odd blocks;
//! odd block b overlaps only the even blocks b - 1 and b + 1 and runs after both. Each member
//! of a [`Team`] owns a run of consecutive blocks of about equal pair count: it runs its even
//! blocks, announces them, runs its odd blocks (those next to a neighbour's even block after
//! that neighbour's announcement). Every grain thus gets its terms in the same order (its
//! even block's before its odd block's) for any number of threads: bitwise the same result.

use super::contact::four;
use super::filter;
use super::neighbor::{Gap, Neighbor};
use super::params::ContactLaw;
use super::state::State;
use super::team::{Disjoint, Team, MAX_THREADS};
use super::vec3::{add, sub, V3};
use std::sync::atomic::{AtomicBool, Ordering};

/// The grain arrays the pair forces read.
#[derive(Clone, Copy)]
pub struct Grains<'a> {
    pub x: &'a [V3],
    pub v: &'a [V3],
    pub omega: &'a [V3],
    pub radius: &'a [f64],
    pub mass: &'a [f64],
}

impl<'a> Grains<'a> {
    /// The arrays of a state.
    pub fn of(s: &'a State) -> Self {
        Self {
            x: &s.x,
            v: &s.v,
            omega: &s.omega,
            radius: &s.radius,
            mass: &s.mass,
        }
    }

    /// The arrays of a state, and beside them its force and torque arrays to add into.
    pub fn with_forces(s: &'a mut State) -> (Self, &'a mut [V3], &'a mut [V3]) {
        let g = Self {
            x: &s.x,
            v: &s.v,
            omega: &s.omega,
            radius: &s.radius,
            mass: &s.mass,
        };
        (g, &mut s.f, &mut s.torque)
    }
}

/// The per-grain arrays the pair forces are added to: force, torque, and the flag of a grain
/// given a force ([`super::drift::Arrays::loaded`], set to 1 for both grains of every
/// touching pair).
pub struct Forces<'a> {
    pub f: &'a mut [V3],
    pub t: &'a mut [V3],
    pub loaded: &'a mut [u8],
}

/// Summary of one pair pass.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PairStats {
    /// Largest overlap of any touching pair [m] (0 when none touches).
    pub max_overlap: f64,
    /// Touching pairs.
    pub contacts: u64,
}

/// Add the pair forces and torques of every listed pair to `out.f` and `out.t` (which hold
/// whatever the caller put there, normally zeros), flag their grains in `out.loaded`, and
/// update (`update`) or keep the pair histories.
/// The members of `team` share each phase's blocks (contiguous runs of nearly equal pair
/// counts).
#[allow(clippy::too_many_arguments)]
pub fn pass(
    team: &Team,
    nbr: &mut Neighbor,
    g: Grains<'_>,
    out: Forces<'_>,
    law: &ContactLaw,
    dt: f64,
    update: bool,
) -> PairStats {
    let n = g.x.len();
    let Forces { f, t, loaded } = out;
    assert!(f.len() == n && t.len() == n && loaded.len() == n);
    assert!(g.radius.len() == n && g.mass.len() == n);
    assert!(nbr.hist.len() == nbr.pairs.len() && nbr.seg_start.len() == n + 1);
    let nb = nbr.blocks.len().saturating_sub(1);
    assert!(nbr.checked.len() == nbr.pairs.len() && nbr.live.len() == nbr.pairs.len());
    let build = nbr.inner_stale || nbr.full_scan || nbr.x_in.len() != n;
    if build {
        nbr.inner.resize(nbr.pairs.len(), 0);
        nbr.inner_ij.resize(nbr.pairs.len(), [0; 2]);
        nbr.inner_live.resize(nbr.pairs.len(), false);
        nbr.inner_len.resize(nb, 0);
    }
    assert!(nbr.inner.len() == nbr.pairs.len() && nbr.inner_len.len() == nb);
    assert!(nbr.inner_ij.len() == nbr.pairs.len() && nbr.inner_live.len() == nbr.pairs.len());
    let skin_in = nbr.skin_in;
    let lanes = !nbr.scalar_law && four::available();
    #[cfg(target_arch = "x86_64")]
    let eight = lanes && !nbr.four_lanes && four::eight_available();
    #[cfg(not(target_arch = "x86_64"))]
    let eight = false;
    let filter_lanes = !nbr.scalar_filter && four::available();
    let flp = Disjoint::new(loaded);
    let (fp, tp, hp, lp, ip, np) = (
        Disjoint::new(f),
        Disjoint::new(t),
        Disjoint::new(&mut nbr.hist),
        Disjoint::new(&mut nbr.live),
        Disjoint::new(&mut nbr.inner),
        Disjoint::new(&mut nbr.inner_len),
    );
    let (ijp, ilp) = (
        Disjoint::new(&mut nbr.inner_ij),
        Disjoint::new(&mut nbr.inner_live),
    );
    let members = team.threads();
    if nbr.touching.len() < members {
        nbr.touching.resize_with(members, Default::default);
    }
    let bufs = Disjoint::new(&mut nbr.touching);
    let (ij, seg, blocks) = (&nbr.checked, &nbr.seg_start, &nbr.blocks);
    // block b's grains lo..hi, pairs p0..p1, and the grains it writes, lo..top (all j of
    // block b are below blocks[b + 2])
    let span = |b: usize| {
        let (lo, hi) = (blocks[b] as usize, blocks[b + 1] as usize);
        let top = blocks.get(b + 2).map_or(n, |&e| e as usize);
        (lo, top, seg[lo] as usize, seg[hi] as usize)
    };
    if build {
        nbr.equal_radius = filter::equal_radius(g.radius);
    }
    let c = BlockCtx {
        g,
        skin_in,
        lanes: filter_lanes,
        equal_radius: nbr.equal_radius,
    };
    // the first phase of block b: its touching pairs into `tb`, the inner list
    let collect = |b: usize, tb: &mut Touching| {
        let (_, _, p0, p1) = span(b);
        // SAFETY: each block is collected by one member, and its pair ranges p0..p1 are
        // disjoint from every other block's.
        let list = unsafe {
            Lists {
                ij: &ij[p0..p1],
                hist: hp.range(p0, p1),
                live: lp.range(p0, p1),
                inner: ip.range(p0, p1),
                inner_len: &mut np.range(b, b + 1)[0],
                inner_ij: ijp.range(p0, p1),
                inner_live: ilp.range(p0, p1),
            }
        };
        if build {
            block::<true>(list, &c, tb)
        } else {
            block::<false>(list, &c, tb)
        }
    };
    // the last phase of block b, its q-th in `tb`: its contacts' forces and histories
    let apply = |b: usize, q: usize, tb: &Touching| -> PairStats {
        let (lo, top, p0, p1) = span(b);
        // SAFETY: blocks of one phase are b, b + 2, ...: block b writes grains lo..top =
        // blocks[b]..blocks[b + 2] and histories p0..p1, both disjoint from the ranges of the
        // other blocks of its phase; each block is run by one member.
        let (fs, ts, ls, hs) = unsafe {
            (
                fp.range(lo, top),
                tp.range(lo, top),
                flp.range(lo, top),
                hp.range(p0, p1),
            )
        };
        tb.apply(q, lo, hs, fs, ts, ls)
    };
    let merge = |a: PairStats, b: PairStats| PairStats {
        max_overlap: a.max_overlap.max(b.max_overlap),
        contacts: a.contacts + b.contacts,
    };
    let owner = |b: usize| block_owner(first_pair(seg, blocks, b), seg[n] as u64, members);
    let evens_done: [AtomicBool; MAX_THREADS] = std::array::from_fn(|_| AtomicBool::new(false));
    let wait_for = |o: usize| {
        while !evens_done[o].load(Ordering::Acquire) {
            std::hint::spin_loop();
        }
    };
    // at a build each member copies the positions of its blocks' grains to x_in and measures
    // their distance to x_ref ([`Neighbor::outer_implied`]), in the time it may wait below
    let covered = blocks.first() == Some(&0) && blocks.last() == Some(&(n as u32));
    let copy = build && covered;
    if copy {
        nbr.x_in.resize(n, [0.0; 3]);
    }
    let x_ref = if nbr.x_ref.len() == n {
        &nbr.x_ref[..]
    } else {
        &[]
    };
    let xin = Disjoint::new(&mut nbr.x_in);
    let merge_all =
        |(a, ga): (PairStats, Gap), (b, gb): (PairStats, Gap)| (merge(a, b), ga.merge(gb));
    let (stats, gap) = team.reduce(
        &|m| {
            let (b_lo, b_hi) = {
                let lo = (0..nb).find(|&b| owner(b) >= m).unwrap_or(nb);
                let hi = (lo..nb).find(|&b| owner(b) > m).unwrap_or(nb);
                (lo, hi)
            };
            // SAFETY: member m takes buffer m only.
            let tb = unsafe { &mut bufs.range(m, m + 1)[0].0 };
            tb.clear();
            // the touching pairs of all its blocks, evaluated in groups of four (no force is
            // written yet, so no block waits for another)
            for b in b_lo..b_hi {
                collect(b, tb);
            }
            tb.evaluate(law, dt, update, lanes, eight);
            let tb = &*tb;
            let mut st = PairStats::default();
            // even blocks (pairwise disjoint writes), then announce them
            for b in (b_lo..b_hi).filter(|b| b % 2 == 0) {
                st = merge(st, apply(b, b - b_lo, tb));
            }
            evens_done[m].store(true, Ordering::Release);
            // odd block b overlaps the even blocks b - 1 and b + 1 only: first those whose two
            // even neighbours are this member's, then the ones at the edges after waiting
            let external =
                |b: usize| (b > 0 && owner(b - 1) != m) || (b + 1 < nb && owner(b + 1) != m);
            for b in (b_lo..b_hi).filter(|&b| b % 2 == 1 && !external(b)) {
                st = merge(st, apply(b, b - b_lo, tb));
            }
            let gap = if copy {
                let (lo, hi) = (blocks[b_lo] as usize, blocks[b_hi] as usize);
                // SAFETY: the members' block runs are disjoint, and so are their grains.
                let out = unsafe { xin.range(lo, hi) };
                Gap::copy(&g.x[lo..hi], out, x_ref.get(lo..hi))
            } else {
                Gap::default()
            };
            for b in (b_lo..b_hi).filter(|&b| b % 2 == 1 && external(b)) {
                if b > 0 {
                    wait_for(owner(b - 1));
                }
                if b + 1 < nb {
                    wait_for(owner(b + 1));
                }
                st = merge(st, apply(b, b - b_lo, tb));
            }
            (st, gap)
        },
        merge_all,
    );
    if build {
        if copy {
            nbr.ref_gap2 = gap.value(x_ref.len() == n);
        } else {
            nbr.set_x_in(g.x);
        }
        nbr.inner_stale = false;
        nbr.inner_builds += 1;
    }
    stats
}

/// The member that owns block b, whose first pair is `first` of `total`: member m owns the
/// consecutive blocks whose first pair lies in its share of all pairs, from total m / members
/// on.
fn block_owner(first: u64, total: u64, members: usize) -> usize {
    (0..members)
        .rev()
        .find(|&m| total * m as u64 / members as u64 <= first)
        .unwrap_or(0)
}

/// The first pair of block b (that of its first grain).
fn first_pair(seg: &[u32], blocks: &[u32], b: usize) -> u64 {
    seg[blocks[b] as usize] as u64
}

/// The first grain of each member's blocks in the pair pass of a team of `members`, and N at
/// the end (`members + 1` entries, non-decreasing), or `None` before the first list build.
/// The per-grain pass cuts its ranges there, so that a member streams the grains whose forces
/// it has just written.
pub fn member_starts(nbr: &Neighbor, members: usize) -> Option<Vec<usize>> {
    let (seg, blocks) = (&nbr.seg_start, &nbr.blocks);
    let nb = blocks.len().checked_sub(1).filter(|&nb| nb > 0)?;
    let n = *blocks.last()? as usize;
    if seg.len() != n + 1 {
        return None;
    }
    let total = seg[n] as u64;
    // the owners are non-decreasing in b: member m starts at its first block, a member
    // without blocks where the next one starts
    let mut starts = Vec::with_capacity(members + 1);
    let mut b = 0;
    for m in 0..members {
        while b < nb && block_owner(first_pair(seg, blocks, b), total, members) < m {
            b += 1;
        }
        starts.push(if b < nb { blocks[b] as usize } else { n });
    }
    starts.push(n);
    Some(starts)
}

/// The pair arrays of one block (all starting at the block's first pair).
struct Lists<'a> {
    ij: &'a [[u32; 2]],
    hist: &'a mut [V3],
    live: &'a mut [bool],
    /// The block's inner list region and its length.
    inner: &'a mut [u32],
    inner_len: &'a mut u32,
    /// The pairs and live flags of the inner list's entries.
    inner_ij: &'a mut [[u32; 2]],
    inner_live: &'a mut [bool],
}

/// Constants of the first phase of a block.
struct BlockCtx<'a> {
    g: Grains<'a>,
    skin_in: f64,
    /// The distance filter four pairs at a time ([`filter::avx2`]; only where the CPU has
    /// AVX2).
    lanes: bool,
    /// Every grain's radius when all are the same ([`filter::equal_radius`]).
    equal_radius: Option<f64>,
}

/// The first phase of one block's pairs. `BUILD`: test every listed pair and write the inner
/// list (pairs closer than R_i + R_j + skin_in, or live); otherwise test the inner list only.
/// One flat loop only tests distances and collects the candidates (touching, or a history to
/// clear); a second loop over the candidates clears the histories of those that do not touch
/// and hands the touching ones, in pair order, to `tb` (few listed pairs touch, so the first
/// loop stays free of the contact law).
fn block<const BUILD: bool>(l: Lists<'_>, c: &BlockCtx<'_>, tb: &mut Touching) {
    let g = c.g;
    let n = g.x.len();
    let (ij, hist, live, inner) = (l.ij, l.hist, l.live, l.inner);
    let (inner_ij, inner_live) = (l.inner_ij, l.inner_live);
    assert!(g.radius.len() == n && hist.len() == ij.len() && live.len() == ij.len());
    assert!(inner.len() == ij.len() && inner_ij.len() == ij.len() && inner_live.len() == ij.len());
    let m = if BUILD {
        ij.len()
    } else {
        (*l.inner_len as usize).min(ij.len())
    };
    let mut ni = 0usize;
    let mut cand = filter::Candidates::default();
    let mut c0 = 0;
    while c0 < m {
        let c1 = (c0 + filter::CHUNK).min(m);
        {
            // at a build the checked list's pairs, written to the inner list's entries;
            // otherwise the inner list's, written only below
            let (pairs, flags, mut out) = if BUILD {
                let out = filter::Inner {
                    slot: &mut *inner,
                    ij: &mut *inner_ij,
                    live: &mut *inner_live,
                    len: ni,
                };
                (ij, &*live, out)
            } else {
                (&*inner_ij, &*inner_live, filter::Inner::none())
            };
            let src = filter::Source {
                x: g.x,
                radius: g.radius,
                equal_radius: c.equal_radius,
                ij: pairs,
                live: flags,
                skin_in: c.skin_in,
            };
            // SAFETY: c0 < c1 <= m <= the lengths of the source's arrays (asserted above),
            // c1 - c0 <= CHUNK; the pair indices are below n (checked when the list is
            // built: `Neighbor::build_csr`, which also marks the inner list stale, so
            // `inner_ij` is always a copy from this list), n the length of x and radius
            // (asserted above); at a build ni <= c0 and the inner arrays have ij.len() >= c1
            // entries; `lanes` only where the CPU has AVX2.
            unsafe {
                if c.lanes {
                    #[cfg(target_arch = "x86_64")]
                    filter::avx2::chunk::<BUILD>(&src, (c0, c1), &mut out, &mut cand);
                } else {
                    filter::chunk::<BUILD>(&src, (c0, c1), &mut out, &mut cand);
                }
            }
            ni = out.len;
        }
        for &s in &cand.slot[..cand.n] {
            let s = s as usize;
            let k = inner[s] as usize;
            let [i, j] = inner_ij[s];
            let (i, j) = (i as usize, j as usize);
            let d = sub(g.x[i], g.x[j]);
            let rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let radsum = g.radius[i] + g.radius[j];
            let touching = rsq < radsum * radsum;
            if touching {
                tb.push(k, i, j, d, rsq, g, hist[k]);
            } else {
                // not touching: history zero (+0.0, as a plain store would leave it)
                hist[k] = [0.0; 3];
            }
            live[k] = touching;
            inner_live[s] = touching;
        }
        c0 = c1;
    }
    if BUILD {
        *l.inner_len = ni as u32;
    }
    tb.end_block();
}

/// One member's touching pairs of a pass, in block and pair order: collected by [`block`],
/// evaluated in groups of four ([`contact::four`]: four at once where the CPU has AVX2, else
/// one by one), then added block by block ([`Touching::apply`]) in the order the blocks
/// write: each grain gets its pairs' terms in pair order, as one pair at a time would give
/// them (the law of one pair reads no force, torque or other pair's history), so the result
/// has the same bits either way and for any team.
#[derive(Debug, Clone, Default)]
pub struct Touching {
    /// (history slot in its block, i, j) of each contact.
    pairs: Vec<[u32; 3]>,
    /// The law's inputs and results, contact c in lane c % 4 of group c / 4.
    input: Vec<four::Inputs>,
    out: Vec<four::Outputs>,
    /// Per block of the member, in order: the end of its contacts in `pairs`.
    ends: Vec<usize>,
}

impl Touching {
    fn clear(&mut self) {
        self.pairs.clear();
        self.ends.clear();
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn push(&mut self, k: usize, i: usize, j: usize, d: V3, rsq: f64, g: Grains<'_>, xi: V3) {
        let c = self.pairs.len();
        if self.input.len() <= c / 4 {
            self.input.push(Default::default());
        }
        self.input[c / 4].set(
            c % 4,
            d,
            rsq,
            (g.radius[i], g.radius[j]),
            (g.mass[i], g.mass[j]),
            (g.v[i], g.v[j]),
            (g.omega[i], g.omega[j]),
            xi,
        );
        // pair and grain indices are below 2^32 (the lists store them as u32)
        self.pairs.push([k as u32, i as u32, j as u32]);
    }

    fn end_block(&mut self) {
        self.ends.push(self.pairs.len());
    }

    /// The contact law of every collected pair (`lanes`: four at once, and `eight`: two groups
    /// of four at once where the CPU has AVX-512F; the unused lanes of the last group hold an
    /// earlier pass's or zero inputs, whose results are not read).
    fn evaluate(&mut self, law: &ContactLaw, dt: f64, update: bool, lanes: bool, eight: bool) {
        let nc = self.pairs.len();
        let groups = nc.div_ceil(4);
        if self.out.len() < groups {
            self.out.resize(groups, Default::default());
        }
        let mut q = 0;
        while q < groups {
            #[cfg(target_arch = "x86_64")]
            if eight && q + 1 < groups {
                let (input, out) = (&self.input[q..q + 2], &mut self.out[q..q + 2]);
                let ([ia, ib], [oa, ob]) = (input, out) else {
                    unreachable!("two groups")
                };
                // SAFETY: `eight` only where the CPU has AVX-512F (`four::eight_available`).
                unsafe { four::evaluate_eight(law, dt, update, [ia, ib], [oa, ob]) };
                q += 2;
                continue;
            }
            let (input, out) = (&self.input[q], &mut self.out[q]);
            if lanes {
                #[cfg(target_arch = "x86_64")]
                // SAFETY: `lanes` only where the CPU has AVX2 (`four::available`).
                unsafe {
                    four::evaluate(law, dt, update, input, out)
                };
            } else {
                four::evaluate_scalar(law, dt, update, input, out, nc - 4 * q);
            }
            q += 1;
        }
    }

    /// Add the contacts of the member's `q`-th block to its grains' forces and torques (`fs`,
    /// `ts` start at grain `lo`: F on i, -F on j, each its torque), flag the grains (`ls`,
    /// from `lo` too) and write their histories (`hist`, the block's).
    fn apply(
        &self,
        q: usize,
        lo: usize,
        hist: &mut [V3],
        fs: &mut [V3],
        ts: &mut [V3],
        ls: &mut [u8],
    ) -> PairStats {
        use four::Outputs;
        let from = if q == 0 { 0 } else { self.ends[q - 1] };
        let mut st = PairStats::default();
        for c in from..self.ends[q] {
            let [k, i, j] = self.pairs[c].map(|x| x as usize);
            let (o, l) = (&self.out[c / 4], c % 4);
            let (a, b) = (i - lo, j - lo);
            let f = Outputs::lane(&o.force, l);
            fs[a] = add(fs[a], f);
            fs[b] = sub(fs[b], f);
            ts[a] = add(ts[a], Outputs::lane(&o.torque_i, l));
            ts[b] = add(ts[b], Outputs::lane(&o.torque_j, l));
            ls[a] = 1;
            ls[b] = 1;
            hist[k] = Outputs::lane(&o.xi, l);
            st.max_overlap = st.max_overlap.max(o.delta[l]);
            st.contacts += 1;
        }
        st
    }
}

/// Largest overlap of each grain over its touching pairs (0 when none), for the guard report
/// (a slow path, run only when some overlap exceeds the limit).
pub fn max_overlap_per_grain(nbr: &Neighbor, g: Grains<'_>, out: &mut Vec<f64>) {
    out.clear();
    out.resize(g.x.len(), 0.0);
    for pr in &nbr.pairs {
        let (i, j) = (pr[0] as usize, pr[1] as usize);
        let d = sub(g.x[i], g.x[j]);
        let rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        let radsum = g.radius[i] + g.radius[j];
        if rsq < radsum * radsum {
            let delta = radsum - rsq.sqrt();
            out[i] = out[i].max(delta);
            out[j] = out[j].max(delta);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::contact::damping::Damping;
    use rand::{Rng, SeedableRng};

    /// Forces, torques, histories and statistics of a dense random bed with many blocks are
    /// the same bits for teams of 1, 2, 3 and 5 members (every member boundary, waits at the
    /// edges included), over several passes so that histories carry over.
    #[test]
    fn any_team_size_gives_the_same_bits() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        let (n, r) = (4000, 0.002);
        let x: Vec<V3> = (0..n)
            .map(|_| {
                [
                    rng.random_range(-0.05..0.05),
                    rng.random_range(-0.05..0.05),
                    rng.random_range(0.0..0.03),
                ]
            })
            .collect();
        let v: Vec<V3> = (0..n)
            .map(|_| std::array::from_fn(|_| rng.random_range(-0.5..0.5)))
            .collect();
        let omega: Vec<V3> = (0..n)
            .map(|_| std::array::from_fn(|_| rng.random_range(-50.0..50.0)))
            .collect();
        let radius = vec![r; n];
        let mass = vec![2.6e-4; n];
        let law = ContactLaw::pair(2e9, 0.3, 0.5, Damping::restitution(0.9));
        let mut nbr0 = Neighbor::new(0.0004, r);
        let mut perm = Vec::new();
        nbr0.cell_order(&x, &mut perm);
        let x: Vec<V3> = perm.iter().map(|&o| x[o as usize]).collect();
        nbr0.rebuild(&Team::new(1).expect("team"), &x);
        assert!(nbr0.blocks.len() > 12, "{} blocks", nbr0.blocks.len() - 1);
        let g = Grains {
            x: &x,
            v: &v,
            omega: &omega,
            radius: &radius,
            mass: &mass,
        };
        let mut results = Vec::new();
        for threads in [1, 2, 3, 5] {
            // the per-grain pass's cuts: from 0 to N, non-decreasing, at block boundaries
            let st = member_starts(&nbr0, threads).expect("built");
            assert!(st.len() == threads + 1 && st[0] == 0 && st[threads] == n);
            assert!(st.windows(2).all(|w| w[0] <= w[1]), "{st:?}");
            assert!(st.iter().all(|&g| nbr0.blocks.contains(&(g as u32))));
            if threads > 1 {
                assert!(st[1] > 0 && st[1] < n, "member 1 has no grains: {st:?}");
            }
            let team = Team::new(threads).expect("team");
            let mut nbr = nbr0.clone();
            let mut out = Vec::new();
            for _ in 0..3 {
                let (mut f, mut t, mut loaded) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n], vec![0; n]);
                let forces = Forces {
                    f: &mut f,
                    t: &mut t,
                    loaded: &mut loaded,
                };
                let st = pass(&team, &mut nbr, g, forces, &law, 1e-6, true);
                // a grain left unflagged has no force and no torque
                let free = |k: usize| f[k] == [0.0; 3] && t[k] == [0.0; 3];
                assert!((0..n).all(|k| loaded[k] == 1 || free(k)));
                out.push((f, t, nbr.hist.clone(), st));
            }
            results.push(out);
        }
        let contacts = results[0][0].3.contacts;
        assert!(contacts > 1000, "{contacts} contacts");
        let bits = |a: &[V3]| a.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
        for other in &results[1..] {
            for (a, b) in results[0].iter().zip(other) {
                assert_eq!(bits(&a.0), bits(&b.0));
                assert_eq!(bits(&a.1), bits(&b.1));
                assert_eq!(bits(&a.2), bits(&b.2));
                assert_eq!(a.3, b.3);
            }
        }
    }
}
