//! The grain-grain contact law over groups of four contacts ([`Inputs`] -> [`Outputs`]): one
//! by one with the scalar law ([`evaluate_scalar`]: [`super::evaluate`] and [`super::torque`]),
//! four at once, one per lane of 256-bit registers (`evaluate`, x86-64 with AVX2, detected
//! at run time by the caller, [`available`]), or two groups at once in 512-bit registers
//! (`evaluate_eight`, AVX-512F, `eight_available`: the division and square root units take a
//! 512-bit register in the time of a 256-bit one here), with the same floating-point
//! operations in the same order for every lane (one body, `lane_law!`, for both widths); and
//! the wall law the same way ([`WallInputs`] -> [`WallOutputs`]:
//! [`evaluate_walls_scalar`], `evaluate_walls`), from the geometry the wall gives (n, delta,
//! R*, m*) on, with the torque's lever R - c delta. The grain-grain law:
//!
//! - r = sqrt(|d|^2), n = d (1/r), delta = R_i + R_j - r, R* = R_i R_j / (R_i + R_j),
//!   m* = m_i m_j / (m_i + m_j), v_r = v_i - v_j, w_r = R_i w_i + R_j w_j;
//! - Hertz: a = sqrt(R* delta), k_n = (4/3) E* a, F_ne = k_n delta, eta_n of the damping law;
//! - F_n = F_ne - eta_n (v_r.n), Mindlin with its history rotation, increment and Coulomb
//!   limit ([`super::tangential::mindlin`]), F = F_n n + F_t;
//! - the torques -(R_i - delta/2) n x F_t and -(R_j - delta/2) n x F_t.
//!
//! The branches of the scalar law (history rotated or not, sliding or not, a zero history)
//! are both computed and selected per lane with the scalar comparison's NaN behaviour
//! (`a > b` false, `a != b` true when unordered). Square roots and divisions are correctly
//! rounded in both, and no fused multiply-add is used, so a lane gives the bits of the scalar
//! law (`tests`: random contacts in every branch, NaN included, for the three damping laws).

use super::Geometry;
use crate::dem::params::ContactLaw;
use crate::dem::vec3::{add, scale, sub, V3};
#[cfg(target_arch = "x86_64")]
pub use avx2::{evaluate, evaluate_walls};
#[cfg(target_arch = "x86_64")]
pub use avx512::{available as eight_available, evaluate as evaluate_eight};

/// The per-contact inputs, lane l holding contact l: d = x_i - x_j and |d|^2 (as the
/// scalar (d_x^2 + d_y^2) + d_z^2), the radii, masses, velocities and spins of i and j, and
/// the tangential history.
#[derive(Debug, Clone, Copy, Default)]
pub struct Inputs {
    pub d: [[f64; 4]; 3],
    pub rsq: [f64; 4],
    pub ri: [f64; 4],
    pub rj: [f64; 4],
    pub mi: [f64; 4],
    pub mj: [f64; 4],
    pub vi: [[f64; 4]; 3],
    pub vj: [[f64; 4]; 3],
    pub wi: [[f64; 4]; 3],
    pub wj: [[f64; 4]; 3],
    pub xi: [[f64; 4]; 3],
}

impl Inputs {
    /// Put one contact into lane l.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn set(
        &mut self,
        l: usize,
        d: V3,
        rsq: f64,
        (ri, rj): (f64, f64),
        (mi, mj): (f64, f64),
        (vi, vj): (V3, V3),
        (wi, wj): (V3, V3),
        xi: V3,
    ) {
        for c in 0..3 {
            self.d[c][l] = d[c];
            self.vi[c][l] = vi[c];
            self.vj[c][l] = vj[c];
            self.wi[c][l] = wi[c];
            self.wj[c][l] = wj[c];
            self.xi[c][l] = xi[c];
        }
        self.rsq[l] = rsq;
        self.ri[l] = ri;
        self.rj[l] = rj;
        self.mi[l] = mi;
        self.mj[l] = mj;
    }
}

/// The per-contact results, lane l of contact l: the force on i (F on i, -F on j), the
/// torques on i and j, the overlap and the new tangential history.
#[derive(Debug, Clone, Copy, Default)]
pub struct Outputs {
    pub force: [[f64; 4]; 3],
    pub torque_i: [[f64; 4]; 3],
    pub torque_j: [[f64; 4]; 3],
    pub delta: [f64; 4],
    pub xi: [[f64; 4]; 3],
}

impl Outputs {
    /// The three components of lane l of a vector output.
    #[inline(always)]
    pub fn lane(v: &[[f64; 4]; 3], l: usize) -> V3 {
        [v[0][l], v[1][l], v[2][l]]
    }
}

/// The first `lanes` contacts of `input` into `out` with the scalar law, as the pair loop runs
/// it for one pair: r = sqrt(|d|^2), n = d (1/r), delta = R_i + R_j - r, R* and m*, v_r and
/// w_r, then [`super::evaluate`] and the two torques ([`super::torque`]).
pub fn evaluate_scalar(
    law: &ContactLaw,
    dt: f64,
    update: bool,
    input: &Inputs,
    out: &mut Outputs,
    lanes: usize,
) {
    let c = input;
    for l in 0..lanes.min(4) {
        let lane = |v: &[[f64; 4]; 3]| Outputs::lane(v, l);
        let (ri, rj) = (c.ri[l], c.rj[l]);
        let radsum = ri + rj;
        let r = c.rsq[l].sqrt();
        let n = scale(lane(&c.d), 1.0 / r);
        let delta = radsum - r;
        let (mi, mj) = (c.mi[l], c.mj[l]);
        let geo = Geometry {
            n,
            delta,
            r_eff: ri * rj / radsum,
            m_eff: mi * mj / (mi + mj),
        };
        let vr = sub(lane(&c.vi), lane(&c.vj));
        let wr = add(scale(lane(&c.wi), ri), scale(lane(&c.wj), rj));
        let mut xi = lane(&c.xi);
        let cf = super::evaluate(law, &geo, vr, wr, &mut xi, dt, update);
        let ti = super::torque(n, cf.tangential, ri - 0.5 * delta);
        let tj = super::torque(n, cf.tangential, rj - 0.5 * delta);
        for k in 0..3 {
            out.force[k][l] = cf.force[k];
            out.torque_i[k][l] = ti[k];
            out.torque_j[k][l] = tj[k];
            out.xi[k][l] = xi[k];
        }
        out.delta[l] = delta;
    }
}

/// The per-contact inputs of four contacts of grains with a wall ([`crate::dem::walls`]),
/// lane l holding contact l: the geometry of [`Geometry`] (unit normal towards the grain,
/// overlap, R*, m*), the grain's radius R, v_r = v - v_wall, w_r = R w and the history.
#[derive(Debug, Clone, Copy, Default)]
pub struct WallInputs {
    pub n: [[f64; 4]; 3],
    pub delta: [f64; 4],
    pub r_eff: [f64; 4],
    pub m_eff: [f64; 4],
    pub ri: [f64; 4],
    pub vr: [[f64; 4]; 3],
    pub wr: [[f64; 4]; 3],
    pub xi: [[f64; 4]; 3],
}

impl WallInputs {
    /// Put one contact into lane l.
    #[inline(always)]
    pub fn set(&mut self, l: usize, g: &Geometry, ri: f64, vr: V3, wr: V3, xi: V3) {
        for c in 0..3 {
            self.n[c][l] = g.n[c];
            self.vr[c][l] = vr[c];
            self.wr[c][l] = wr[c];
            self.xi[c][l] = xi[c];
        }
        self.delta[l] = g.delta;
        self.r_eff[l] = g.r_eff;
        self.m_eff[l] = g.m_eff;
        self.ri[l] = ri;
    }
}

/// The results of four wall contacts, lane l of contact l: the force and the torque on the
/// grain, and the new history.
#[derive(Debug, Clone, Copy, Default)]
pub struct WallOutputs {
    pub force: [[f64; 4]; 3],
    pub torque: [[f64; 4]; 3],
    pub xi: [[f64; 4]; 3],
}

/// The first `lanes` wall contacts of `input` into `out` with the scalar law, as the wall
/// loop runs it for one contact: [`super::evaluate`], then the torque [`super::torque`] with
/// the lever R - lever_c delta.
pub fn evaluate_walls_scalar(
    law: &ContactLaw,
    (dt, update, lever_c): (f64, bool, f64),
    input: &WallInputs,
    out: &mut WallOutputs,
    lanes: usize,
) {
    let c = input;
    for l in 0..lanes.min(4) {
        let lane = |v: &[[f64; 4]; 3]| Outputs::lane(v, l);
        let geo = Geometry {
            n: lane(&c.n),
            delta: c.delta[l],
            r_eff: c.r_eff[l],
            m_eff: c.m_eff[l],
        };
        let mut xi = lane(&c.xi);
        let cf = super::evaluate(law, &geo, lane(&c.vr), lane(&c.wr), &mut xi, dt, update);
        let t = super::torque(geo.n, cf.tangential, c.ri[l] - lever_c * geo.delta);
        for k in 0..3 {
            out.force[k][l] = cf.force[k];
            out.torque[k][l] = t[k];
            out.xi[k][l] = xi[k];
        }
    }
}

/// Whether this CPU runs the four-lane law (x86-64 with AVX2).
pub fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The contact law and the vector helpers it needs, over lanes of any width: expanded in
/// each vector module ([`avx2`], [`avx512`]), which defines the lane types `F` (doubles),
/// `V = [F; 3]`, `M` (a per-lane mask) and the primitive operations `add`, `sub`, `mul`,
/// `div`, `sqrt`, `splat`, `zero`, `neg`, `abs`, `select`, `gt`, `neq`, `and`, each the scalar
/// operation per lane (the same rounding, the scalar comparison's NaN behaviour).
macro_rules! lane_law {
    () => {
        #[inline(always)]
        unsafe fn select3(mask: M, yes: V, no: V) -> V {
            std::array::from_fn(|c| select(mask, yes[c], no[c]))
        }
        #[inline(always)]
        unsafe fn add3(a: V, b: V) -> V {
            std::array::from_fn(|c| add(a[c], b[c]))
        }
        #[inline(always)]
        unsafe fn sub3(a: V, b: V) -> V {
            std::array::from_fn(|c| sub(a[c], b[c]))
        }
        #[inline(always)]
        unsafe fn scale3(a: V, s: F) -> V {
            std::array::from_fn(|c| mul(a[c], s))
        }
        /// (a_x b_x + a_y b_y) + a_z b_z, as the scalar `dot`.
        #[inline(always)]
        unsafe fn dot3(a: V, b: V) -> F {
            add(add(mul(a[0], b[0]), mul(a[1], b[1])), mul(a[2], b[2]))
        }
        #[inline(always)]
        unsafe fn cross3(a: V, b: V) -> V {
            [
                sub(mul(a[1], b[2]), mul(a[2], b[1])),
                sub(mul(a[2], b[0]), mul(a[0], b[2])),
                sub(mul(a[0], b[1]), mul(a[1], b[0])),
            ]
        }
        #[inline(always)]
        unsafe fn norm3(a: V) -> F {
            sqrt(dot3(a, a))
        }

        /// The geometry of the lanes' contacts (see [`crate::dem::contact::Geometry`]).
        #[derive(Clone, Copy)]
        struct Lanes {
            n: V,
            delta: F,
            r_eff: F,
            m_eff: F,
        }

        /// The law of the lanes' contacts from their geometry, relative velocity v_r,
        /// R-weighted spin w_r and history xi, with the operations of
        /// [`crate::dem::contact::evaluate`] in its order: the force on the first body, n x F_t
        /// (for the torques) and the new history.
        #[inline(always)]
        unsafe fn contact_law(
            law: &ContactLaw,
            dt: f64,
            update: bool,
            g: &Lanes,
            vr: V,
            wr: V,
            xi: V,
        ) -> (V, V, V) {
            let Lanes {
                n,
                delta,
                r_eff,
                m_eff,
            } = *g;
            // normal::contact_radius, normal::hertz: k_n = ((4/3) E*) a
            let a = sqrt(mul(r_eff, delta));
            let kn = mul(splat(4.0 / 3.0 * law.e_star), a);
            let fne = mul(kn, delta);
            let eta_n = match law.damping {
                Damping::Tsuji { alpha } => mul(splat(alpha), sqrt(mul(m_eff, kn))),
                Damping::Viscoelastic { eta0 } => mul(mul(splat(eta0), a), m_eff),
                Damping::Restitution { beta } => {
                    let s_n = mul(splat(2.0 * law.e_star), a);
                    mul(
                        splat(-2.0 * (5.0f64 / 6.0).sqrt() * beta),
                        sqrt(mul(s_n, m_eff)),
                    )
                }
            };
            // relative_velocity
            let vnn = dot3(vr, n);
            let vt = add3(sub3(vr, scale3(n, vnn)), cross3(n, wr));
            let fn_tot = sub(fne, mul(eta_n, vnn));
            let fs_crit = mul(splat(law.friction), abs(fn_tot));
            let kt = mul(splat(law.kt_coeff), a);
            // tangential::mindlin with eta_t = eta_n
            let mut xi = xi;
            if update {
                let rsht = dot3(xi, n);
                let rotate = gt(mul(abs(rsht), kt), mul(splat(1e-10), fs_crit));
                let shrmag = norm3(xi);
                let p = sub3(xi, scale3(n, rsht));
                let prjmag = norm3(p);
                let s = select(gt(prjmag, zero()), div(shrmag, prjmag), zero());
                xi = select3(rotate, scale3(p, s), xi);
                xi = add3(xi, scale3(vt, splat(dt)));
            }
            let fs = sub3(scale3(xi, neg(kt)), scale3(vt, eta_n));
            let fsm = norm3(fs);
            let slide = gt(fsm, fs_crit);
            // |xi| != 0, true when unordered
            let moving = neq(norm3(xi), zero());
            let ratio = div(fs_crit, fsm);
            let xi_slid = scale3(
                add3(scale3(fs, ratio), scale3(vt, eta_n)),
                div(splat(-1.0), kt),
            );
            let fs_slid = select3(moving, scale3(fs, ratio), [zero(); 3]);
            let xi = select3(and(slide, moving), xi_slid, xi);
            let ft = select3(slide, fs_slid, fs);
            let force = add3(scale3(n, fn_tot), ft);
            (force, cross3(n, ft), xi)
        }
    };
}

/// The four-lane law (AVX2).
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{Inputs, Outputs, WallInputs, WallOutputs};
    use crate::dem::contact::damping::Damping;
    use crate::dem::params::ContactLaw;
    use std::arch::x86_64::*;

    type F = __m256d;
    type V = [F; 3];
    type M = __m256d;

    #[inline(always)]
    unsafe fn ld(a: &[f64; 4]) -> F {
        _mm256_loadu_pd(a.as_ptr())
    }
    #[inline(always)]
    unsafe fn ld3(a: &[[f64; 4]; 3]) -> V {
        [ld(&a[0]), ld(&a[1]), ld(&a[2])]
    }
    #[inline(always)]
    unsafe fn st(a: &mut [f64; 4], v: F) {
        _mm256_storeu_pd(a.as_mut_ptr(), v)
    }
    #[inline(always)]
    unsafe fn st3(a: &mut [[f64; 4]; 3], v: V) {
        for c in 0..3 {
            st(&mut a[c], v[c]);
        }
    }
    #[inline(always)]
    unsafe fn add(a: F, b: F) -> F {
        _mm256_add_pd(a, b)
    }
    #[inline(always)]
    unsafe fn sub(a: F, b: F) -> F {
        _mm256_sub_pd(a, b)
    }
    #[inline(always)]
    unsafe fn mul(a: F, b: F) -> F {
        _mm256_mul_pd(a, b)
    }
    #[inline(always)]
    unsafe fn div(a: F, b: F) -> F {
        _mm256_div_pd(a, b)
    }
    #[inline(always)]
    unsafe fn sqrt(a: F) -> F {
        _mm256_sqrt_pd(a)
    }
    #[inline(always)]
    unsafe fn splat(a: f64) -> F {
        _mm256_set1_pd(a)
    }
    /// -a (the sign flipped, as the scalar negation).
    #[inline(always)]
    unsafe fn neg(a: F) -> F {
        _mm256_xor_pd(a, splat(-0.0))
    }
    /// |a| (the sign cleared, as `f64::abs`).
    #[inline(always)]
    unsafe fn abs(a: F) -> F {
        _mm256_andnot_pd(splat(-0.0), a)
    }
    #[inline(always)]
    unsafe fn zero() -> F {
        _mm256_setzero_pd()
    }
    /// Per lane: `yes` where `mask` is set, else `no`.
    #[inline(always)]
    unsafe fn select(mask: M, yes: F, no: F) -> F {
        _mm256_blendv_pd(no, yes, mask)
    }
    /// a > b, false when unordered (the scalar `>`).
    #[inline(always)]
    unsafe fn gt(a: F, b: F) -> M {
        _mm256_cmp_pd::<_CMP_GT_OQ>(a, b)
    }
    /// a != b, true when unordered (the scalar `!=`).
    #[inline(always)]
    unsafe fn neq(a: F, b: F) -> M {
        _mm256_cmp_pd::<_CMP_NEQ_UQ>(a, b)
    }
    #[inline(always)]
    unsafe fn and(a: M, b: M) -> M {
        _mm256_and_pd(a, b)
    }

    lane_law!();

    /// Evaluate the four wall contacts of `input` into `out` (see [`super::WallInputs`];
    /// `lever_c`: the torque's lever R - lever_c delta).
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2")]
    pub unsafe fn evaluate_walls(
        law: &ContactLaw,
        (dt, update, lever_c): (f64, bool, f64),
        input: &WallInputs,
        out: &mut WallOutputs,
    ) {
        let delta = ld(&input.delta);
        let geo = Lanes {
            n: ld3(&input.n),
            delta,
            r_eff: ld(&input.r_eff),
            m_eff: ld(&input.m_eff),
        };
        let (wr, vr) = (ld3(&input.wr), ld3(&input.vr));
        let (force, nxf, xi) = contact_law(law, dt, update, &geo, vr, wr, ld3(&input.xi));
        let lever = sub(ld(&input.ri), mul(splat(lever_c), delta));
        st3(&mut out.force, force);
        st3(&mut out.torque, scale3(nxf, neg(lever)));
        st3(&mut out.xi, xi);
    }

    /// Evaluate the four contacts of `input` into `out` (see the module doc; `update`: rotate
    /// and increment the histories, as [`super::evaluate_scalar`]).
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2")]
    pub unsafe fn evaluate(
        law: &ContactLaw,
        dt: f64,
        update: bool,
        input: &Inputs,
        out: &mut Outputs,
    ) {
        let (ri, rj) = (ld(&input.ri), ld(&input.rj));
        let radsum = add(ri, rj);
        let r = sqrt(ld(&input.rsq));
        let n = scale3(ld3(&input.d), div(splat(1.0), r));
        let delta = sub(radsum, r);
        let (mi, mj) = (ld(&input.mi), ld(&input.mj));
        let r_eff = div(mul(ri, rj), radsum);
        let m_eff = div(mul(mi, mj), add(mi, mj));
        let vr = sub3(ld3(&input.vi), ld3(&input.vj));
        let wr = add3(scale3(ld3(&input.wi), ri), scale3(ld3(&input.wj), rj));
        let geo = Lanes {
            n,
            delta,
            r_eff,
            m_eff,
        };
        let (force, nxf, xi) = contact_law(law, dt, update, &geo, vr, wr, ld3(&input.xi));
        // torque: -(lever) (n x F_t), lever = R - 0.5 delta
        let half_delta = mul(splat(0.5), delta);
        st3(&mut out.force, force);
        st3(&mut out.torque_i, scale3(nxf, neg(sub(ri, half_delta))));
        st3(&mut out.torque_j, scale3(nxf, neg(sub(rj, half_delta))));
        st(&mut out.delta, delta);
        st3(&mut out.xi, xi);
    }
}

/// The eight-lane law (AVX-512F): two groups of four contacts at once, lanes 0-3 the first
/// group's and 4-7 the second's.
#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{Inputs, Outputs};
    use crate::dem::contact::damping::Damping;
    use crate::dem::params::ContactLaw;
    use std::arch::x86_64::*;

    type F = __m512d;
    type V = [F; 3];
    type M = __mmask8;

    /// The lanes of two groups' field: a's four, then b's.
    #[inline(always)]
    unsafe fn ld(a: &[f64; 4], b: &[f64; 4]) -> F {
        let lo = _mm512_castpd256_pd512(_mm256_loadu_pd(a.as_ptr()));
        _mm512_insertf64x4::<1>(lo, _mm256_loadu_pd(b.as_ptr()))
    }
    #[inline(always)]
    unsafe fn ld3(a: &[[f64; 4]; 3], b: &[[f64; 4]; 3]) -> V {
        std::array::from_fn(|c| ld(&a[c], &b[c]))
    }
    #[inline(always)]
    unsafe fn st(a: &mut [f64; 4], b: &mut [f64; 4], v: F) {
        _mm256_storeu_pd(a.as_mut_ptr(), _mm512_castpd512_pd256(v));
        _mm256_storeu_pd(b.as_mut_ptr(), _mm512_extractf64x4_pd::<1>(v));
    }
    #[inline(always)]
    unsafe fn st3(a: &mut [[f64; 4]; 3], b: &mut [[f64; 4]; 3], v: V) {
        for c in 0..3 {
            st(&mut a[c], &mut b[c], v[c]);
        }
    }
    #[inline(always)]
    unsafe fn add(a: F, b: F) -> F {
        _mm512_add_pd(a, b)
    }
    #[inline(always)]
    unsafe fn sub(a: F, b: F) -> F {
        _mm512_sub_pd(a, b)
    }
    #[inline(always)]
    unsafe fn mul(a: F, b: F) -> F {
        _mm512_mul_pd(a, b)
    }
    #[inline(always)]
    unsafe fn div(a: F, b: F) -> F {
        _mm512_div_pd(a, b)
    }
    #[inline(always)]
    unsafe fn sqrt(a: F) -> F {
        _mm512_sqrt_pd(a)
    }
    #[inline(always)]
    unsafe fn splat(a: f64) -> F {
        _mm512_set1_pd(a)
    }
    #[inline(always)]
    unsafe fn zero() -> F {
        _mm512_setzero_pd()
    }
    /// -a (the sign bit flipped, as the scalar negation).
    #[inline(always)]
    unsafe fn neg(a: F) -> F {
        let sign = _mm512_set1_epi64(i64::MIN);
        _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(a), sign))
    }
    /// |a| (the sign bit cleared, as `f64::abs`).
    #[inline(always)]
    unsafe fn abs(a: F) -> F {
        _mm512_abs_pd(a)
    }
    /// Per lane: `yes` where `mask` is set, else `no`.
    #[inline(always)]
    unsafe fn select(mask: M, yes: F, no: F) -> F {
        _mm512_mask_blend_pd(mask, no, yes)
    }
    /// a > b, false when unordered (the scalar `>`).
    #[inline(always)]
    unsafe fn gt(a: F, b: F) -> M {
        _mm512_cmp_pd_mask::<_CMP_GT_OQ>(a, b)
    }
    /// a != b, true when unordered (the scalar `!=`).
    #[inline(always)]
    unsafe fn neq(a: F, b: F) -> M {
        _mm512_cmp_pd_mask::<_CMP_NEQ_UQ>(a, b)
    }
    #[inline(always)]
    unsafe fn and(a: M, b: M) -> M {
        a & b
    }

    lane_law!();

    /// Whether this CPU runs the eight-lane law.
    pub fn available() -> bool {
        std::arch::is_x86_feature_detected!("avx512f")
    }

    /// Evaluate the eight contacts of two groups, `input[0]` and `input[1]`, into `out[0]` and
    /// `out[1]`: the operations of [`super::avx2::evaluate`], lane for lane.
    ///
    /// # Safety
    /// The CPU must have AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub unsafe fn evaluate(
        law: &ContactLaw,
        dt: f64,
        update: bool,
        input: [&Inputs; 2],
        out: [&mut Outputs; 2],
    ) {
        let [a, b] = input;
        let [oa, ob] = out;
        let (ri, rj) = (ld(&a.ri, &b.ri), ld(&a.rj, &b.rj));
        let radsum = add(ri, rj);
        let r = sqrt(ld(&a.rsq, &b.rsq));
        let n = scale3(ld3(&a.d, &b.d), div(splat(1.0), r));
        let delta = sub(radsum, r);
        let (mi, mj) = (ld(&a.mi, &b.mi), ld(&a.mj, &b.mj));
        let r_eff = div(mul(ri, rj), radsum);
        let m_eff = div(mul(mi, mj), add(mi, mj));
        let vr = sub3(ld3(&a.vi, &b.vi), ld3(&a.vj, &b.vj));
        let wr = add3(scale3(ld3(&a.wi, &b.wi), ri), scale3(ld3(&a.wj, &b.wj), rj));
        let geo = Lanes {
            n,
            delta,
            r_eff,
            m_eff,
        };
        let (force, nxf, xi) = contact_law(law, dt, update, &geo, vr, wr, ld3(&a.xi, &b.xi));
        // torque: -(lever) (n x F_t), lever = R - 0.5 delta
        let half_delta = mul(splat(0.5), delta);
        st3(&mut oa.force, &mut ob.force, force);
        st3(
            &mut oa.torque_i,
            &mut ob.torque_i,
            scale3(nxf, neg(sub(ri, half_delta))),
        );
        st3(
            &mut oa.torque_j,
            &mut ob.torque_j,
            scale3(nxf, neg(sub(rj, half_delta))),
        );
        st(&mut oa.delta, &mut ob.delta, delta);
        st3(&mut oa.xi, &mut ob.xi, xi);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::contact::damping::Damping;
    use crate::dem::vec3::{dot, norm, scale as vscale};
    use rand::{Rng, SeedableRng};

    type Rng64 = rand_xoshiro::Xoshiro256PlusPlus;

    fn lane3(v: &[[f64; 4]; 3], l: usize) -> V3 {
        Outputs::lane(v, l)
    }

    /// The three damping laws, each with its own modulus and friction.
    fn laws() -> [ContactLaw; 3] {
        [
            ContactLaw::pair(2e10, 0.3, 0.5, Damping::tsuji_from_input(0.9)),
            ContactLaw::pair(2e9, 0.3, 0.3, Damping::Viscoelastic { eta0: 3e5 }),
            ContactLaw::pair(2e8, 0.25, 0.5, Damping::restitution(0.8)),
        ]
    }

    /// A vector of components uniform in (-s, s).
    fn uniform(rng: &mut Rng64, s: f64) -> V3 {
        std::array::from_fn(|_| rng.random_range(-s..s))
    }

    /// A tangential history of one of five kinds: zero, small, large (sliding), along the
    /// normal `n` (to be rotated away), medium.
    fn history(rng: &mut Rng64, n: V3) -> V3 {
        match rng.random_range(0..5) {
            0 => [0.0; 3],
            1 => uniform(rng, 1e-9),
            2 => uniform(rng, 1e-5),
            3 => vscale(n, rng.random_range(-1e-6..1e-6)),
            _ => uniform(rng, 1e-7),
        }
    }

    /// Random contacts of every kind: small and large histories (sticking, sliding, rotated
    /// or not), histories along n, zero histories, and a NaN velocity; each lane's results,
    /// four and eight lanes wide, are the bits of the scalar law ([`evaluate_scalar`], pair by
    /// pair), for the three damping laws, with and without the update, and every branch is
    /// taken.
    #[test]
    fn four_lanes_give_the_scalar_bits() {
        let simd = available();
        if !simd {
            eprintln!("no AVX2 here: only the scalar path runs");
        }
        #[cfg(target_arch = "x86_64")]
        let eight = eight_available();
        #[cfg(target_arch = "x86_64")]
        if !eight {
            eprintln!("no AVX-512F here: the eight-lane law is not checked");
        }
        let mut rng = Rng64::seed_from_u64(19);
        let laws = laws();
        let mut kinds = [0usize; 4];
        // four random contacts (a NaN velocity in lane 2 when `nan`)
        let group = |rng: &mut Rng64, nan: bool| {
            let mut c = Inputs::default();
            for l in 0..4 {
                let (ri, rj) = (rng.random_range(1e-3..2e-3), rng.random_range(1e-3..2e-3));
                let r = (ri + rj) * rng.random_range(0.97..0.99999);
                let dir: V3 = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                let d = vscale(dir, r / crate::dem::vec3::norm(dir));
                let rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                let (vi, vj) = (uniform(rng, 0.5), uniform(rng, 0.5));
                let (wi, wj) = (uniform(rng, 300.0), uniform(rng, 300.0));
                let xi = history(rng, vscale(d, 1.0 / rsq.sqrt()));
                let mut vi = vi;
                if nan && l == 2 {
                    vi[1] = f64::NAN;
                }
                let m = |r: f64| 7800.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
                c.set(l, d, rsq, (ri, rj), (m(ri), m(rj)), (vi, vj), (wi, wj), xi);
            }
            c
        };
        let bits = |o: &Outputs| {
            let v = [o.force, o.torque_i, o.torque_j, o.xi];
            (
                v.map(|a| a.map(|l| l.map(f64::to_bits))),
                o.delta.map(f64::to_bits),
            )
        };
        for round in 0..4000 {
            let law = &laws[round % 3];
            let update = round % 5 != 0;
            let dt = 1.25e-6;
            // two groups: the first as the four-lane law takes it, both as the eight-lane one
            let (c, c2) = (
                group(&mut rng, round % 97 == 0),
                group(&mut rng, round % 89 == 0),
            );
            let mut reference = Outputs::default();
            evaluate_scalar(law, dt, update, &c, &mut reference, 4);
            #[cfg(target_arch = "x86_64")]
            if simd {
                let mut out = Outputs::default();
                // SAFETY: AVX2 checked above.
                unsafe { evaluate(law, dt, update, &c, &mut out) };
                assert_eq!(bits(&out), bits(&reference), "round {round}");
            }
            #[cfg(target_arch = "x86_64")]
            if eight {
                let mut second = Outputs::default();
                evaluate_scalar(law, dt, update, &c2, &mut second, 4);
                let (mut o1, mut o2) = (Outputs::default(), Outputs::default());
                // SAFETY: AVX-512F checked above.
                unsafe { evaluate_eight(law, dt, update, [&c, &c2], [&mut o1, &mut o2]) };
                assert_eq!(
                    bits(&o1),
                    bits(&reference),
                    "round {round}, eight lanes 0-3"
                );
                assert_eq!(bits(&o2), bits(&second), "round {round}, eight lanes 4-7");
            }
            for l in 0..4 {
                let o = &reference;
                let (f, ti) = (Outputs::lane(&o.force, l), Outputs::lane(&o.torque_i, l));
                // which branch the law took: zero history, sticking, sliding (|F_t| at the
                // Coulomb limit, |F_t| from the torque's lever R_i - delta/2), NaN
                let nhat = vscale(lane3(&c.d, l), 1.0 / c.rsq[l].sqrt());
                let fs_crit = law.friction * dot(f, nhat).abs();
                let ftm = norm(ti) / (c.ri[l] - 0.5 * o.delta[l]);
                let k = if f.iter().any(|x| x.is_nan()) {
                    3
                } else if Outputs::lane(&c.xi, l) == [0.0; 3] {
                    0
                } else if (ftm - fs_crit).abs() <= 1e-6 * fs_crit {
                    2
                } else {
                    1
                };
                kinds[k] += 1;
            }
        }
        assert!(kinds.iter().all(|&k| k > 0), "branches reached: {kinds:?}");
    }

    /// Random wall contacts (the same kinds of history as above, a NaN velocity now and then,
    /// three torque levers): each lane of [`evaluate_walls`] gives the bits of the scalar wall
    /// law ([`evaluate_walls_scalar`]), and both sticking and sliding contacts are met.
    #[test]
    fn four_wall_lanes_give_the_scalar_bits() {
        let simd = available();
        let mut rng = Rng64::seed_from_u64(23);
        let laws = laws();
        let (mut sliding, mut sticking) = (0, 0);
        for round in 0..4000 {
            let law = &laws[round % 3];
            let args = (1.25e-6, round % 5 != 0, [0.0, 0.5, 1.0][round % 3]);
            let mut c = WallInputs::default();
            for l in 0..4 {
                let dir = uniform(&mut rng, 1.0);
                let n = vscale(dir, 1.0 / norm(dir));
                let ri = rng.random_range(1e-3..2e-3);
                let g = Geometry {
                    n,
                    delta: ri * rng.random_range(1e-5..0.02),
                    r_eff: ri * rng.random_range(0.5..1.0),
                    m_eff: 7800.0 * 4.0 / 3.0 * std::f64::consts::PI * ri * ri * ri,
                };
                let mut vr = uniform(&mut rng, 0.5);
                if round % 89 == 0 && l == 1 {
                    vr[2] = f64::NAN;
                }
                let xi = history(&mut rng, n);
                c.set(l, &g, ri, vr, vscale(uniform(&mut rng, 300.0), ri), xi);
            }
            let mut reference = WallOutputs::default();
            evaluate_walls_scalar(law, args, &c, &mut reference, 4);
            #[cfg(target_arch = "x86_64")]
            if simd {
                let mut out = WallOutputs::default();
                // SAFETY: AVX2 checked above.
                unsafe { evaluate_walls(law, args, &c, &mut out) };
                let bits = |o: &WallOutputs| {
                    [o.force, o.torque, o.xi].map(|a| a.map(|l| l.map(f64::to_bits)))
                };
                assert_eq!(bits(&out), bits(&reference), "round {round}");
            }
            for l in 0..4 {
                let o = &reference;
                let f = Outputs::lane(&o.force, l);
                let n = Outputs::lane(&c.n, l);
                let fs_crit = law.friction * dot(f, n).abs();
                let ft = norm(crate::dem::vec3::sub(f, vscale(n, dot(f, n))));
                if (ft - fs_crit).abs() <= 1e-6 * fs_crit {
                    sliding += 1;
                } else if ft < fs_crit {
                    sticking += 1;
                }
            }
        }
        assert!(
            sliding > 100 && sticking > 100,
            "{sliding} sliding, {sticking} sticking"
        );
    }
}
