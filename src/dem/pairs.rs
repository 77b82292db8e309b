//! Grain-grain contact forces over the Verlet list, accumulated with Newton's third law
//! straight into the per-grain force and torque arrays (no per-pair output slots).
//!
//! For a listed pair (i, j) with d = x_i - x_j, r = |d|, delta = R_i + R_j - r > 0:
//! n = d / r, R* = R_i R_j / (R_i + R_j), m* = m_i m_j / (m_i + m_j), the contact law of
//! [`contact::evaluate`] gives F on i; then F_i += F, F_j -= F, and the torques
//! T_i += -(R_i - delta/2) n x F_t, T_j += -(R_j - delta/2) n x F_t (lever to the contact
//! point, physics.md section 5). A listed pair that does not touch only has its history
//! zeroed (the test costs one distance; the contact law runs only for touching pairs).
//!
//! The pairs are processed by the blocks of [`Neighbor::blocks`]: even blocks shared among the
//! members of a [`Team`], then odd blocks. Blocks of one phase write disjoint grain ranges and disjoint history
//! ranges, and each grain gets its terms in a fixed order, so the result is bitwise the same
//! for any number of threads (the 1-thread path runs the same blocks in the same order).

use super::contact::{self, Geometry};
use super::neighbor::Neighbor;
use super::params::ContactLaw;
use super::team::{Disjoint, Team};
use super::vec3::{add, scale, sub, V3};

/// The grain arrays the pair forces read.
#[derive(Clone, Copy)]
pub struct Grains<'a> {
    pub x: &'a [V3],
    pub v: &'a [V3],
    pub omega: &'a [V3],
    pub radius: &'a [f64],
    pub mass: &'a [f64],
}

/// Summary of one pair pass.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PairStats {
    /// Largest overlap of any touching pair [m] (0 when none touches).
    pub max_overlap: f64,
    /// Touching pairs.
    pub contacts: u64,
}

/// Add the pair forces and torques of every listed pair to `f` and `t` (which hold whatever
/// the caller put there, normally zeros) and update (`update`) or keep the pair histories.
/// The members of `team` share each phase's blocks (contiguous runs of nearly equal pair
/// counts).
#[allow(clippy::too_many_arguments)]
pub fn pass(
    team: &Team,
    nbr: &mut Neighbor,
    g: Grains<'_>,
    f: &mut [V3],
    t: &mut [V3],
    law: &ContactLaw,
    dt: f64,
    update: bool,
) -> PairStats {
    let n = g.x.len();
    assert!(f.len() == n && t.len() == n && g.radius.len() == n && g.mass.len() == n);
    assert!(nbr.hist.len() == nbr.pairs.len() && nbr.seg_start.len() == n + 1);
    let nb = nbr.blocks.len().saturating_sub(1);
    assert!(nbr.js.len() == nbr.pairs.len() && nbr.live.len() == nbr.pairs.len());
    let (fp, tp, hp, lp) = (
        Disjoint::new(f),
        Disjoint::new(t),
        Disjoint::new(&mut nbr.hist),
        Disjoint::new(&mut nbr.live),
    );
    let (js, seg, blocks) = (&nbr.js, &nbr.seg_start, &nbr.blocks);
    let run = |b: usize| -> PairStats {
        let (lo, hi) = (blocks[b] as usize, blocks[b + 1] as usize);
        let (p0, p1) = (seg[lo] as usize, seg[hi] as usize);
        // grains this block may write: lo..blocks[b + 2] (all j of block b are below it)
        let top = blocks.get(b + 2).map_or(n, |&e| e as usize);
        // SAFETY: blocks of one phase are b, b + 2, ...: block b writes grains lo..top =
        // blocks[b]..blocks[b + 2] and histories p0..p1, both disjoint from the ranges of the
        // other blocks of its phase; each block is run by one member.
        let (fs, ts, hs, ls) = unsafe {
            (
                fp.range(lo, top),
                tp.range(lo, top),
                hp.range(p0, p1),
                lp.range(p0, p1),
            )
        };
        block(
            &js[p0..p1],
            hs,
            ls,
            seg,
            g,
            fs,
            ts,
            (lo, hi),
            law,
            dt,
            update,
        )
    };
    let merge = |a: PairStats, b: PairStats| PairStats {
        max_overlap: a.max_overlap.max(b.max_overlap),
        contacts: a.contacts + b.contacts,
    };
    let members = team.threads();
    let mut stats = PairStats::default();
    for phase in 0..2 {
        // the phase's blocks phase, phase + 2, ...; member m takes those whose first pair
        // lies in its share of the phase's pairs
        let weight = |b: usize| seg[blocks[b + 1] as usize] - seg[blocks[b] as usize];
        let total: u64 = (phase..nb).step_by(2).map(|b| weight(b) as u64).sum();
        let s = team.reduce(
            &|m| {
                let (lo, hi) = (
                    total * m as u64 / members as u64,
                    total * (m as u64 + 1) / members as u64,
                );
                let mut acc = 0u64;
                let mut st = PairStats::default();
                for b in (phase..nb).step_by(2) {
                    let mine = (lo..hi).contains(&acc) || (m + 1 == members && acc >= hi);
                    acc += weight(b) as u64;
                    if mine {
                        st = merge(st, run(b));
                    }
                }
                st
            },
            merge,
        );
        stats = merge(stats, s);
    }
    stats
}

/// Partners tested per round of the candidate filter in [`block`].
const FILTER: usize = 64;

/// The pairs of grains `lo..hi` (one block); `pairs`/`hist` start at pair `seg[lo]`,
/// `fs`/`ts` at grain `lo`. The loop over a grain's partners only tests the distance; the
/// contact law is out of line ([`touch`]): few listed pairs touch.
#[allow(clippy::too_many_arguments)]
fn block(
    js: &[u32],
    hist: &mut [V3],
    live: &mut [bool],
    seg: &[u32],
    g: Grains<'_>,
    fs: &mut [V3],
    ts: &mut [V3],
    (lo, hi): (usize, usize),
    law: &ContactLaw,
    dt: f64,
    update: bool,
) -> PairStats {
    let mut st = PairStats::default();
    let p0 = seg[lo] as usize;
    let n = g.x.len();
    assert!(g.radius.len() == n && seg.len() == n + 1 && hi <= n);
    let mut cand = [0u32; FILTER];
    for i in lo..hi {
        let (k0, k1) = (seg[i] as usize - p0, seg[i + 1] as usize - p0);
        if k0 == k1 {
            continue;
        }
        let (xi, ri) = (g.x[i], g.radius[i]);
        let jj = &js[k0..k1];
        // a tight filter over the partners (touching, or a history to clear), then the few
        // candidates out of line
        let mut c0 = 0;
        while c0 < jj.len() {
            let c1 = (c0 + FILTER).min(jj.len());
            let mut nc = 0usize;
            for k in c0..c1 {
                // SAFETY: every j of the list is below n (checked when the list is built:
                // `Neighbor::build_csr`), and n is the length of x and radius (asserted above);
                // nc <= k - c0 < FILTER
                let (xj, rj) = unsafe {
                    let j = *jj.get_unchecked(k) as usize;
                    (*g.x.get_unchecked(j), *g.radius.get_unchecked(j))
                };
                let d = sub(xi, xj);
                let rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                let radsum = ri + rj;
                unsafe { *cand.get_unchecked_mut(nc) = k as u32 };
                nc += usize::from((rsq < radsum * radsum) | live[k0 + k]);
            }
            for &k in &cand[..nc] {
                let k = k0 + k as usize;
                let j = js[k] as usize;
                let d = sub(xi, g.x[j]);
                let rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                let radsum = ri + g.radius[j];
                if rsq < radsum * radsum {
                    let delta = touch(i, j, d, rsq, &mut hist[k], g, fs, ts, lo, law, dt, update);
                    live[k] = true;
                    st.max_overlap = st.max_overlap.max(delta);
                    st.contacts += 1;
                } else {
                    // not touching: history zero (+0.0, as a plain store would leave it)
                    hist[k] = [0.0; 3];
                    live[k] = false;
                }
            }
            c0 = c1;
        }
    }
    st
}

/// One touching pair (i, j) with d = x_i - x_j, |d|^2 = rsq: evaluates the contact law,
/// adds the force and torques to both grains and returns the overlap.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn touch(
    i: usize,
    j: usize,
    d: V3,
    rsq: f64,
    xi: &mut V3,
    g: Grains<'_>,
    fs: &mut [V3],
    ts: &mut [V3],
    lo: usize,
    law: &ContactLaw,
    dt: f64,
    update: bool,
) -> f64 {
    let (ri, rj) = (g.radius[i], g.radius[j]);
    let radsum = ri + rj;
    let r = rsq.sqrt();
    let n = scale(d, 1.0 / r);
    let delta = radsum - r;
    let (mi, mj) = (g.mass[i], g.mass[j]);
    let geo = Geometry {
        n,
        delta,
        r_eff: ri * rj / radsum,
        m_eff: mi * mj / (mi + mj),
    };
    let vr = sub(g.v[i], g.v[j]);
    let wr = add(scale(g.omega[i], ri), scale(g.omega[j], rj));
    let cf = contact::evaluate(law, &geo, vr, wr, xi, dt, update);
    let (a, b) = (i - lo, j - lo);
    fs[a] = add(fs[a], cf.force);
    fs[b] = sub(fs[b], cf.force);
    ts[a] = add(ts[a], contact::torque(n, cf.tangential, ri - 0.5 * delta));
    ts[b] = add(ts[b], contact::torque(n, cf.tangential, rj - 0.5 * delta));
    delta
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
