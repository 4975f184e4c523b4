//! The analytic references: pose, velocity and acceleration in closed form at time t (s).

use crate::math;
use std::f64::consts::TAU;

use super::Sample;

/// Straight line from the origin at `speed` (m/s) along `direction` (rad), constant `heading` (rad).
pub(super) fn line(speed: f64, direction: f64, heading: f64, t: f64) -> Sample {
    let (s, c) = math::sin_cos(direction);
    Sample {
        pose: [speed * t * c, speed * t * s, heading],
        velocity: [speed * c, speed * s, 0.0],
        acceleration: [0.0; 3],
    }
}

/// Counter-clockwise circle of `radius` (m) through the origin, centre (0, radius), at `speed`
/// (m/s); ψ = `heading` + `spin`·t (rad, rad/s).
pub(super) fn circle(radius: f64, speed: f64, heading: f64, spin: f64, t: f64) -> Sample {
    let w = speed / radius;
    let (s, c) = math::sin_cos(w * t);
    Sample {
        pose: [radius * s, radius * (1.0 - c), heading + spin * t],
        velocity: [speed * c, speed * s, spin],
        acceleration: [-speed * w * s, speed * w * c, 0.0],
    }
}

/// Lemniscate of Gerono x = a sin ωt, y = (a/2) sin 2ωt (a = `size` m, ω = 2π/`period` s⁻¹),
/// ψ = `heading_amplitude`·sin ωt (rad).
pub(super) fn figure8(size: f64, period: f64, heading_amplitude: f64, t: f64) -> Sample {
    let w = TAU / period;
    // Both sines and cosines at once (the bits of math::sin_cos of each).
    let (s, c) = math::pair::sin_cos(math::pair::F2([w * t, 2.0 * w * t]));
    let ([s1, s2], [c1, c2]) = (s.0, c.0);
    Sample {
        pose: [size * s1, 0.5 * size * s2, heading_amplitude * s1],
        velocity: [size * w * c1, size * w * c2, heading_amplitude * w * c1],
        acceleration: [
            -size * w * w * s1,
            -2.0 * size * w * w * s2,
            -heading_amplitude * w * w * s1,
        ],
    }
}

/// Straight line at `speed` (m/s) along `direction` (rad) while ψ = `rate`·t (rad/s).
pub(super) fn spin_translate(speed: f64, direction: f64, rate: f64, t: f64) -> Sample {
    let (s, c) = math::sin_cos(direction);
    Sample {
        pose: [speed * t * c, speed * t * s, rate * t],
        velocity: [speed * c, speed * s, rate],
        acceleration: [0.0; 3],
    }
}

/// x = v t, y = A sin(2πx/λ) (v = `speed` m/s, A = `amplitude` m, λ = `wavelength` m), heading
/// along the path tangent.
pub(super) fn s_curve(speed: f64, amplitude: f64, wavelength: f64, t: f64) -> Sample {
    let k = TAU / wavelength;
    let x = speed * t;
    let (s, c) = math::sin_cos(k * x);
    // g = dy/dx and its x-derivatives; ψ = atan g.
    let g = amplitude * k * c;
    let g1 = -amplitude * k * k * s;
    let g2 = -amplitude * k * k * k * c;
    let q = 1.0 + g * g;
    Sample {
        pose: [x, amplitude * s, math::atan(g)],
        velocity: [speed, speed * g, speed * g1 / q],
        acceleration: [
            0.0,
            speed * speed * g1,
            speed * speed * (g2 * q - 2.0 * g * g1 * g1) / (q * q),
        ],
    }
}
