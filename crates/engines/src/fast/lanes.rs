//! [`F8`] and [`M8`]: eight f64 lanes and eight lane masks as plain values, for kernels that
//! run one point per SIMD lane.
//!
//! Each operation is a loop over the eight lanes of a value (never of a larger array), so after
//! inlining LLVM sees eight isomorphic scalar operations on neighbouring values and emits one
//! vector instruction for them: one zmm register with AVX-512, two ymm with AVX2, four xmm on the
//! baseline target. Writing kernels in these values instead of loops over `[[f64; N]; ...]`
//! arrays keeps the vectoriser on the lane dimension (over such arrays it vectorised across the
//! six chains instead, with gathers and scatters). Only IEEE operations that every build does the
//! same way are used (no reassociation; fused multiply-add only where a kernel asks for it with
//! [`F8::mul_add`]), so a kernel that does not ask gives bit-identical results on every build.

#![allow(clippy::needless_range_loop)] // lanes indexed side by side

use std::ops::{Add, Div, Mul, Neg, Not, Sub};

/// Lanes per value.
pub const WIDTH: usize = 8;

/// Eight f64 lanes.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub struct F8(pub [f64; WIDTH]);

/// Eight lane masks: all bits set (true) or clear (false).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(C, align(64))]
pub struct M8(pub [u64; WIDTH]);

#[inline(always)]
fn map1(a: F8, f: impl Fn(f64) -> f64) -> F8 {
    F8(a.0.map(f))
}

#[inline(always)]
fn map2(a: F8, b: F8, f: impl Fn(f64, f64) -> f64) -> F8 {
    let mut r = [0.0; WIDTH];
    for j in 0..WIDTH {
        r[j] = f(a.0[j], b.0[j]);
    }
    F8(r)
}

#[inline(always)]
fn cmp(a: F8, b: F8, f: impl Fn(f64, f64) -> bool) -> M8 {
    let mut r = [0u64; WIDTH];
    for j in 0..WIDTH {
        r[j] = if f(a.0[j], b.0[j]) { u64::MAX } else { 0 };
    }
    M8(r)
}

impl F8 {
    /// Every lane `x`.
    #[inline(always)]
    pub fn splat(x: f64) -> F8 {
        F8([x; WIDTH])
    }

    /// Lane-wise square root.
    #[inline(always)]
    pub fn sqrt(self) -> F8 {
        map1(self, f64::sqrt)
    }

    /// Lane-wise |x|.
    #[inline(always)]
    pub fn abs(self) -> F8 {
        map1(self, f64::abs)
    }

    /// Lane-wise `if self > o { self } else { o }` (the other operand where either is NaN).
    #[inline(always)]
    pub fn max(self, o: F8) -> F8 {
        map2(self, o, |a, b| if a > b { a } else { b })
    }

    /// Lane-wise `if self < o { self } else { o }`.
    #[inline(always)]
    pub fn min(self, o: F8) -> F8 {
        map2(self, o, |a, b| if a < b { a } else { b })
    }

    /// Lane-wise `self * a + b`, fused (one rounding) when `FUSED`, else a product and a sum.
    /// Only builds whose target has FMA instructions take `FUSED` (elsewhere
    /// [`f64::mul_add`] is a slow library call); the two differ in rounding, so a kernel that
    /// uses this is not bit-identical across builds.
    #[inline(always)]
    pub fn mul_add<const FUSED: bool>(self, a: F8, b: F8) -> F8 {
        let mut r = [0.0; WIDTH];
        for j in 0..WIDTH {
            r[j] = if FUSED {
                self.0[j].mul_add(a.0[j], b.0[j])
            } else {
                self.0[j] * a.0[j] + b.0[j]
            };
        }
        F8(r)
    }

    /// Lane-wise `1 / self`.
    #[inline(always)]
    pub fn recip(self) -> F8 {
        map2(F8::splat(1.0), self, |a, b| a / b)
    }

    /// Lane-wise `self < o` (false where either is NaN).
    #[inline(always)]
    pub fn lt(self, o: F8) -> M8 {
        cmp(self, o, |a, b| a < b)
    }

    /// Lane-wise `self <= o`.
    #[inline(always)]
    pub fn le(self, o: F8) -> M8 {
        cmp(self, o, |a, b| a <= b)
    }

    /// Lane-wise `self >= o`.
    #[inline(always)]
    pub fn ge(self, o: F8) -> M8 {
        cmp(self, o, |a, b| a >= b)
    }

    /// Lane-wise `self > o`.
    #[inline(always)]
    pub fn gt(self, o: F8) -> M8 {
        cmp(self, o, |a, b| a > b)
    }
}

impl Add for F8 {
    type Output = F8;
    #[inline(always)]
    fn add(self, o: F8) -> F8 {
        map2(self, o, |a, b| a + b)
    }
}

impl Sub for F8 {
    type Output = F8;
    #[inline(always)]
    fn sub(self, o: F8) -> F8 {
        map2(self, o, |a, b| a - b)
    }
}

impl Mul for F8 {
    type Output = F8;
    #[inline(always)]
    fn mul(self, o: F8) -> F8 {
        map2(self, o, |a, b| a * b)
    }
}

impl Div for F8 {
    type Output = F8;
    #[inline(always)]
    fn div(self, o: F8) -> F8 {
        map2(self, o, |a, b| a / b)
    }
}

/// The Monte Carlo draw formulas on eight trials at once, each lane bit-identical to the
/// scalar draw (every operation is the lane-wise IEEE one).
impl hsm_model::montecarlo::DrawArith for F8 {
    #[inline(always)]
    fn splat(x: f64) -> F8 {
        F8::splat(x)
    }
    #[inline(always)]
    fn floor(self) -> F8 {
        map1(self, f64::floor)
    }
    #[inline(always)]
    fn sqrt(self) -> F8 {
        F8::sqrt(self)
    }
    #[inline(always)]
    fn max(self, o: F8) -> F8 {
        F8::max(self, o)
    }
    #[inline(always)]
    fn cbrt_guess(self) -> F8 {
        map1(self, hsm_model::montecarlo::cbrt_guess)
    }
    #[inline(always)]
    fn select_eq(self, k: f64, a: F8, b: F8) -> F8 {
        let mut r = [0.0; WIDTH];
        for j in 0..WIDTH {
            r[j] = if self.0[j] == k { a.0[j] } else { b.0[j] };
        }
        F8(r)
    }
}

impl Neg for F8 {
    type Output = F8;
    #[inline(always)]
    fn neg(self) -> F8 {
        map1(self, |x| -x)
    }
}

impl Not for M8 {
    type Output = M8;
    /// Lane-wise not.
    #[inline(always)]
    fn not(self) -> M8 {
        let mut r = self.0;
        for x in &mut r {
            *x = !*x;
        }
        M8(r)
    }
}

impl M8 {
    /// Every lane `b`.
    #[inline(always)]
    pub fn splat(b: bool) -> M8 {
        M8([if b { u64::MAX } else { 0 }; WIDTH])
    }

    /// Lane-wise and.
    #[inline(always)]
    pub fn and(self, o: M8) -> M8 {
        let mut r = self.0;
        for (x, y) in r.iter_mut().zip(o.0) {
            *x &= y;
        }
        M8(r)
    }

    /// Lane-wise or.
    #[inline(always)]
    pub fn or(self, o: M8) -> M8 {
        let mut r = self.0;
        for (x, y) in r.iter_mut().zip(o.0) {
            *x |= y;
        }
        M8(r)
    }

    /// Lane-wise `if self { a } else { b }`.
    #[inline(always)]
    pub fn select(self, a: F8, b: F8) -> F8 {
        let mut r = [0.0; WIDTH];
        for j in 0..WIDTH {
            r[j] = if self.0[j] != 0 { a.0[j] } else { b.0[j] };
        }
        F8(r)
    }

    /// Lane-wise `if self { a } else { b }` on small integers.
    #[inline(always)]
    pub fn select_u8(self, a: [u8; WIDTH], b: [u8; WIDTH]) -> [u8; WIDTH] {
        let mut r = [0u8; WIDTH];
        for j in 0..WIDTH {
            r[j] = if self.0[j] != 0 { a[j] } else { b[j] };
        }
        r
    }

    /// Whether some lane is set.
    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.iter().fold(0, |a, &x| a | x) != 0
    }

    /// Whether lane `j` is set.
    #[inline(always)]
    pub fn test(self, j: usize) -> bool {
        self.0[j] != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lane_operations() {
        let a = F8([1.0, -2.0, 3.0, 4.0, f64::NAN, 0.0, -0.0, 9.0]);
        let b = F8::splat(2.0);
        assert_eq!((a + b).0[0], 3.0);
        assert_eq!((a - b).0[1], -4.0);
        assert_eq!((a * b).0[2], 6.0);
        assert_eq!((-a).0[3], -4.0);
        assert_eq!(a.abs().0[1], 2.0);
        assert_eq!(F8::splat(9.0).sqrt(), F8::splat(3.0));
        assert_eq!(b.recip(), F8::splat(0.5));
        assert_eq!(a.max(b).0, [2.0, 2.0, 3.0, 4.0, 2.0, 2.0, 2.0, 9.0]);
        assert_eq!(a.min(b).0[..4], [1.0, -2.0, 2.0, 2.0]);
        let lt = a.lt(b);
        assert!(lt.test(0) && lt.test(1) && !lt.test(2) && !lt.test(4));
        assert!(!a.ge(b).test(4) && a.ge(b).test(3) && a.le(b).test(0) && a.gt(b).test(7));
        assert_eq!(
            lt.select(F8::splat(1.0), F8::splat(0.0)).0[..3],
            [1.0, 1.0, 0.0]
        );
        assert_eq!((!lt).and(M8::splat(true)), !lt);
        assert!(lt.or(M8::splat(false)).any() && !M8::splat(false).any());
        assert_eq!(lt.select_u8([1; 8], [0; 8])[..3], [1, 1, 0]);
    }
}
