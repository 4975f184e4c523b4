//! A minimal complex number: the floor problem writes module positions as p = x + j·y and wheel
//! directions as w = e^{j·2θ}, and needs only products, conjugates and moduli of them.

/// A complex number re + j·im (units those of the quantity it stands for).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Complex {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Complex {
    /// 0 + j·0.
    pub const ZERO: Complex = Complex { re: 0.0, im: 0.0 };

    /// re + j·im.
    #[inline]
    pub const fn new(re: f64, im: f64) -> Complex {
        Complex { re, im }
    }

    /// e^{j·angle} = cos + j·sin from a precomputed (sin, cos) pair of `angle` (radians).
    #[inline]
    pub const fn from_sin_cos(sin: f64, cos: f64) -> Complex {
        Complex { re: cos, im: sin }
    }

    /// The complex conjugate re − j·im.
    #[inline]
    pub fn conj(self) -> Complex {
        Complex {
            re: self.re,
            im: -self.im,
        }
    }

    /// j·self = −im + j·re (a quarter turn).
    #[inline]
    pub fn times_j(self) -> Complex {
        Complex {
            re: -self.im,
            im: self.re,
        }
    }

    /// The real part of conj(self) · o, i.e. the dot product of the two as plane vectors.
    #[inline]
    pub fn dot(self, o: Complex) -> f64 {
        self.re * o.re + self.im * o.im
    }

    /// The modulus |self| = √(re² + im²).
    #[inline]
    pub fn abs(self) -> f64 {
        (self.re * self.re + self.im * self.im).sqrt()
    }
}

impl std::ops::Mul for Complex {
    type Output = Complex;

    /// The product (a + jb)(c + jd) = (ac − bd) + j(ad + bc).
    #[inline]
    fn mul(self, o: Complex) -> Complex {
        Complex {
            re: self.re * o.re - self.im * o.im,
            im: self.re * o.im + self.im * o.re,
        }
    }
}

impl std::ops::Add for Complex {
    type Output = Complex;

    /// The sum, part by part.
    #[inline]
    fn add(self, o: Complex) -> Complex {
        Complex {
            re: self.re + o.re,
            im: self.im + o.im,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_and_moduli_follow_the_algebra() {
        let (a, b) = (Complex::new(1.0, 2.0), Complex::new(-3.0, 0.5));
        assert_eq!(a * b, Complex::new(-4.0, -5.5));
        assert_eq!(a + b, Complex::new(-2.0, 2.5));
        assert_eq!(a.conj(), Complex::new(1.0, -2.0));
        assert_eq!(a.times_j(), Complex::new(0.0, 1.0) * a);
        assert_eq!(a.dot(b), (a.conj() * b).re);
        assert_eq!(Complex::new(3.0, -4.0).abs(), 5.0);
        let w = Complex::from_sin_cos(0.6f64.sin(), 0.6f64.cos());
        assert!((w.abs() - 1.0).abs() < 1e-15 && Complex::ZERO.abs() == 0.0);
    }
}
