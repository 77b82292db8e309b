//! The distance filter of the pair pass ([`super::pairs`]): for listed pairs (i, j), with
//! d = x_i - x_j, r^2 = (d_x^2 + d_y^2) + d_z^2 (summed as the contact law sums it) and
//! R = R_i + R_j,
//!
//! - a pair is a *candidate* when r^2 < R^2 (touching) or its history is live: the pass then
//!   runs its contact law or clears its history;
//! - at an inner-list build, a pair enters the inner list when r^2 < (R + skin_in)^2 or its
//!   history is live (every candidate is in it: R <= R + skin_in).
//!
//! The pass tests the pairs in chunks of [`CHUNK`]; a chunk gives the inner-list slots of its
//! candidates, in pair order. Two implementations of the same floating-point operations on the
//! same values: one pair at a time ([`chunk`]), and four pairs at a time (x86-64 with AVX2,
//! detected at run time: [`avx2::chunk`]), whose comparisons are those of the scalar loop lane
//! by lane (no fused multiply-add; `<` is false for NaN in both), so both select the same
//! pairs and write the same entries. `tests` checks it on random pairs with NaN positions and
//! live flags, and on pairs at the two distances within a few roundings.

use super::vec3::{sub, V3};

/// Pairs tested per chunk (the size of the candidate buffer).
pub const CHUNK: usize = 64;

/// What the filter reads: the grains' positions and radii, the pairs with their live flags
/// (those of the checked list at a build, of the inner list otherwise), the inner skin.
#[derive(Clone, Copy)]
pub struct Source<'a> {
    pub x: &'a [V3],
    pub radius: &'a [f64],
    /// The radius of every grain when all are the same, bit for bit ([`equal_radius`]): the
    /// four-lane loop then takes R = r + r without reading the radii (the same value).
    pub equal_radius: Option<f64>,
    pub ij: &'a [[u32; 2]],
    pub live: &'a [bool],
    pub skin_in: f64,
}

/// The inner list written at a build: per entry its pair's index in the checked list, the pair
/// and its live flag; `len` entries so far.
pub struct Inner<'a> {
    pub slot: &'a mut [u32],
    pub ij: &'a mut [[u32; 2]],
    pub live: &'a mut [bool],
    pub len: usize,
}

/// The radius of every grain when all have the same (bit for bit), else `None`.
pub fn equal_radius(radius: &[f64]) -> Option<f64> {
    let r0 = *radius.first()?;
    radius
        .iter()
        .all(|r| r.to_bits() == r0.to_bits())
        .then_some(r0)
}

impl Inner<'_> {
    /// No inner list (a pass that does not build it writes none).
    pub fn none() -> Self {
        Self {
            slot: &mut [],
            ij: &mut [],
            live: &mut [],
            len: 0,
        }
    }
}

/// The candidates of one chunk: their inner-list slots, the first `n` of `slot` (whose last
/// three entries are room for the four-lane loop's stores of four slots at a time).
pub struct Candidates {
    pub slot: [u32; CHUNK + 3],
    pub n: usize,
}

impl Default for Candidates {
    fn default() -> Self {
        Self {
            slot: [0; CHUNK + 3],
            n: 0,
        }
    }
}

/// Whether pair (i, j) is a candidate, and whether it belongs to the inner list.
///
/// # Safety
/// i and j are below the length of `s.x` and of `s.radius`.
#[inline(always)]
unsafe fn test(s: &Source<'_>, i: usize, j: usize, was: bool) -> (bool, bool) {
    let (x, r) = (s.x, s.radius);
    let d = sub(*x.get_unchecked(i), *x.get_unchecked(j));
    let radsum = *r.get_unchecked(i) + *r.get_unchecked(j);
    let rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let reach = radsum + s.skin_in;
    ((rsq < radsum * radsum) | was, (rsq < reach * reach) | was)
}

/// Record pair q (pair `p`, live flag `was`) as the tests found it: at a build (`BUILD`) it is
/// written to the inner list's entry `ni`, kept there (`ni` moves on) when `inner`; a
/// candidate's slot (its inner-list entry at a build, q otherwise) goes to `slot[nc]` (`nc`
/// moves on). Branch-free: the entries are written whatever the outcome, and the counts move
/// by the outcome.
///
/// # Safety
/// `out`'s arrays have more than `ni` entries (at a build), `slot` more than `nc`.
#[inline(always)]
unsafe fn record<const BUILD: bool>(
    (q, p, was): (usize, [u32; 2], bool),
    (cand, inner): (bool, bool),
    out: &mut Inner<'_>,
    slot: &mut [u32],
    (ni, nc): (&mut usize, &mut usize),
) {
    let s = if BUILD {
        *out.slot.get_unchecked_mut(*ni) = q as u32;
        *out.ij.get_unchecked_mut(*ni) = p;
        *out.live.get_unchecked_mut(*ni) = was;
        let s = *ni;
        *ni += usize::from(inner);
        s
    } else {
        q
    };
    *slot.get_unchecked_mut(*nc) = s as u32;
    *nc += usize::from(cand);
}

/// Pairs `q0..q1` (at most [`CHUNK`]) one at a time: their candidates into `c` (emptied
/// first), and at a build (`BUILD`) the inner list's entries into `out` (from `out.len` on).
///
/// # Safety
/// `q0 <= q1 <= ` the lengths of `s.ij` and `s.live`, `q1 - q0 <= CHUNK`; every pair
/// [i, j] of `s.ij[q0..q1]` has i < j < the length of `s.x` and of `s.radius` (the pair
/// list's invariant, asserted where it is built: `Neighbor::build_csr`; the inner list copies
/// its entries); at a build `out`'s arrays have at least `out.len + q1 - q0` entries.
#[inline(always)]
pub unsafe fn chunk<const BUILD: bool>(
    s: &Source<'_>,
    (q0, q1): (usize, usize),
    out: &mut Inner<'_>,
    c: &mut Candidates,
) {
    let (mut ni, mut nc) = (out.len, 0);
    one_at_a_time::<BUILD>(s, (q0, q1), out, &mut c.slot, (&mut ni, &mut nc));
    (out.len, c.n) = (ni, nc);
}

/// The loop of [`chunk`], its counts in `ni` and `nc` (kept in registers by the caller).
///
/// # Safety
/// As [`chunk`]'s, with `ni` for `out.len`, and `nc + q1 - q0 <= ` the length of `slot`.
#[inline(always)]
unsafe fn one_at_a_time<const BUILD: bool>(
    s: &Source<'_>,
    (q0, q1): (usize, usize),
    out: &mut Inner<'_>,
    slot: &mut [u32],
    (ni, nc): (&mut usize, &mut usize),
) {
    for q in q0..q1 {
        let (p, was) = (*s.ij.get_unchecked(q), *s.live.get_unchecked(q));
        let t = test(s, p[0] as usize, p[1] as usize, was);
        record::<BUILD>((q, p, was), t, out, slot, (&mut *ni, &mut *nc));
    }
}

/// Four pairs at a time (AVX2).
#[cfg(target_arch = "x86_64")]
pub mod avx2 {
    use super::{one_at_a_time, Candidates, Inner, Source, CHUNK};
    use std::arch::x86_64::*;

    /// Per 4-bit mask: the positions of its set bits in order (zeros after them), and how
    /// many there are.
    const COMPRESS: [([u32; 4], usize); 16] = {
        let mut t = [([0; 4], 0); 16];
        let mut m = 0;
        while m < 16 {
            let (mut k, mut n) = (0, 0);
            while k < 4 {
                if m >> k & 1 == 1 {
                    t[m].0[n] = k as u32;
                    n += 1;
                }
                k += 1;
            }
            t[m].1 = n;
            m += 1;
        }
        t
    };

    /// Per 4-bit mask: the 32-bit lanes that gather its kept pairs ([u32; 2] each, at the set
    /// bits' positions) to the front of eight.
    const PAIRS: [[i32; 8]; 16] = {
        let mut t = [[0; 8]; 16];
        let mut m = 0;
        while m < 16 {
            let mut r = 0;
            while r < COMPRESS[m].1 {
                let a = COMPRESS[m].0[r] as i32;
                t[m][2 * r] = 2 * a;
                t[m][2 * r + 1] = 2 * a + 1;
                r += 1;
            }
            m += 1;
        }
        t
    };

    /// `EXTRACT[keep][m]`: the bits of m at the set bits of `keep`, moved to the front in
    /// order (which of the kept entries have m's bit).
    const EXTRACT: [[u8; 16]; 16] = {
        let mut t = [[0; 16]; 16];
        let mut keep = 0;
        while keep < 16 {
            let mut m = 0;
            while m < 16 {
                let mut r = 0;
                while r < COMPRESS[keep].1 {
                    let a = COMPRESS[keep].0[r];
                    t[keep][m] |= ((m >> a & 1) << r) as u8;
                    r += 1;
                }
                m += 1;
            }
            keep += 1;
        }
        t
    };

    /// Per 4-bit mask: four bytes, byte k 1 where bit k is set (four bools).
    const BYTES: [u32; 16] = {
        let mut t = [0; 16];
        let mut m = 0;
        while m < 16 {
            let mut k = 0;
            while k < 4 {
                t[m] |= ((m as u32 >> k) & 1) << (8 * k);
                k += 1;
            }
            m += 1;
        }
        t
    };

    /// The live flags of pairs q..q + 4 as the bits 0..3 of a mask (a bool is 0 or 1: the
    /// four bytes' low bits gathered by one multiplication, whose partial products do not
    /// overlap).
    ///
    /// # Safety
    /// q + 4 <= the length of `live`.
    #[inline(always)]
    unsafe fn live_bits(live: &[bool], q: usize) -> u32 {
        let w = u32::from_le_bytes(std::array::from_fn(|k| *live.get_unchecked(q + k) as u8));
        (w.wrapping_mul(0x0102_0408) >> 24) & 0xf
    }

    /// The candidate, inner-list and live masks of pairs q..q + 4 (bit k for pair q + k); with
    /// `EQUAL`, R = `radsum` for all (every grain's radius the same).
    ///
    /// # Safety
    /// As [`super::chunk`]'s for pairs q..q + 4.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn masks<const EQUAL: bool>(
        s: &Source<'_>,
        q: usize,
        radsum: __m256d,
    ) -> (u32, u32, u32) {
        let p: [[u32; 2]; 4] = std::array::from_fn(|k| *s.ij.get_unchecked(q + k));
        let xp = s.x.as_ptr() as *const f64;
        let three = _mm256_set_epi64x(0, -1, -1, -1);
        // i < j < N: grain i + 1 exists, so the 32 bytes from x_i (x_i and the first double
        // of x_(i+1)) lie in x; the masked load reads the three doubles of x_j only
        let d: [__m256d; 4] = std::array::from_fn(|k| {
            let [i, j] = p[k].map(|g| 3 * g as usize);
            _mm256_sub_pd(
                _mm256_loadu_pd(xp.add(i)),
                _mm256_maskload_pd(xp.add(j), three),
            )
        });
        // (d_x, d_y, d_z, -) of each pair to d_x, d_y, d_z of the four
        let (t0, t1) = (
            _mm256_unpacklo_pd(d[0], d[1]),
            _mm256_unpackhi_pd(d[0], d[1]),
        );
        let (t2, t3) = (
            _mm256_unpacklo_pd(d[2], d[3]),
            _mm256_unpackhi_pd(d[2], d[3]),
        );
        let dx = _mm256_permute2f128_pd::<0x20>(t0, t2);
        let dy = _mm256_permute2f128_pd::<0x20>(t1, t3);
        let dz = _mm256_permute2f128_pd::<0x31>(t0, t2);
        let rsq = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
            _mm256_mul_pd(dz, dz),
        );
        let r = |k: usize| {
            let [i, j] = p[k].map(|g| g as usize);
            *s.radius.get_unchecked(i) + *s.radius.get_unchecked(j)
        };
        let radsum = if EQUAL {
            radsum
        } else {
            _mm256_set_pd(r(3), r(2), r(1), r(0))
        };
        let reach = _mm256_add_pd(radsum, _mm256_set1_pd(s.skin_in));
        let below = |a: __m256d| {
            _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(rsq, _mm256_mul_pd(a, a))) as u32
        };
        let was = live_bits(s.live, q);
        (below(radsum) | was, below(reach) | was, was)
    }

    /// [`super::chunk`], four pairs at a time (the last `(q1 - q0) % 4` one at a time). The
    /// outcomes of four pairs are written at once, compacted by tables of the 16 masks: four
    /// slots, inner-list entries, pairs and live flags are stored where the next kept entry
    /// goes, and the counts move by the number kept (the entries past them are written over
    /// by the next four or lie past the list's end). A build writes up to three entries past
    /// its kept ones, within `out` (each pair adds at most one entry).
    ///
    /// # Safety
    /// As [`super::chunk`]'s, and the CPU has AVX2.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub unsafe fn chunk<const BUILD: bool>(
        s: &Source<'_>,
        (q0, q1): (usize, usize),
        out: &mut Inner<'_>,
        c: &mut Candidates,
    ) {
        match s.equal_radius {
            Some(r) => fours::<BUILD, true>(s, (q0, q1), out, c, _mm256_set1_pd(r + r)),
            None => fours::<BUILD, false>(s, (q0, q1), out, c, _mm256_setzero_pd()),
        }
    }

    /// [`chunk`] for every grain's radius the same (`EQUAL`, R = `radsum`) or not.
    ///
    /// # Safety
    /// As [`chunk`]'s.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn fours<const BUILD: bool, const EQUAL: bool>(
        s: &Source<'_>,
        (q0, q1): (usize, usize),
        out: &mut Inner<'_>,
        c: &mut Candidates,
        radsum: __m256d,
    ) {
        debug_assert!(q1 - q0 <= CHUNK);
        let (mut ni, mut nc) = (out.len, 0);
        let mut q = q0;
        while q + 4 <= q1 {
            let (cand, inner, was) = masks::<EQUAL>(s, q, radsum);
            if BUILD {
                // the kept entries, four stored at once (ni + 4 <= out.len + q1 - q0): their
                // pairs' indices q + k, the pairs and their live flags; the candidates' slots
                // are their places among them (every candidate is kept)
                let (at, kept) = COMPRESS[inner as usize];
                let at = _mm_loadu_si128(at.as_ptr() as *const __m128i);
                let slots = _mm_add_epi32(_mm_set1_epi32(q as i32), at);
                _mm_storeu_si128(out.slot.as_mut_ptr().add(ni) as *mut __m128i, slots);
                let pairs = _mm256_loadu_si256(s.ij.as_ptr().add(q) as *const __m256i);
                let lanes = _mm256_loadu_si256(PAIRS[inner as usize].as_ptr() as *const __m256i);
                let kept_pairs = _mm256_permutevar8x32_epi32(pairs, lanes);
                _mm256_storeu_si256(out.ij.as_mut_ptr().add(ni) as *mut __m256i, kept_pairs);
                let live = BYTES[EXTRACT[inner as usize][was as usize] as usize];
                // bytes 0 and 1 only: valid bools
                (out.live.as_mut_ptr().add(ni) as *mut u32).write_unaligned(live);
                let (at, n) = COMPRESS[EXTRACT[inner as usize][cand as usize] as usize];
                let at = _mm_loadu_si128(at.as_ptr() as *const __m128i);
                let slots = _mm_add_epi32(_mm_set1_epi32(ni as i32), at);
                _mm_storeu_si128(c.slot.as_mut_ptr().add(nc) as *mut __m128i, slots);
                nc += n;
                ni += kept;
            } else {
                // the candidates' slots q + k, four stored at once (nc + 4 <= CHUNK + 3)
                let (at, n) = COMPRESS[cand as usize];
                let slots = _mm_add_epi32(
                    _mm_set1_epi32(q as i32),
                    _mm_loadu_si128(at.as_ptr() as *const __m128i),
                );
                _mm_storeu_si128(c.slot.as_mut_ptr().add(nc) as *mut __m128i, slots);
                nc += n;
            }
            q += 4;
        }
        one_at_a_time::<BUILD>(s, (q, q1), out, &mut c.slot, (&mut ni, &mut nc));
        (out.len, c.n) = (ni, nc);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Both implementations select the same candidates and write the same inner list, at a
    /// build and from an inner list, on random close pairs (about half touching, a third
    /// live, some positions NaN), chunk lengths 0..CHUNK with every remainder mod 4.
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn four_at_a_time_selects_what_one_at_a_time_does() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        // 300 grains at random, and 300 pairs of grains 300 + 2k, 301 + 2k on the edge: at
        // R or R + skin_in within a few rounding errors
        let (n, edges, skin_in) = (300, 300, 0.0004);
        let total = n + 2 * edges;
        let mut x: Vec<V3> = (0..total)
            .map(|_| std::array::from_fn(|_| rng.random_range(0.0..0.006)))
            .collect();
        for k in (0..n).step_by(37) {
            x[k][k % 3] = f64::NAN;
        }
        let uneven: Vec<f64> = (0..total)
            .map(|_| rng.random_range(0.0008..0.0012))
            .collect();
        let even = vec![0.001; total];
        let mut ij = Vec::new();
        while ij.len() < 4000 {
            let (a, b) = (rng.random_range(0..n as u32), rng.random_range(0..n as u32));
            if a != b {
                ij.push([a.min(b), a.max(b)]);
            }
        }
        for k in 0..edges {
            let a = (n + 2 * k) as u32;
            ij.insert(rng.random_range(0..ij.len()), [a, a + 1]);
        }
        // the last grain in some pairs (its x ends the array)
        ij[7] = [3, total as u32 - 1];
        let live: Vec<bool> = (0..ij.len()).map(|_| rng.random_bool(0.3)).collect();
        for radius in [&uneven, &even] {
            for k in 0..edges {
                let (a, b) = (n + 2 * k, n + 2 * k + 1);
                let u: V3 = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                let norm = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
                let e = 2e-16 * (k % 5) as f64 - 4e-16;
                let skin = if k % 2 == 0 { 0.0 } else { skin_in };
                let dist = (radius[a] + radius[b] + skin) * (1.0 + e) / norm;
                x[b] = std::array::from_fn(|c| x[a][c] + u[c] * dist);
            }
            let s = Source {
                x: &x,
                radius,
                equal_radius: equal_radius(radius),
                ij: &ij,
                live: &live,
                skin_in,
            };
            let (mut touching, mut kept) = (0, 0);
            let mut q0 = 0;
            for len in (0..=CHUNK).cycle() {
                let q1 = (q0 + len).min(ij.len());
                let run = |lanes: bool, build: bool| {
                    let m = q1 - q0;
                    let (mut slot, mut pij) = (vec![0; m], vec![[0; 2]; m]);
                    let mut plive = vec![false; m];
                    let mut out = Inner {
                        slot: &mut slot,
                        ij: &mut pij,
                        live: &mut plive,
                        len: 0,
                    };
                    let mut c = Candidates::default();
                    // SAFETY: every pair has i < j < n, the chunk has at most CHUNK pairs and
                    // `out` one entry per pair; the test returned above without AVX2.
                    unsafe {
                        match (lanes, build) {
                            (false, false) => chunk::<false>(&s, (q0, q1), &mut out, &mut c),
                            (false, true) => chunk::<true>(&s, (q0, q1), &mut out, &mut c),
                            (true, false) => avx2::chunk::<false>(&s, (q0, q1), &mut out, &mut c),
                            (true, true) => avx2::chunk::<true>(&s, (q0, q1), &mut out, &mut c),
                        }
                    }
                    let k = out.len;
                    let cand = c.slot[..c.n].to_vec();
                    (
                        cand,
                        slot[..k].to_vec(),
                        pij[..k].to_vec(),
                        plive[..k].to_vec(),
                    )
                };
                for build in [false, true] {
                    let (a, b) = (run(false, build), run(true, build));
                    assert_eq!(a, b, "pairs {q0}..{q1}, build {build}");
                    if build {
                        touching += a.0.len();
                        kept += a.1.len();
                    }
                }
                q0 = q1;
                if q0 == ij.len() {
                    break;
                }
            }
            // the data reach every outcome
            let outcomes = touching > 1000 && kept > touching && kept < ij.len();
            assert!(outcomes, "{touching} candidates, {kept} kept");
        }
        assert!(equal_radius(&even) == Some(0.001) && equal_radius(&uneven).is_none());
    }
}
