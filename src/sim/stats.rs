//! Tracking-error statistics, written once for every run: the per-DoF error triple and its
//! RMS / maximum over a window of steps, plus the initial and final errors.

use serde::Serialize;

use crate::trajectory::wrap_angle;

/// Errors per DoF: x and y in metres (world frame), heading in radians.
///
/// Serialized as `{"x": m, "y": m, "heading": rad}` for every run (structure and lone module).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct DofError {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// Heading (ψ of a structure, θ of a lone module), rad.
    pub heading: f64,
}

impl From<[f64; 3]> for DofError {
    fn from(a: [f64; 3]) -> DofError {
        DofError {
            x: a[0],
            y: a[1],
            heading: a[2],
        }
    }
}

impl From<DofError> for [f64; 3] {
    fn from(e: DofError) -> [f64; 3] {
        [e.x, e.y, e.heading]
    }
}

impl std::ops::Index<usize> for DofError {
    type Output = f64;

    /// Component `c`: 0 = x (m), 1 = y (m), 2 = heading (rad).
    fn index(&self, c: usize) -> &f64 {
        match c {
            0 => &self.x,
            1 => &self.y,
            2 => &self.heading,
            _ => panic!("DofError has three components, not {}", c + 1),
        }
    }
}

/// Tracking error reference − pose in the world frame (m, m, rad), the heading wrapped to (−π, π].
pub fn pose_error(reference: [f64; 3], pose: [f64; 3]) -> [f64; 3] {
    [
        reference[0] - pose[0],
        reference[1] - pose[1],
        wrap_angle(reference[2] - pose[2]),
    ]
}

/// `peak.max(x.abs())` for a running peak `peak` that is a maximum of magnitudes (never NaN, never
/// −0.0), by one comparison: `|x|` is never −0.0 either, so ties are the same bits, and a NaN `x`
/// leaves the peak as `f64::max` does.
#[inline(always)]
pub(crate) fn peak_magnitude(peak: f64, x: f64) -> f64 {
    let a = x.abs();
    if a > peak {
        a
    } else {
        peak
    }
}

/// Accumulates the error of each step; the RMS and maximum cover the steps k ≥ `window_start`.
#[derive(Debug, Clone)]
pub struct ErrorStats {
    window_start: usize,
    count: usize,
    sum_sq: [f64; 3],
    max: [f64; 3],
    initial: [f64; 3],
}

/// The figures of [`ErrorStats`] at the end of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorSummary {
    /// First step of the window, control steps.
    pub window_start: usize,
    /// RMS of the error over the window.
    pub rms: DofError,
    /// Largest |error| over the window.
    pub max: DofError,
    /// |error| at the end of the run.
    pub final_error: DofError,
    /// |error| at step 0.
    pub initial: DofError,
}

impl ErrorStats {
    /// Statistics whose window starts at step `window_start` (0: the whole run).
    pub fn new(window_start: usize) -> ErrorStats {
        ErrorStats {
            window_start,
            count: 0,
            sum_sq: [0.0; 3],
            max: [0.0; 3],
            initial: [0.0; 3],
        }
    }

    /// The statistics with these running figures: `count` steps in the window from
    /// `window_start`, their per-coordinate sums of squares and peaks, and step 0's |error|.
    pub(crate) fn from_parts(
        window_start: usize,
        count: usize,
        sum_sq: [f64; 3],
        max: [f64; 3],
        initial: [f64; 3],
    ) -> ErrorStats {
        ErrorStats {
            window_start,
            count,
            sum_sq,
            max,
            initial,
        }
    }

    /// Adds the error `e` (m, m, rad) of step `k`.
    pub fn add(&mut self, k: usize, e: [f64; 3]) {
        if k == 0 {
            self.initial = e.map(f64::abs);
        }
        if k < self.window_start {
            return;
        }
        self.count += 1;
        for (c, &x) in e.iter().enumerate() {
            self.sum_sq[c] += x * x;
            self.max[c] = peak_magnitude(self.max[c], x);
        }
    }

    /// The summary of a recorded series of per-step errors (m, m, rad) over the steps
    /// k ≥ `window_start`, its last entry taken as the final error.
    pub fn of_series(errors: &[[f64; 3]], window_start: usize) -> ErrorSummary {
        let mut stats = ErrorStats::new(window_start);
        for (k, e) in errors.iter().enumerate() {
            stats.add(k, *e);
        }
        stats.finish(errors.last().copied().unwrap_or([0.0; 3]))
    }

    /// The summary, with `final_error` the error after the last step (m, m, rad).
    pub fn finish(&self, final_error: [f64; 3]) -> ErrorSummary {
        let window = self.count.max(1) as f64;
        ErrorSummary {
            window_start: self.window_start,
            rms: self.sum_sq.map(|s| (s / window).sqrt()).into(),
            max: self.max.into(),
            final_error: final_error.map(f64::abs).into(),
            initial: self.initial.into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_peak_of_magnitudes_is_f64_max_bit_for_bit() {
        let values = [
            0.0,
            -0.0,
            1.5,
            -1.5,
            f64::MIN_POSITIVE,
            -5e-324,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
        ];
        // Running peaks as the accumulators reach them: from 0 by magnitudes only.
        for peak in [0.0, 5e-324, 1.5, 2.0, f64::INFINITY] {
            for x in values {
                let want = peak.max(x.abs());
                assert_eq!(
                    peak_magnitude(peak, x).to_bits(),
                    want.to_bits(),
                    "{peak} {x}"
                );
            }
        }
    }

    #[test]
    fn a_series_summary_covers_its_window_and_ends_at_its_last_entry() {
        let errors = [[3.0, 0.0, 0.0], [1.0, -2.0, 0.5], [-1.0, 2.0, 0.0]];
        let whole = ErrorStats::of_series(&errors, 0);
        assert_eq!(whole.max, DofError::from([3.0, 2.0, 0.5]));
        assert!((whole.rms.x - (11.0f64 / 3.0).sqrt()).abs() < 1e-15);
        let late = ErrorStats::of_series(&errors, 1);
        assert_eq!(late.max, DofError::from([1.0, 2.0, 0.5]));
        assert_eq!(late.final_error, DofError::from([1.0, 2.0, 0.0]));
        assert_eq!(late.initial.x, 3.0);
    }

    #[test]
    fn the_window_leaves_out_the_first_steps_but_not_the_initial_error() {
        let mut s = ErrorStats::new(2);
        for (k, e) in [
            [9.0, -9.0, 9.0],
            [8.0, 8.0, 8.0],
            [3.0, 0.0, -1.0],
            [-4.0, 0.0, 1.0],
        ]
        .into_iter()
        .enumerate()
        {
            s.add(k, e);
        }
        let r = s.finish([-0.5, 0.25, -2.0]);
        assert_eq!(r.window_start, 2);
        assert_eq!(r.rms, DofError::from([12.5f64.sqrt(), 0.0, 1.0]));
        assert_eq!(r.max, DofError::from([4.0, 0.0, 1.0]));
        assert_eq!(r.initial, DofError::from([9.0, 9.0, 9.0]));
        assert_eq!(r.final_error, DofError::from([0.5, 0.25, 2.0]));
        // Window 0: every step counts.
        let mut all = ErrorStats::new(0);
        all.add(0, [2.0, 0.0, 0.0]);
        all.add(1, [0.0, 0.0, 0.0]);
        assert_eq!(all.finish([0.0; 3]).rms.x, 2.0f64.sqrt());
    }

    #[test]
    fn dof_error_serializes_with_heading_and_indexes_like_an_array() {
        let e = DofError::from([1.0, 2.0, 3.0]);
        assert_eq!(
            serde_json::to_string(&e).unwrap(),
            r#"{"x":1.0,"y":2.0,"heading":3.0}"#
        );
        assert_eq!([e[0], e[1], e[2]], <[f64; 3]>::from(e));
        let wrapped = pose_error([0.0, 0.0, 3.1], [1.0, -1.0, -3.1]);
        assert!((wrapped[2] - (6.2 - std::f64::consts::TAU)).abs() < 1e-12);
        assert_eq!(&wrapped[..2], &[-1.0, 1.0]);
    }
}
