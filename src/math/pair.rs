//! Two values at a time, each with exactly the bits of the one-value function: a lane type for
//! loops that advance two independent computations in step, and [`sin_cos`] of two arguments.
//!
//! [`F2`]'s operations are the IEEE operations of each lane (no fused multiply-add, no
//! reassociation), so a computation written on `F2` gives each lane the bits the same computation
//! on `f64` gives; the compiler packs them into SSE2 registers. [`sin_cos`] follows the `libm`
//! crate's `sincos` (fdlibm's kernels and its reduction by π/2 for |x| < 2²⁰·π/2) operation for
//! operation, and hands every lane outside the two paths it vectorizes (tiny, huge or non-finite
//! arguments, and the reductions that cancel) to [`super::sin_cos`] itself.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Two `f64` lanes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct F2(pub [f64; 2]);

impl F2 {
    /// Both lanes `x`.
    #[inline(always)]
    pub(crate) fn splat(x: f64) -> F2 {
        F2([x, x])
    }

    /// Lane-wise `f(a, b)`.
    #[cfg(not(target_arch = "x86_64"))]
    #[inline(always)]
    fn zip(self, o: F2, f: impl Fn(f64, f64) -> f64) -> F2 {
        F2([f(self.0[0], o.0[0]), f(self.0[1], o.0[1])])
    }

    /// Lane-wise `f(a)`.
    #[inline(always)]
    pub(crate) fn map(self, f: impl Fn(f64) -> f64) -> F2 {
        F2([f(self.0[0]), f(self.0[1])])
    }

    /// Lane-wise |x|.
    #[inline(always)]
    pub(crate) fn abs(self) -> F2 {
        self.map(f64::abs)
    }

    /// Lane-wise `if self < o { a } else { b }`.
    #[inline(always)]
    pub(crate) fn lt_select(self, o: F2, a: F2, b: F2) -> F2 {
        F2([0, 1].map(|l| if self.0[l] < o.0[l] { a.0[l] } else { b.0[l] }))
    }

    /// Lane-wise `if self > o { a } else { b }`.
    #[inline(always)]
    pub(crate) fn gt_select(self, o: F2, a: F2, b: F2) -> F2 {
        F2([0, 1].map(|l| if self.0[l] > o.0[l] { a.0[l] } else { b.0[l] }))
    }
}

/// The SSE2 operations of x86-64's baseline (every x86-64 processor has them): the same IEEE
/// operation in each lane as the scalar one, without relying on the compiler to pack the lanes.
#[cfg(target_arch = "x86_64")]
mod sse2 {
    use super::F2;
    use std::arch::x86_64::{__m128d, _mm_add_pd, _mm_div_pd, _mm_mul_pd, _mm_sub_pd};

    #[inline(always)]
    fn v(x: F2) -> __m128d {
        // SAFETY: [f64; 2] and __m128d have the same size, and every bit pattern is valid for both.
        unsafe { std::mem::transmute::<[f64; 2], __m128d>(x.0) }
    }

    #[inline(always)]
    fn f(x: __m128d) -> F2 {
        // SAFETY: as in `v`.
        F2(unsafe { std::mem::transmute::<__m128d, [f64; 2]>(x) })
    }

    /// Lane-wise a + b.
    #[inline(always)]
    #[allow(unused_unsafe)]
    pub(super) fn add(a: F2, b: F2) -> F2 {
        // SAFETY: SSE2 is part of every x86-64 target.
        f(unsafe { _mm_add_pd(v(a), v(b)) })
    }

    /// Lane-wise a − b.
    #[inline(always)]
    #[allow(unused_unsafe)]
    pub(super) fn sub(a: F2, b: F2) -> F2 {
        // SAFETY: SSE2 is part of every x86-64 target.
        f(unsafe { _mm_sub_pd(v(a), v(b)) })
    }

    /// Lane-wise a · b.
    #[inline(always)]
    #[allow(unused_unsafe)]
    pub(super) fn mul(a: F2, b: F2) -> F2 {
        // SAFETY: SSE2 is part of every x86-64 target.
        f(unsafe { _mm_mul_pd(v(a), v(b)) })
    }

    /// Lane-wise a / b.
    #[inline(always)]
    #[allow(unused_unsafe)]
    pub(super) fn div(a: F2, b: F2) -> F2 {
        // SAFETY: SSE2 is part of every x86-64 target.
        f(unsafe { _mm_div_pd(v(a), v(b)) })
    }
}

/// The same operations lane by lane elsewhere.
#[cfg(not(target_arch = "x86_64"))]
mod sse2 {
    use super::F2;

    pub(super) fn add(a: F2, b: F2) -> F2 {
        a.zip(b, |x, y| x + y)
    }

    pub(super) fn sub(a: F2, b: F2) -> F2 {
        a.zip(b, |x, y| x - y)
    }

    pub(super) fn mul(a: F2, b: F2) -> F2 {
        a.zip(b, |x, y| x * y)
    }

    pub(super) fn div(a: F2, b: F2) -> F2 {
        a.zip(b, |x, y| x / y)
    }
}

impl Add for F2 {
    type Output = F2;
    #[inline(always)]
    fn add(self, o: F2) -> F2 {
        sse2::add(self, o)
    }
}

impl Sub for F2 {
    type Output = F2;
    #[inline(always)]
    fn sub(self, o: F2) -> F2 {
        sse2::sub(self, o)
    }
}

impl Mul for F2 {
    type Output = F2;
    #[inline(always)]
    fn mul(self, o: F2) -> F2 {
        sse2::mul(self, o)
    }
}

impl Div for F2 {
    type Output = F2;
    #[inline(always)]
    fn div(self, o: F2) -> F2 {
        sse2::div(self, o)
    }
}

impl Neg for F2 {
    type Output = F2;
    #[inline(always)]
    fn neg(self) -> F2 {
        self.map(|a| -a)
    }
}

// fdlibm's constants (the `libm` crate's rem_pio2, k_sin and k_cos).
const TO_INT: f64 = 1.5 / f64::EPSILON;
const INV_PIO2: f64 = f64::from_bits(0x3FE4_5F30_6DC9_C883);
const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
const PIO2_1T: f64 = f64::from_bits(0x3DD0_B461_1A62_6331);
const S1: f64 = f64::from_bits(0xBFC5_5555_5555_5549);
const S2: f64 = f64::from_bits(0x3F81_1111_1110_F8A6);
const S3: f64 = f64::from_bits(0xBF2A_01A0_19C1_61D5);
const S4: f64 = f64::from_bits(0x3EC7_1DE3_57B1_FE7D);
const S5: f64 = f64::from_bits(0xBE5A_E5E6_8A2B_9CEB);
const S6: f64 = f64::from_bits(0x3DE5_D93A_5ACF_D57C);
const C1: f64 = f64::from_bits(0x3FA5_5555_5555_554C);
const C2: f64 = f64::from_bits(0xBF56_C16C_16C1_5177);
const C3: f64 = f64::from_bits(0x3EFA_01A0_19CB_1590);
const C4: f64 = f64::from_bits(0xBE92_7E4F_809C_52AD);
const C5: f64 = f64::from_bits(0x3E21_EE9E_BDB4_B1C4);
const C6: f64 = f64::from_bits(0xBDA8_FAE9_BE88_38D4);

/// How one lane's argument is reduced: `Some((n, y0, y1))` with x ≈ nπ/2 + y0 + y1 (n = 0, y = x
/// for |x| ≲ π/4), or `None` when the lane goes to the one-value function.
#[inline(always)]
fn reduce(x: f64) -> Option<(i32, f64, f64)> {
    let ix = ((x.to_bits() >> 32) as u32) & 0x7fff_ffff;
    if ix <= 0x3fe9_21fb {
        // |x| ≲ π/4: no reduction; below 2⁻²⁷·√2 the one-value function returns (x, 1).
        return (ix >= 0x3e46_a09e).then_some((0, x, 0.0));
    }
    if ix <= 0x401c_463b {
        // |x| ≲ 9π/4: n from the high word, as fdlibm picks it; its cancelling cases (x near
        // π/2, π, 3π/2, 2π) go to the one-value function.
        if (ix <= 0x400f_6a7a && (ix & 0xfffff) == 0x921fb)
            || ix == 0x4012_d97c
            || ix == 0x4019_21fb
        {
            return None;
        }
        let m = if ix <= 0x4002_d97c {
            1
        } else if ix <= 0x400f_6a7a {
            2
        } else if ix <= 0x4015_fdbc {
            3
        } else {
            4
        };
        let n = if x.is_sign_negative() { -m } else { m };
        let f_n = n as f64;
        let z = x - f_n * PIO2_1;
        let w = f_n * PIO2_1T;
        let y0 = z - w;
        return Some((n, y0, (z - y0) - w));
    }
    if ix >= 0x4139_21fb {
        return None;
    }
    // |x| < 2²⁰·π/2: n = rint(x·2/π); one round of the reduction unless it cancels.
    let f_n = (x * INV_PIO2 + TO_INT) - TO_INT;
    let r = x - f_n * PIO2_1;
    let w = f_n * PIO2_1T;
    let y0 = r - w;
    let ey = ((y0.to_bits() >> 52) & 0x7ff) as i32;
    ((ix >> 20) as i32 - ey <= 16).then_some((f_n as i32, y0, (r - y0) - w))
}

/// (sin x, cos x) of each lane of `x` (rad): the bits of [`super::sin_cos`] of each lane.
#[inline(always)]
pub(crate) fn sin_cos(x: F2) -> (F2, F2) {
    let (Some((n0, a0, b0)), Some((n1, a1, b1))) = (reduce(x.0[0]), reduce(x.0[1])) else {
        let ([s0, c0], [s1, c1]) = (
            <[f64; 2]>::from(super::sin_cos(x.0[0])),
            <[f64; 2]>::from(super::sin_cos(x.0[1])),
        );
        return (F2([s0, s1]), F2([c0, c1]));
    };
    let (y, t) = (F2([a0, a1]), F2([b0, b1]));
    // fdlibm's k_sin (the reduced form, and the unreduced one for n = 0 with y1 = 0) and k_cos.
    let z = y * y;
    let w = z * z;
    let r = F2::splat(S2)
        + z * (F2::splat(S3) + z * F2::splat(S4))
        + z * w * (F2::splat(S5) + z * F2::splat(S6));
    let v = z * y;
    let sin_reduced = y - ((z * (F2::splat(0.5) * t - v * r) - t) - v * F2::splat(S1));
    let sin_plain = y + v * (F2::splat(S1) + z * r);
    let rc = z * (F2::splat(C1) + z * (F2::splat(C2) + z * F2::splat(C3)))
        + w * w * (F2::splat(C4) + z * (F2::splat(C5) + z * F2::splat(C6)));
    let hz = F2::splat(0.5) * z;
    let wc = F2::splat(1.0) - hz;
    let cos = wc + (((F2::splat(1.0) - wc) - hz) + (z * rc - y * t));
    let lane = |l: usize, n: i32| {
        // n = 0 only for |x| ≲ π/4, which fdlibm does not reduce (k_sin's plain form).
        let s = if n == 0 {
            sin_plain.0[l]
        } else {
            sin_reduced.0[l]
        };
        let c = cos.0[l];
        match n & 3 {
            0 => (s, c),
            1 => (c, -s),
            2 => (-s, -c),
            _ => (-c, s),
        }
    };
    let ((s0, c0), (s1, c1)) = (lane(0, n0), lane(1, n1));
    (F2([s0, s1]), F2([c0, c1]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{rngs::StdRng, Rng, SeedableRng};

    fn check(x: [f64; 2]) {
        let (s, c) = sin_cos(F2(x));
        for l in 0..2 {
            let (es, ec) = super::super::sin_cos(x[l]);
            assert_eq!(
                (s.0[l].to_bits(), c.0[l].to_bits()),
                (es.to_bits(), ec.to_bits()),
                "lane {l} of {x:?} ({:e})",
                x[l]
            );
        }
    }

    #[test]
    fn every_lane_has_the_one_value_functions_bits() {
        let mut rng = StdRng::seed_from_u64(25);
        // Uniform over the ranges the vector paths take, log-uniform magnitudes, and both.
        for _ in 0..400_000 {
            let a = rng.random_range(-8.0..8.0);
            let b = rng.random_range(-1.0f64..1.0) * 10f64.powf(rng.random_range(-12.0..7.0));
            check([a, b]);
            check([b, a]);
        }
    }

    #[test]
    fn the_edges_of_every_path_have_the_one_value_functions_bits() {
        // Around the high-word thresholds of fdlibm's reduction, its cancelling cases, the
        // multiples of π/4, zeros, tiny, huge and non-finite arguments.
        let mut xs = vec![
            0.0,
            -0.0,
            1e-300,
            5e-324,
            f64::INFINITY,
            f64::NAN,
            1e300,
            -1e22,
        ];
        for hw in [
            0x3e46_a09eu64,
            0x3fe9_21fb,
            0x4002_d97c,
            0x400f_6a7a,
            0x4015_fdbc,
            0x401c_463b,
            0x4139_21fb,
            0x3ff9_21fb,
            0x4009_21fb,
            0x4012_d97c,
            0x4019_21fb,
        ] {
            for lo in [0u64, 1, 0x5440_0000, 0x5444_2d18, 0xffff_ffff] {
                for d in [-1i64, 0, 1] {
                    let bits = ((hw << 32) | lo) as i64 + d;
                    xs.push(f64::from_bits(bits as u64));
                }
            }
        }
        for k in -64..=64 {
            let q = k as f64 * std::f64::consts::FRAC_PI_4;
            xs.extend([q, q.next_up(), q.next_down()]);
        }
        let all: Vec<f64> = xs.iter().flat_map(|&x| [x, -x]).collect();
        for &a in &all {
            for &b in &[0.3, a, -2.5, 1e-9] {
                check([a, b]);
                check([b, a]);
            }
        }
    }

    #[test]
    fn lane_operations_are_the_scalar_ones() {
        let (a, b) = (F2([1.5, -0.25]), F2([3.0, 1e-300]));
        assert_eq!((a + b).0, [4.5, -0.25 + 1e-300]);
        assert_eq!((a - b).0, [-1.5, -0.25 - 1e-300]);
        assert_eq!((a * b).0, [4.5, -0.25 * 1e-300]);
        assert_eq!((a / b).0, [0.5, -0.25 / 1e-300]);
        assert_eq!((-a).0, [-1.5, 0.25]);
        assert_eq!(a.abs().0, [1.5, 0.25]);
        assert_eq!(a.lt_select(b, F2::splat(1.0), F2::splat(2.0)).0, [1.0, 1.0]);
        assert_eq!(a.gt_select(b, F2::splat(1.0), F2::splat(2.0)).0, [2.0, 2.0]);
        let nan = F2([f64::NAN, 0.0]);
        assert_eq!(nan.gt_select(F2::splat(0.0), a, b).0, [3.0, 1e-300]);
    }
}
