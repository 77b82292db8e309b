//! Minimal 3-vector helpers on `[f64; 3]` (no allocation, inlined).

pub type V3 = [f64; 3];

#[inline(always)]
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline(always)]
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline(always)]
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
#[inline(always)]
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline(always)]
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline(always)]
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

/// Whether all six components of a and b are finite: x - x is 0 for a finite x and NaN for
/// an infinite or NaN one, so the sum of the differences is 0 exactly when all are finite.
#[inline(always)]
#[allow(clippy::eq_op)] // x - x is the point: 0 or NaN
pub fn all_finite(a: V3, b: V3) -> bool {
    ((a[0] - a[0]) + (a[1] - a[1]) + (a[2] - a[2]) + (b[0] - b[0]) + (b[1] - b[1]) + (b[2] - b[2]))
        == 0.0
}
