//! The streaming loop of the per-grain pass ([`super::grains`], steps 1, 3 and 4 without the
//! walls): for each grain
//!
//! - gravity F_z += m g_eff (when `FINAL`),
//! - the final half kick of step n (when `FINAL` and `kick`) and the initial half kick of step
//!   n + 1: v += (dt/2) F/m, w += (dt/2) T/I, twice as two separate additions
//!   ([`integrate::kick`]),
//! - the drift x_(n+1) = x_n + dt v_(n+1/2), in place, and F and T zeroed for the next pair
//!   pass,
//! - the skin tests !(|x_(n+1) - x_ref|^2 <= skin^2/4) (true for NaN too) and
//!   |x_(n+1) - x_in|^2 > skin_in^2/4, the squares summed as (d_x^2 + d_y^2) + d_z^2.
//!
//! The loop is bound by the bytes it moves between the caches (a grain's x, v, w, F, T, its
//! factors and its two reference positions: 312 bytes, read and written back at ~30 bytes
//! per cycle here), so it moves fewer where it can without changing an operation: a grain
//! whose flag in `loaded` is 0 has F = T = +0 (most grains touch nothing), which the loop
//! then neither reads nor writes back; the vector loops do not write back the w of a group
//! of such grains either (a zero torque leaves it as it is, bit for bit, but for a -0
//! component, which becomes +0: they store w only then). A bed of equal spheres has one mass
//! and one pair of factors for all ([`Factors::All`]), and while the inner test implies the
//! outer one ([`Consts::outer_implied`]) the vector loops read x_ref only for a group with a
//! grain beyond skin_in/2. Either way the operations are the same, on the same
//! values, and the flags are those of both tests on every grain, so the bits are.
//!
//! Three implementations of the same floating-point operations in the same order: a scalar
//! loop, and (x86-64, detected at run time) four grains at a time with AVX2 or eight with
//! AVX-512F on the array-of-structures layout as it is, 12 or 24 doubles = three 256- or
//! 512-bit registers per array. No fused multiply-add is used (that would round once instead
//! of twice), so the three give the same bits; `tests` checks it on random data with NaN and
//! infinities, and `tests/dem_bits.rs` checks the whole engine against the reference run.

use super::integrate;
use super::vec3::V3;

/// The constants of the loop.
#[derive(Clone, Copy)]
pub struct Consts {
    pub g_eff: f64,
    pub kick: bool,
    pub dt: f64,
    pub skin_limit: f64,
    pub inner_limit: f64,
    /// Every grain that passes the inner test, |x_(n+1) - x_in|^2 <= skin_in^2/4, passes the
    /// outer one ([`super::neighbor::Neighbor::outer_implied`]): the vector loops then read
    /// x_ref only for a group with a grain beyond skin_in/2 (or NaN), and the flags
    /// are those of both tests on every grain.
    pub outer_implied: bool,
    /// Eight grains at a time where the CPU has AVX-512F (else four with AVX2, else one).
    pub eight_lanes: bool,
}

/// The mass m and the half-kick factors [(dt/2)/m, (dt/2)/I] ([`integrate::coefficients`])
/// of the grains: one of each per grain, or the same for all (a bed of equal spheres, whose
/// values are then read once instead of once per grain).
#[derive(Clone, Copy)]
pub enum Factors<'a> {
    Each {
        coef: &'a [[f64; 2]],
        mass: &'a [f64],
    },
    All {
        coef: [f64; 2],
        mass: f64,
    },
}

impl Factors<'_> {
    /// The factors and the mass of grain i.
    #[inline(always)]
    fn at(&self, i: usize) -> ([f64; 2], f64) {
        match *self {
            Factors::Each { coef, mass } => (coef[i], mass[i]),
            Factors::All { coef, mass } => (coef, mass),
        }
    }
}

/// The arrays of one range (all of one length): the state x, v, w, F, T, updated in place to
/// the next step's (F and T zeroed), and the reference positions of the two lists.
pub struct Arrays<'a> {
    pub x: &'a mut [V3],
    pub v: &'a mut [V3],
    pub w: &'a mut [V3],
    pub f: &'a mut [V3],
    pub t: &'a mut [V3],
    /// Per grain: 0 promises F = T = +0 (so the loop neither reads nor writes them), any other
    /// value that they may be anything; the loop leaves every flag 0.
    pub loaded: &'a mut [u8],
    pub factors: Factors<'a>,
    pub x_ref: &'a [V3],
    pub x_in: &'a [V3],
}

impl Arrays<'_> {
    /// The number of grains; panics unless every array has it.
    fn len(&self) -> usize {
        let n = self.x.len();
        let factors = match self.factors {
            Factors::Each { coef, mass } => [coef.len(), mass.len()],
            Factors::All { .. } => [n; 2],
        };
        let lens = [
            self.v.len(),
            self.w.len(),
            self.f.len(),
            self.t.len(),
            self.loaded.len(),
            self.x_ref.len(),
            self.x_in.len(),
            factors[0],
            factors[1],
        ];
        assert!(lens.iter().all(|&l| l == n), "arrays of unequal length");
        n
    }
}

/// Run the loop over all grains of `a`; returns (moved, inner_moved). Uses AVX-512F
/// ([`Consts::eight_lanes`]) or AVX2 where the CPU has it.
pub fn run<const FINAL: bool>(c: Consts, a: Arrays<'_>) -> (bool, bool) {
    #[cfg(target_arch = "x86_64")]
    if c.eight_lanes && avx512::available() {
        // SAFETY: the CPU has AVX-512F (checked just above).
        return unsafe { avx512::run::<FINAL>(c, a) };
    }
    #[cfg(target_arch = "x86_64")]
    if avx2::available() {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { avx2::run::<FINAL>(c, a) };
    }
    scalar::<FINAL>(c, a, 0)
}

/// The scalar loop over grains `from..`.
pub fn scalar<const FINAL: bool>(c: Consts, a: Arrays<'_>, from: usize) -> (bool, bool) {
    let n = a.len();
    let (mut moved, mut inner_moved) = (false, false);
    for i in from..n {
        let xi = a.x[i];
        let (mut vi, mut wi) = (a.v[i], a.w[i]);
        let loaded = a.loaded[i] != 0;
        let (mut fi, ti) = if loaded {
            (a.f[i], a.t[i])
        } else {
            ([0.0; 3], [0.0; 3])
        };
        let (coef, mass) = a.factors.at(i);
        if FINAL {
            fi[2] += mass * c.g_eff;
            if c.kick {
                integrate::kick(&mut vi, &mut wi, fi, ti, coef);
            }
        }
        integrate::kick(&mut vi, &mut wi, fi, ti, coef);
        let xn = [
            xi[0] + c.dt * vi[0],
            xi[1] + c.dt * vi[1],
            xi[2] + c.dt * vi[2],
        ];
        a.x[i] = xn;
        a.v[i] = vi;
        a.w[i] = wi;
        if loaded {
            a.f[i] = [0.0; 3];
            a.t[i] = [0.0; 3];
            a.loaded[i] = 0;
        }
        let (xr, xq) = (a.x_ref[i], a.x_in[i]);
        let d = [xn[0] - xr[0], xn[1] - xr[1], xn[2] - xr[2]];
        // NaN (a non-finite x_n, v or F) fails the test too
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let out = !(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= c.skin_limit);
        moved |= out;
        let e = [xn[0] - xq[0], xn[1] - xq[1], xn[2] - xq[2]];
        inner_moved |= e[0] * e[0] + e[1] * e[1] + e[2] * e[2] > c.inner_limit;
    }
    (moved, inner_moved)
}

/// The vector loop over lanes of any width: expanded in [`avx2`] (four grains a pass) and
/// [`avx512`] (eight) with the target feature `$feature`, each of which defines the group of
/// `W` grains' vectors `Group` (three registers `R` per array: `load`, `store`, `add_scaled`,
/// `changed`, `dist2`), the per-grain spread of a register (`spread`), the mask type `M` and
/// the operations `splat`, `zero`, `mul`, `loadu`, `storeu` (tests), `factors`, `add_z`,
/// `outside`, `beyond`, `none`, `or`, `any`, `available`, and `Flags`, the word of `W`
/// `loaded` flags.
macro_rules! lane_drift {
    ($feature:literal) => {
        /// The loop `W` grains at a time, the remainder by [`scalar`].
        #[target_feature(enable = $feature)]
        pub unsafe fn run<const FINAL: bool>(c: Consts, a: Arrays<'_>) -> (bool, bool) {
            match a.factors {
                Factors::All { .. } => with::<FINAL, true>(c, a),
                Factors::Each { .. } => with::<FINAL, false>(c, a),
            }
        }

        /// [`run`] for factors given once (`EQUAL`) or per grain, each its own loop.
        #[target_feature(enable = $feature)]
        unsafe fn with<const FINAL: bool, const EQUAL: bool>(
            c: Consts,
            a: Arrays<'_>,
        ) -> (bool, bool) {
            let n = a.len();
            let zeros = Group([zero(); 3]);
            let (g, dt) = (splat(c.g_eff), splat(c.dt));
            let (skin, inner) = (splat(c.skin_limit), splat(c.inner_limit));
            let (mut moved, mut inner_moved) = (none(), none());
            let nw = n / W * W;
            let mut i = 0;
            // the factors of equal grains, spread once ([c c c c] spread is itself), or the
            // arrays of the factors of each
            let (once, each) = match a.factors {
                Factors::All { coef, mass } => ((coef, mass), ([].as_slice(), [].as_slice())),
                Factors::Each { coef, mass } => (([0.0; 2], 0.0), (coef, mass)),
            };
            let (cv_once, cw_once) = (splat(once.0[0]), splat(once.0[1]));
            let mg_once = mul(splat(once.1), g);
            while i < nw {
                let (cv, cw, mg) = match EQUAL {
                    true => ([cv_once; 3], [cw_once; 3], [mg_once; 3]),
                    false => {
                        let (coef, mass) = each;
                        let (cv, cw) = factors(coef.as_ptr().add(i) as *const f64);
                        let mg = if FINAL {
                            spread(mul(loadu(mass.as_ptr().add(i)), g))
                        } else {
                            [zero(); 3]
                        };
                        (spread(cv), spread(cw), mg)
                    }
                };
                let (x, mut v, w0) = (load(a.x, i), load(a.v, i), load(a.w, i));
                let mut w = w0;
                // the grains' flags as one word: 0 when none has a force or torque
                let flags = a.loaded.as_mut_ptr().add(i) as *mut Flags;
                let loaded = flags.read_unaligned() != 0;
                let (mut f, t) = if loaded {
                    (load(a.f, i), load(a.t, i))
                } else {
                    (zeros, zeros)
                };
                if FINAL {
                    f = add_z(f, mg);
                    if c.kick {
                        v = add_scaled(v, cv, f);
                        w = add_scaled(w, cw, t);
                    }
                }
                v = add_scaled(v, cv, f);
                w = add_scaled(w, cw, t);
                let xn = add_scaled(x, [dt; 3], v);
                store(a.x, i, xn);
                store(a.v, i, v);
                if loaded {
                    store(a.w, i, w);
                    store(a.f, i, zeros);
                    store(a.t, i, zeros);
                    flags.write_unaligned(0);
                } else if changed(w, w0) {
                    // T = 0: w + c 0 is w itself, bit for bit, unless a component is -0
                    // (which becomes +0): only then is there anything to store
                    store(a.w, i, w);
                }
                // !(d2 <= skin) is true for NaN; d2 > inner is false for NaN
                let d_in = dist2(xn, load(a.x_in, i));
                let both = !c.outer_implied || any(outside(d_in, inner));
                if both {
                    moved = or(moved, outside(dist2(xn, load(a.x_ref, i)), skin));
                    inner_moved = or(inner_moved, beyond(d_in, inner));
                }
                i += W;
            }
            let (m, q) = scalar::<FINAL>(c, a, nw);
            (m || any(moved), q || any(inner_moved))
        }

        #[cfg(test)]
        mod tests {
            use super::*;

            /// The squared distances of the loop are the scalar (d_x^2 + d_y^2) + d_z^2 bit for
            /// bit, each grain in its own lane (grains for which another order of the sum gives
            /// other bits).
            #[test]
            fn squared_distances_are_summed_in_the_scalar_order() {
                if !available() {
                    return;
                }
                use rand::{Rng, SeedableRng};
                let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
                let (mut a, mut b) = (Vec::new(), Vec::new());
                while a.len() < W {
                    let p: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                    let q: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                    let d: [f64; 3] = std::array::from_fn(|c| p[c] - q[c]);
                    let s = d.map(|e| e * e);
                    let one = s[0] + s[1] + s[2];
                    if one.to_bits() != (s[0] + (s[1] + s[2])).to_bits()
                        && one.to_bits() != ((s[0] + s[2]) + s[1]).to_bits()
                    {
                        a.push(p);
                        b.push(q);
                    }
                }
                let mut out = [0.0; W];
                // SAFETY: the CPU's features checked above; a and b hold W grains each.
                unsafe {
                    #[target_feature(enable = $feature)]
                    unsafe fn go(a: &[[f64; 3]], b: &[[f64; 3]], out: &mut [f64; W]) {
                        storeu(out.as_mut_ptr(), dist2(load(a, 0), load(b, 0)));
                    }
                    go(&a, &b, &mut out);
                }
                for k in 0..W {
                    let d: [f64; 3] = std::array::from_fn(|c| a[k][c] - b[k][c]);
                    let want = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                    assert_eq!(out[k].to_bits(), want.to_bits(), "grain {k}");
                }
            }
        }
    };
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{scalar, Arrays, Consts, Factors};
    use std::arch::x86_64::*;

    /// `_mm256_permute4x64_pd` immediates: lane k of the result is source lane s_k, the
    /// immediate sum_k s_k 4^k.
    const fn perm(s: [i32; 4]) -> i32 {
        s[0] | (s[1] << 2) | (s[2] << 4) | (s[3] << 6)
    }
    /// Four per-grain values [c0 c1 c2 c3] spread over the x, y, z slots of the three
    /// registers of four grains: [c0 c0 c0 c1], [c1 c1 c2 c2], [c2 c3 c3 c3].
    const SPREAD: [i32; 3] = [perm([0, 0, 0, 1]), perm([1, 1, 2, 2]), perm([2, 3, 3, 3])];

    /// Three registers of four grains' vectors, A = [x0 y0 z0 x1], B = [y1 z1 x2 y2],
    /// C = [z2 x3 y3 z3].
    #[derive(Clone, Copy)]
    struct Group([__m256d; 3]);

    #[inline(always)]
    unsafe fn load(s: &[[f64; 3]], i: usize) -> Group {
        let p = s.as_ptr().add(i) as *const f64;
        Group([
            _mm256_loadu_pd(p),
            _mm256_loadu_pd(p.add(4)),
            _mm256_loadu_pd(p.add(8)),
        ])
    }

    #[inline(always)]
    unsafe fn store(s: &mut [[f64; 3]], i: usize, v: Group) {
        let p = s.as_mut_ptr().add(i) as *mut f64;
        _mm256_storeu_pd(p, v.0[0]);
        _mm256_storeu_pd(p.add(4), v.0[1]);
        _mm256_storeu_pd(p.add(8), v.0[2]);
    }

    /// a + c b with c per grain (spread), as the scalar a + c * b.
    #[inline(always)]
    unsafe fn add_scaled(a: Group, c: [__m256d; 3], b: Group) -> Group {
        Group(std::array::from_fn(|k| {
            _mm256_add_pd(a.0[k], _mm256_mul_pd(c[k], b.0[k]))
        }))
    }

    #[inline(always)]
    unsafe fn spread(c: __m256d) -> [__m256d; 3] {
        [
            _mm256_permute4x64_pd::<{ SPREAD[0] }>(c),
            _mm256_permute4x64_pd::<{ SPREAD[1] }>(c),
            _mm256_permute4x64_pd::<{ SPREAD[2] }>(c),
        ]
    }

    /// Whether any bit of a differs from b.
    #[inline(always)]
    unsafe fn changed(a: Group, b: Group) -> bool {
        let x =
            |k: usize| _mm256_xor_si256(_mm256_castpd_si256(a.0[k]), _mm256_castpd_si256(b.0[k]));
        let any = _mm256_or_si256(_mm256_or_si256(x(0), x(1)), x(2));
        _mm256_testz_si256(any, any) == 0
    }

    /// |a - b|^2 of the four grains, each as (d_x^2 + d_y^2) + d_z^2.
    #[inline(always)]
    unsafe fn dist2(a: Group, b: Group) -> __m256d {
        let s: [__m256d; 3] = std::array::from_fn(|k| {
            let d = _mm256_sub_pd(a.0[k], b.0[k]);
            _mm256_mul_pd(d, d)
        });
        let [p, q, r] = s;
        // x: [A0 A3 B2 C1], y: [A1 B0 B3 C2], z: [A2 B1 C0 C3]
        let x = _mm256_permute4x64_pd::<{ perm([0, 3, 2, 1]) }>(_mm256_blend_pd::<0b0010>(
            _mm256_blend_pd::<0b0100>(p, q),
            r,
        ));
        let y = _mm256_permute4x64_pd::<{ perm([1, 0, 3, 2]) }>(_mm256_blend_pd::<0b0100>(
            _mm256_blend_pd::<0b1001>(p, q),
            r,
        ));
        let z = _mm256_permute4x64_pd::<{ perm([2, 1, 0, 3]) }>(_mm256_blend_pd::<0b1001>(
            _mm256_blend_pd::<0b0010>(p, q),
            r,
        ));
        _mm256_add_pd(_mm256_add_pd(x, y), z)
    }

    /// The grains of one pass of the loop.
    const W: usize = 4;
    type R = __m256d;
    /// A mask per grain (all ones where set).
    type M = __m256d;
    /// The grains' `loaded` flags as one word.
    type Flags = u32;

    #[inline(always)]
    unsafe fn splat(a: f64) -> R {
        _mm256_set1_pd(a)
    }
    #[inline(always)]
    unsafe fn zero() -> R {
        _mm256_setzero_pd()
    }
    #[inline(always)]
    unsafe fn mul(a: R, b: R) -> R {
        _mm256_mul_pd(a, b)
    }
    #[inline(always)]
    unsafe fn loadu(p: *const f64) -> R {
        _mm256_loadu_pd(p)
    }
    #[cfg(test)]
    #[inline(always)]
    unsafe fn storeu(p: *mut f64, v: R) {
        _mm256_storeu_pd(p, v)
    }
    /// [dtfm dtirot] of four grains at p -> [dtfm0..3], [dtirot0..3].
    #[inline(always)]
    unsafe fn factors(p: *const f64) -> (R, R) {
        let (a, b) = (_mm256_loadu_pd(p), _mm256_loadu_pd(p.add(4)));
        (
            _mm256_permute4x64_pd::<{ perm([0, 2, 1, 3]) }>(_mm256_unpacklo_pd(a, b)),
            _mm256_permute4x64_pd::<{ perm([0, 2, 1, 3]) }>(_mm256_unpackhi_pd(a, b)),
        )
    }
    /// F_z += m g: the z slots are A2, B1, C0 and C3.
    #[inline(always)]
    unsafe fn add_z(f: Group, mg: [R; 3]) -> Group {
        Group([
            _mm256_blend_pd::<0b0100>(f.0[0], _mm256_add_pd(f.0[0], mg[0])),
            _mm256_blend_pd::<0b0010>(f.0[1], _mm256_add_pd(f.0[1], mg[1])),
            _mm256_blend_pd::<0b1001>(f.0[2], _mm256_add_pd(f.0[2], mg[2])),
        ])
    }
    /// !(d <= limit): true for NaN.
    #[inline(always)]
    unsafe fn outside(d: R, limit: R) -> M {
        _mm256_cmp_pd::<_CMP_NLE_UQ>(d, limit)
    }
    /// d > limit: false for NaN.
    #[inline(always)]
    unsafe fn beyond(d: R, limit: R) -> M {
        _mm256_cmp_pd::<_CMP_GT_OQ>(d, limit)
    }
    #[inline(always)]
    unsafe fn none() -> M {
        _mm256_setzero_pd()
    }
    #[inline(always)]
    unsafe fn or(a: M, b: M) -> M {
        _mm256_or_pd(a, b)
    }
    #[inline(always)]
    unsafe fn any(m: M) -> bool {
        _mm256_movemask_pd(m) != 0
    }

    /// Whether the CPU has the instructions of this loop.
    pub fn available() -> bool {
        std::arch::is_x86_feature_detected!("avx2")
    }

    lane_drift!("avx2");
}

/// The loop eight grains at a time (x86-64 with AVX-512F), the same operations as
/// [`avx2`] and [`scalar`] on 24 doubles = three 512-bit registers per array: half the
/// instructions of the four-lane loop for the same bytes.
#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{scalar, Arrays, Consts, Factors};
    use std::arch::x86_64::*;

    /// Three registers of eight grains' vectors: A = [x0 y0 z0 x1 y1 z1 x2 y2],
    /// B = [z2 x3 y3 z3 x4 y4 z4 x5], C = [y5 z5 x6 y6 z6 x7 y7 z7].
    #[derive(Clone, Copy)]
    struct Group([__m512d; 3]);

    /// Lanes of A, B, C that hold a z component.
    const Z_SLOTS: [__mmask8; 3] = [0b0010_0100, 0b0100_1001, 0b1001_0010];

    #[inline(always)]
    unsafe fn load(s: &[[f64; 3]], i: usize) -> Group {
        let p = s.as_ptr().add(i) as *const f64;
        Group([
            _mm512_loadu_pd(p),
            _mm512_loadu_pd(p.add(8)),
            _mm512_loadu_pd(p.add(16)),
        ])
    }

    #[inline(always)]
    unsafe fn store(s: &mut [[f64; 3]], i: usize, v: Group) {
        let p = s.as_mut_ptr().add(i) as *mut f64;
        _mm512_storeu_pd(p, v.0[0]);
        _mm512_storeu_pd(p.add(8), v.0[1]);
        _mm512_storeu_pd(p.add(16), v.0[2]);
    }

    /// a + c b with c per grain (spread), as the scalar a + c * b.
    #[inline(always)]
    unsafe fn add_scaled(a: Group, c: [__m512d; 3], b: Group) -> Group {
        Group(std::array::from_fn(|k| {
            _mm512_add_pd(a.0[k], _mm512_mul_pd(c[k], b.0[k]))
        }))
    }

    /// Eight per-grain values [c0 .. c7] spread over the x, y, z slots of the three registers:
    /// [c0 c0 c0 c1 c1 c1 c2 c2], [c2 c3 c3 c3 c4 c4 c4 c5], [c5 c5 c6 c6 c6 c7 c7 c7].
    #[inline(always)]
    unsafe fn spread(c: __m512d) -> [__m512d; 3] {
        [
            _mm512_permutexvar_pd(_mm512_setr_epi64(0, 0, 0, 1, 1, 1, 2, 2), c),
            _mm512_permutexvar_pd(_mm512_setr_epi64(2, 3, 3, 3, 4, 4, 4, 5), c),
            _mm512_permutexvar_pd(_mm512_setr_epi64(5, 5, 6, 6, 6, 7, 7, 7), c),
        ]
    }

    /// Whether any bit of a differs from b.
    #[inline(always)]
    unsafe fn changed(a: Group, b: Group) -> bool {
        let x =
            |k: usize| _mm512_xor_si512(_mm512_castpd_si512(a.0[k]), _mm512_castpd_si512(b.0[k]));
        let any = _mm512_or_si512(_mm512_or_si512(x(0), x(1)), x(2));
        _mm512_test_epi64_mask(any, any) != 0
    }

    /// |a - b|^2 of the eight grains, each as (d_x^2 + d_y^2) + d_z^2: the squares' x, y and z
    /// components gathered from A and B (one two-source permutation), then C.
    #[inline(always)]
    unsafe fn dist2(a: Group, b: Group) -> __m512d {
        let s: [__m512d; 3] = std::array::from_fn(|k| {
            let d = _mm512_sub_pd(a.0[k], b.0[k]);
            _mm512_mul_pd(d, d)
        });
        let [p, q, r] = s;
        // component c of grain g is element 3 g + c of P Q R (8 each)
        let x = _mm512_permutex2var_pd(p, _mm512_setr_epi64(0, 3, 6, 9, 12, 15, 0, 0), q);
        let x = _mm512_mask_permutexvar_pd(
            x,
            0b1100_0000,
            _mm512_setr_epi64(0, 0, 0, 0, 0, 0, 2, 5),
            r,
        );
        let y = _mm512_permutex2var_pd(p, _mm512_setr_epi64(1, 4, 7, 10, 13, 0, 0, 0), q);
        let y = _mm512_mask_permutexvar_pd(
            y,
            0b1110_0000,
            _mm512_setr_epi64(0, 0, 0, 0, 0, 0, 3, 6),
            r,
        );
        let z = _mm512_permutex2var_pd(p, _mm512_setr_epi64(2, 5, 8, 11, 14, 0, 0, 0), q);
        let z = _mm512_mask_permutexvar_pd(
            z,
            0b1110_0000,
            _mm512_setr_epi64(0, 0, 0, 0, 0, 1, 4, 7),
            r,
        );
        _mm512_add_pd(_mm512_add_pd(x, y), z)
    }

    /// The grains of one pass of the loop.
    const W: usize = 8;
    type R = __m512d;
    type M = __mmask8;
    /// The grains' `loaded` flags as one word.
    type Flags = u64;

    #[inline(always)]
    unsafe fn splat(a: f64) -> R {
        _mm512_set1_pd(a)
    }
    #[inline(always)]
    unsafe fn zero() -> R {
        _mm512_setzero_pd()
    }
    #[inline(always)]
    unsafe fn mul(a: R, b: R) -> R {
        _mm512_mul_pd(a, b)
    }
    #[inline(always)]
    unsafe fn loadu(p: *const f64) -> R {
        _mm512_loadu_pd(p)
    }
    #[cfg(test)]
    #[inline(always)]
    unsafe fn storeu(p: *mut f64, v: R) {
        _mm512_storeu_pd(p, v)
    }
    /// [dtfm dtirot] of eight grains at p -> [dtfm0..7], [dtirot0..7].
    #[inline(always)]
    unsafe fn factors(p: *const f64) -> (R, R) {
        let (a, b) = (_mm512_loadu_pd(p), _mm512_loadu_pd(p.add(8)));
        let even = _mm512_setr_epi64(0, 2, 4, 6, 8, 10, 12, 14);
        let odd = _mm512_setr_epi64(1, 3, 5, 7, 9, 11, 13, 15);
        (
            _mm512_permutex2var_pd(a, even, b),
            _mm512_permutex2var_pd(a, odd, b),
        )
    }
    /// F_z += m g in the z slots only.
    #[inline(always)]
    unsafe fn add_z(f: Group, mg: [R; 3]) -> Group {
        Group(std::array::from_fn(|k| {
            _mm512_mask_add_pd(f.0[k], Z_SLOTS[k], f.0[k], mg[k])
        }))
    }
    /// !(d <= limit): true for NaN.
    #[inline(always)]
    unsafe fn outside(d: R, limit: R) -> M {
        _mm512_cmp_pd_mask::<_CMP_NLE_UQ>(d, limit)
    }
    /// d > limit: false for NaN.
    #[inline(always)]
    unsafe fn beyond(d: R, limit: R) -> M {
        _mm512_cmp_pd_mask::<_CMP_GT_OQ>(d, limit)
    }
    #[inline(always)]
    unsafe fn none() -> M {
        0
    }
    #[inline(always)]
    unsafe fn or(a: M, b: M) -> M {
        a | b
    }
    #[inline(always)]
    unsafe fn any(m: M) -> bool {
        m != 0
    }

    /// Whether the CPU has the instructions of this loop.
    pub fn available() -> bool {
        std::arch::is_x86_feature_detected!("avx512f")
    }

    lane_drift!("avx512f");
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The four- and eight-lane loops and the scalar loop give the same bits (next x, v, w)
    /// and the same flags, for lengths that are and are not multiples of four and eight, with
    /// and without gravity and the final kick, with every grain loaded or some (and a group of
    /// four and one of eight) flagged force-free, with the factors per grain or (equal grains)
    /// once, on data with NaN and infinities in some grains, and for limits that trip some
    /// grains and none.
    #[test]
    fn the_vector_loop_gives_the_scalar_bits() {
        #[cfg(target_arch = "x86_64")]
        if !avx2::available() {
            eprintln!("no AVX2 here: only the scalar loop runs");
            return;
        }
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let mut v3 = |s: f64| -> V3 { std::array::from_fn(|_| rng.random_range(-s..s)) };
        let eight = avx512::available();
        if !eight {
            eprintln!("no AVX-512F here: the eight-lane loop is not checked");
        }
        for n in [0usize, 1, 3, 4, 7, 8, 15, 16, 31, 64, 257] {
            for (kick, limit) in [(true, 1e-12), (false, 1e-12), (true, 1.0), (false, 1.0)] {
                let mk = |s: f64, v3: &mut dyn FnMut(f64) -> V3| (0..n).map(|_| v3(s)).collect();
                let x: Vec<V3> = mk(0.05, &mut v3);
                let mut v: Vec<V3> = mk(1.0, &mut v3);
                let mut w: Vec<V3> = mk(100.0, &mut v3);
                // -0 in force-free grains (w + c 0 makes it +0): one in the group of four
                // that is skipped as one, and a grain with every component -0
                if n > 12 {
                    w[9][1] = -0.0;
                    w[12] = [-0.0; 3];
                }
                // and in the group of eight skipped as one
                if n > 24 {
                    w[17][1] = -0.0;
                    w[20] = [-0.0; 3];
                }
                let f: Vec<V3> = mk(1e-2, &mut v3);
                let t: Vec<V3> = mk(1e-5, &mut v3);
                let x_ref: Vec<V3> = x.iter().map(|p| [p[0], p[1] + 1e-7, p[2]]).collect();
                let x_in: Vec<V3> = mk(0.05, &mut v3);
                // (without the kick a NaN grain alone: the inner test, false for NaN, trips
                // nowhere at the wide limits, the outer one at that grain)
                if n > 5 {
                    v[5][1] = f64::NAN;
                    if kick {
                        v[2][2] = f64::INFINITY;
                    }
                }
                // equal grains (`equal`: the factors given once) or each its own
                let equal = kick && limit > 0.5;
                let step = if equal { 0.0 } else { 1.0 };
                let coef: Vec<[f64; 2]> = (0..n)
                    .map(|k| [1e-3 + step * k as f64 * 1e-6, 2.0])
                    .collect();
                let mass: Vec<f64> = (0..n).map(|k| 2.6e-4 + step * k as f64 * 1e-9).collect();
                let c = Consts {
                    g_eff: -9.81 * 3.7,
                    kick,
                    dt: 2e-6,
                    skin_limit: limit,
                    inner_limit: limit * 0.5,
                    outer_implied: false,
                    eight_lanes: false,
                };
                // with the wide limits every grain is within both (the data's positions are
                // within 0.2 of each other): the inner test implies the outer one there
                let c_implied = Consts {
                    outer_implied: limit > 0.5,
                    ..c
                };
                // grains without forces (flag 0): the even ones, a run of four and one of
                // eight, which the vector loops skip as one group
                let unloaded =
                    |k: usize| k.is_multiple_of(2) || (8..12).contains(&k) || (16..24).contains(&k);
                let loaded: Vec<u8> = (0..n).map(|k| u8::from(!unloaded(k))).collect();
                let zero_unloaded = |s: &[V3]| -> Vec<V3> {
                    (0..n)
                        .map(|k| if unloaded(k) { [0.0; 3] } else { s[k] })
                        .collect()
                };
                let (f0, t0) = (zero_unloaded(&f), zero_unloaded(&t));
                // the loop: 0 scalar, 4 or 8 lanes
                let go = |lanes: usize, fin: bool, flags: bool, once: bool, c: Consts| {
                    let (mut ox, mut ov, mut ow) = (x.clone(), v.clone(), w.clone());
                    let (mut of, mut ot) = (f0.clone(), t0.clone());
                    let mut ol = if flags { loaded.clone() } else { vec![1; n] };
                    let factors = if once {
                        Factors::All {
                            coef: coef[0],
                            mass: mass[0],
                        }
                    } else {
                        Factors::Each {
                            coef: &coef,
                            mass: &mass,
                        }
                    };
                    let a = Arrays {
                        x: &mut ox,
                        v: &mut ov,
                        w: &mut ow,
                        f: &mut of,
                        t: &mut ot,
                        loaded: &mut ol,
                        factors,
                        x_ref: &x_ref,
                        x_in: &x_in,
                    };
                    let c = Consts {
                        eight_lanes: lanes == 8,
                        ..c
                    };
                    let flags = match (lanes, fin) {
                        (0, true) => scalar::<true>(c, a, 0),
                        (0, false) => scalar::<false>(c, a, 0),
                        (_, true) => run::<true>(c, a),
                        (_, false) => run::<false>(c, a),
                    };
                    let bits = |s: &[V3]| -> Vec<u64> {
                        s.iter().flatten().map(|q| q.to_bits()).collect()
                    };
                    let zeroed = |s: &[V3]| s.iter().flatten().all(|q| q.to_bits() == 0);
                    assert!(zeroed(&of) && zeroed(&ot), "next F, T not zeroed");
                    assert!(ol.iter().all(|&l| l == 0), "flags not cleared");
                    (flags, bits(&ox), bits(&ov), bits(&ow))
                };
                for fin in [true, false] {
                    // every loop, with the flags or all loaded, is the scalar loop over all
                    let scalar = go(0, fin, false, false, c);
                    let loops = [(4, false), (4, true), (0, true), (8, false), (8, true)];
                    for (lanes, flags) in loops.into_iter().filter(|l| eight || l.0 != 8) {
                        for (once, c) in [(false, c), (equal, c), (false, c_implied)] {
                            let other = go(lanes, fin, flags, once && n > 0, c);
                            assert_eq!(
                                other, scalar,
                                "n {n}, kick {kick}, limit {limit}, final {fin}, lanes \
                                 {lanes}, flags {flags}, factors once {once}"
                            );
                        }
                    }
                    if n > 5 {
                        assert!(scalar.0 .0, "a NaN grain fails the skin test");
                    }
                }
            }
        }
    }
}
