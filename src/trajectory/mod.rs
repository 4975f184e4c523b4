//! Reference trajectories: world-frame 3-DoF poses p(t) = (x, y, ψ) with ṗ and p̈, analytic where
//! possible (metres, radians, seconds; right-handed frames with angles counter-clockwise from +x,
//! docs/design.md#units-and-frames).
//!
//! Named on the command line as `NAME` or `NAME:key=value,key=value`:
//!
//! | name | path | heading ψ | default duration |
//! |---|---|---|---|
//! | `line` | straight, `speed` along `direction` | constant `heading` | 60 s |
//! | `circle` | `radius`, at `speed`, from the origin, centre (0, radius) | `heading` + `spin`·t | one lap |
//! | `figure8` | lemniscate of Gerono x = a sin ωt, y = (a/2) sin 2ωt, `size` a, `period` | `heading_amplitude`·sin ωt | one period |
//! | `spin-translate` | straight, `speed` along `direction` | `rate`·t | 60 s |
//! | `s-curve` | x = v t, y = A sin(2πx/λ): `speed` v, `amplitude` A, `wavelength` λ | the path tangent | one wavelength |
//! | `waypoints:FILE` | natural cubic spline through (t, x, y, ψ) | splined (unwrapped) | last time |
//!
//! Defaults keep every module's wheel well under v_max = 0.073 m/s for the shipped formations:
//! linear speeds ≤ 0.045 m/s, rotation rates ≤ 0.1 rad/s (≤ 0.25 rad/s on the s-curve's tight turns).

mod shapes;
mod waypoints;

use std::f64::consts::{PI, TAU};
use std::fmt;
use std::path::{Path, PathBuf};

pub use waypoints::Waypoints;

use crate::spec::{split_name, Domain, ParamError, Params};

/// Default linear speed of the generated references, m/s (55 % of v_max = 0.073 m/s).
pub const DEFAULT_SPEED: f64 = 0.04;

/// One sample of a reference: pose, velocity and acceleration in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// (x, y, ψ): metres, metres, radians.
    pub pose: [f64; 3],
    /// (ẋ, ẏ, ψ̇): m/s, m/s, rad/s.
    pub velocity: [f64; 3],
    /// (ẍ, ÿ, ψ̈): m/s², m/s², rad/s².
    pub acceleration: [f64; 3],
}

/// Why a trajectory spec or waypoint file is invalid.
#[derive(Debug, thiserror::Error)]
pub enum TrajectoryError {
    /// The name is not one of the built-in trajectories.
    #[error("unknown trajectory \"{name}\" (known: line, circle, figure8, spin-translate, s-curve, waypoints:FILE)")]
    UnknownName {
        /// The name as given.
        name: String,
    },
    /// A `key=value` parameter is malformed, unknown or out of range.
    #[error("trajectory \"{trajectory}\": parameter \"{key}\": {message}")]
    Parameter {
        /// The trajectory name.
        trajectory: String,
        /// The parameter key (or the whole item when it has no `=`).
        key: String,
        /// What is wrong, with the accepted keys or range.
        message: String,
    },
    /// The waypoint file cannot be read.
    #[error("{}: cannot read waypoint file", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The waypoint file is malformed.
    #[error("{}: {location}: {message}", file.display())]
    Waypoints {
        /// The file.
        file: PathBuf,
        /// Line, record or field where the problem is.
        location: String,
        /// What is wrong.
        message: String,
    },
}

/// A reference trajectory in the world frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Trajectory {
    /// Straight line from the origin.
    Line {
        /// Speed, m/s (> 0).
        speed: f64,
        /// Direction of travel, rad.
        direction: f64,
        /// Constant heading ψ, rad.
        heading: f64,
    },
    /// Circle through the origin with centre (0, radius), travelled counter-clockwise.
    Circle {
        /// Radius, m (> 0).
        radius: f64,
        /// Speed along the circle, m/s (> 0).
        speed: f64,
        /// Initial heading ψ(0), rad.
        heading: f64,
        /// Heading rate ψ̇ (rad/s); 0 keeps ψ fixed (a holonomic circle).
        spin: f64,
    },
    /// Lemniscate of Gerono x = a sin ωt, y = (a/2) sin 2ωt with ψ = A sin ωt.
    Figure8 {
        /// Half-width a, m (> 0).
        size: f64,
        /// Period 2π/ω, s (> 0).
        period: f64,
        /// Heading amplitude A, rad.
        heading_amplitude: f64,
    },
    /// Straight line while the heading turns steadily.
    SpinTranslate {
        /// Speed, m/s (> 0).
        speed: f64,
        /// Direction of travel, rad.
        direction: f64,
        /// Heading rate ψ̇, rad/s.
        rate: f64,
    },
    /// x = v t, y = A sin(2πx/λ), heading along the path tangent (large curvature, paper Case 4).
    SCurve {
        /// Forward speed v along x, m/s (> 0).
        speed: f64,
        /// Amplitude A, m (≥ 0).
        amplitude: f64,
        /// Wavelength λ, m (> 0).
        wavelength: f64,
    },
    /// Natural cubic spline through waypoints (times relative to the first one).
    Waypoints(Waypoints),
}

/// A trajectory's parameters: (key, domain, default in SI units), in the order of its fields.
type Table<const K: usize> = [(&'static str, Domain, f64); K];

const LINE: Table<3> = [
    ("speed", Domain::Positive, DEFAULT_SPEED),
    ("direction", Domain::Finite, 0.0),
    ("heading", Domain::Finite, 0.0),
];
const CIRCLE: Table<4> = [
    ("radius", Domain::Positive, 0.25),
    ("speed", Domain::Positive, DEFAULT_SPEED),
    ("heading", Domain::Finite, 0.0),
    ("spin", Domain::Finite, 0.0),
];
const FIGURE8: Table<3> = [
    ("size", Domain::Positive, 0.3),
    ("period", Domain::Positive, 60.0),
    ("heading_amplitude", Domain::Finite, 0.5),
];
const SPIN_TRANSLATE: Table<3> = [
    ("speed", Domain::Positive, 0.03),
    ("direction", Domain::Finite, 0.0),
    ("rate", Domain::Finite, 0.1),
];
const S_CURVE: Table<3> = [
    ("speed", Domain::Positive, 0.02),
    ("amplitude", Domain::NonNegative, 0.2),
    ("wavelength", Domain::Positive, 0.8),
];

impl Trajectory {
    /// Parses `NAME[:key=value,...]` or `waypoints:FILE` (reads the file); rejects parameter
    /// combinations whose reference is not finite (e.g. a radius so small that ω overflows).
    pub fn parse(spec: &str) -> Result<Trajectory, TrajectoryError> {
        let tr = Self::parse_unchecked(spec)?;
        let d = tr.default_duration();
        let finite = d.is_finite()
            && [0.0, 0.25 * d, 0.5 * d, d].iter().all(|&t| {
                let s = tr.sample(t);
                s.pose
                    .iter()
                    .chain(&s.velocity)
                    .chain(&s.acceleration)
                    .all(|v| v.is_finite())
            });
        if !finite {
            return Err(TrajectoryError::Parameter {
                trajectory: tr.name().to_string(),
                key: "(all)".to_string(),
                message: format!("these parameters give a non-finite reference or duration ({tr})"),
            });
        }
        Ok(tr)
    }

    fn parse_unchecked(spec: &str) -> Result<Trajectory, TrajectoryError> {
        let (name, body) = split_name(spec);
        // The variant built from the table's values, bound to the field names in table order.
        macro_rules! analytic {
            ($variant:ident, $table:expr, $($field:ident),+) => {{
                let [$($field),+] = values(name, body, $table)?;
                Trajectory::$variant { $($field),+ }
            }};
        }
        Ok(match name {
            "line" => analytic!(Line, LINE, speed, direction, heading),
            "circle" => analytic!(Circle, CIRCLE, radius, speed, heading, spin),
            "figure8" => analytic!(Figure8, FIGURE8, size, period, heading_amplitude),
            "spin-translate" => analytic!(SpinTranslate, SPIN_TRANSLATE, speed, direction, rate),
            "s-curve" => analytic!(SCurve, S_CURVE, speed, amplitude, wavelength),
            "waypoints" => {
                let file = body
                    .map(str::trim)
                    .filter(|f| !f.is_empty())
                    .ok_or_else(|| {
                        parameter_error(
                            name,
                            ParamError::missing(
                                "FILE",
                                "waypoints:FILE (CSV or JSON of t, x, y, psi)",
                            ),
                        )
                    })?;
                Trajectory::Waypoints(Waypoints::from_path(Path::new(file))?)
            }
            _ => {
                return Err(TrajectoryError::UnknownName {
                    name: name.to_string(),
                })
            }
        })
    }

    /// The short name used on the command line and in reports.
    pub fn name(&self) -> &'static str {
        match self {
            Trajectory::Line { .. } => "line",
            Trajectory::Circle { .. } => "circle",
            Trajectory::Figure8 { .. } => "figure8",
            Trajectory::SpinTranslate { .. } => "spin-translate",
            Trajectory::SCurve { .. } => "s-curve",
            Trajectory::Waypoints(_) => "waypoints",
        }
    }

    /// The parameters as (key, value) pairs in SI units, for reports (waypoints: none).
    pub fn parameters(&self) -> Vec<(&'static str, f64)> {
        match *self {
            Trajectory::Line {
                speed,
                direction,
                heading,
            } => vec![
                ("speed", speed),
                ("direction", direction),
                ("heading", heading),
            ],
            Trajectory::Circle {
                radius,
                speed,
                heading,
                spin,
            } => vec![
                ("radius", radius),
                ("speed", speed),
                ("heading", heading),
                ("spin", spin),
            ],
            Trajectory::Figure8 {
                size,
                period,
                heading_amplitude,
            } => vec![
                ("size", size),
                ("period", period),
                ("heading_amplitude", heading_amplitude),
            ],
            Trajectory::SpinTranslate {
                speed,
                direction,
                rate,
            } => vec![("speed", speed), ("direction", direction), ("rate", rate)],
            Trajectory::SCurve {
                speed,
                amplitude,
                wavelength,
            } => vec![
                ("speed", speed),
                ("amplitude", amplitude),
                ("wavelength", wavelength),
            ],
            Trajectory::Waypoints(_) => vec![],
        }
    }

    /// The natural length of the reference, s: one lap, period or wavelength, 60 s for lines.
    pub fn default_duration(&self) -> f64 {
        match self {
            Trajectory::Line { .. } | Trajectory::SpinTranslate { .. } => 60.0,
            Trajectory::Circle { radius, speed, .. } => TAU * radius / speed,
            Trajectory::Figure8 { period, .. } => *period,
            Trajectory::SCurve {
                speed, wavelength, ..
            } => wavelength / speed,
            Trajectory::Waypoints(w) => *w.times.last().unwrap_or(&0.0),
        }
    }

    /// The reference at time `t` (s).
    pub fn sample(&self, t: f64) -> Sample {
        match *self {
            Trajectory::Line {
                speed,
                direction,
                heading,
            } => shapes::line(speed, direction, heading, t),
            Trajectory::Circle {
                radius,
                speed,
                heading,
                spin,
            } => shapes::circle(radius, speed, heading, spin, t),
            Trajectory::Figure8 {
                size,
                period,
                heading_amplitude,
            } => shapes::figure8(size, period, heading_amplitude, t),
            Trajectory::SpinTranslate {
                speed,
                direction,
                rate,
            } => shapes::spin_translate(speed, direction, rate, t),
            Trajectory::SCurve {
                speed,
                amplitude,
                wavelength,
            } => shapes::s_curve(speed, amplitude, wavelength, t),
            Trajectory::Waypoints(ref w) => w.sample(t),
        }
    }
}

impl fmt::Display for Trajectory {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Trajectory::Waypoints(w) = self {
            return write!(f, "waypoints:{}", w.file.display());
        }
        let params: Vec<String> = self
            .parameters()
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        write!(f, "{}:{}", self.name(), params.join(","))
    }
}

/// The trajectory error for a bad parameter of trajectory `name`.
fn parameter_error(name: &str, e: ParamError) -> TrajectoryError {
    TrajectoryError::Parameter {
        trajectory: name.to_string(),
        key: e.key,
        message: e.message,
    }
}

/// The values of `name`'s parameters from the spec body, in the order of `keys` (key, domain,
/// default), each default where the key is not given.
fn values<const K: usize>(
    name: &str,
    body: Option<&str>,
    keys: Table<K>,
) -> Result<[f64; K], TrajectoryError> {
    let names = keys.map(|k| k.0);
    let params = Params::parse(body, &names).map_err(|e| parameter_error(name, e))?;
    let mut out = [0.0; K];
    for (v, (key, domain, default)) in out.iter_mut().zip(keys) {
        *v = params
            .number_or(key, domain, default)
            .map_err(|e| parameter_error(name, e))?;
    }
    Ok(out)
}

/// Wraps an angle to (−π, π] (radians).
///
/// The result is `a.rem_euclid(TAU)` brought into (−π, π], bit for bit; an angle with |a| < 2π
/// (every step of a simulation) skips the remainder, which is `a` itself there (fmod is exact).
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let r = if a.abs() < TAU { a } else { rem_tau(a) };
    let w = if r < 0.0 { r + TAU } else { r };
    if w > PI {
        w - TAU
    } else {
        w
    }
}

/// a % 2π, out of line: the compiler would otherwise compute the remainder (a library call) on
/// every [`wrap_angle`] and select it away, since `%` on floats counts as cheap to it.
#[cold]
#[inline(never)]
fn rem_tau(a: f64) -> f64 {
    a % TAU
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The wrap of the remainder the fast path skips: `rem_euclid` for every angle.
    fn wrap_by_rem_euclid(a: f64) -> f64 {
        let w = a.rem_euclid(TAU);
        if w > PI {
            w - TAU
        } else {
            w
        }
    }

    #[test]
    fn wrap_angle_is_the_rem_euclid_wrap_bit_for_bit() {
        let edges = [
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            -1e-20,
            PI,
            -PI,
            PI.next_up(),
            (-PI).next_down(),
            TAU,
            -TAU,
            TAU.next_down(),
            (-TAU).next_up(),
            TAU.next_up(),
            3.0 * PI,
            -7.5,
            1e17,
            -1e17,
            f64::MAX,
            f64::INFINITY,
            f64::NAN,
        ];
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let spread = (0..20_000).map(|_| {
            // xorshift: angles of every magnitude from 1e-8 to 1e4 rad, either sign.
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let u = (x >> 11) as f64 / (1u64 << 53) as f64;
            let sign = if x & 1 == 0 { 1.0 } else { -1.0 };
            sign * 10f64.powf(-8.0 + 12.0 * u)
        });
        for a in edges.into_iter().chain(spread) {
            let (got, want) = (wrap_angle(a), wrap_by_rem_euclid(a));
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "{a:e}: {got:e} vs {want:e}"
            );
        }
    }

    fn all_builtin() -> Vec<Trajectory> {
        [
            "line:direction=0.7,heading=0.3",
            "circle:spin=0.05",
            "figure8",
            "spin-translate",
            "s-curve",
        ]
        .iter()
        .map(|s| Trajectory::parse(s).unwrap())
        .collect()
    }

    /// Central differences of pose and velocity match the analytic derivatives.
    pub(super) fn check_derivatives(tr: &Trajectory, times: &[f64], tol: f64) {
        let h = 1e-5;
        for &t in times {
            let (a, b, s) = (tr.sample(t - h), tr.sample(t + h), tr.sample(t));
            for c in 0..3 {
                let dv = (b.pose[c] - a.pose[c]) / (2.0 * h);
                let da = (b.velocity[c] - a.velocity[c]) / (2.0 * h);
                assert!(
                    (dv - s.velocity[c]).abs() < tol,
                    "{tr} t={t} coordinate {c}: velocity {} vs finite difference {dv}",
                    s.velocity[c]
                );
                assert!(
                    (da - s.acceleration[c]).abs() < tol,
                    "{tr} t={t} coordinate {c}: acceleration {} vs finite difference {da}",
                    s.acceleration[c]
                );
            }
        }
    }

    #[test]
    fn analytic_derivatives_match_finite_differences() {
        for tr in all_builtin() {
            let d = tr.default_duration();
            let times: Vec<f64> = (1..40).map(|k| d * k as f64 / 40.0 + 0.013).collect();
            check_derivatives(&tr, &times, 1e-7);
        }
    }

    #[test]
    fn defaults_respect_the_module_speed_limit() {
        for tr in all_builtin() {
            let d = tr.default_duration();
            for k in 0..=1000 {
                let v = tr.sample(d * k as f64 / 1000.0).velocity;
                assert!(
                    v[0].hypot(v[1]) <= 0.045 + 1e-12,
                    "{tr}: speed {}",
                    v[0].hypot(v[1])
                );
                assert!(v[2].abs() <= 0.25 + 1e-12, "{tr}: rate {}", v[2]);
            }
        }
    }

    #[test]
    fn circle_closes_and_s_curve_heading_is_the_tangent() {
        let c = Trajectory::parse("circle:radius=0.25").unwrap();
        let end = c.sample(c.default_duration()).pose;
        assert!(end[0].abs() < 1e-12 && end[1].abs() < 1e-12);
        let top = c.sample(c.default_duration() / 2.0).pose;
        assert!((top[1] - 0.5).abs() < 1e-12);
        let s = Trajectory::parse("s-curve").unwrap();
        for k in 0..50 {
            let p = s.sample(k as f64 * 0.7);
            assert!((p.pose[2] - p.velocity[1].atan2(p.velocity[0])).abs() < 1e-12);
        }
    }

    #[test]
    fn bad_specs_are_errors_naming_the_parameter() {
        let cases = [
            ("nope", "unknown trajectory"),
            ("circle:radius=0", "\"radius\""),
            ("circle:radius=-1", "> 0"),
            ("line:speed=NaN", "\"speed\""),
            ("line:speed=inf", "finite"),
            ("figure8:width=2", "unknown parameter"),
            ("figure8:size", "key=value"),
            ("s-curve:amplitude=abc", "not a number"),
            ("waypoints:", "FILE"),
            ("waypoints:/no/such/file.csv", "cannot read"),
            ("circle:radius=1e-320", "non-finite"),
            ("figure8:size=1e300,period=1e-300", "non-finite"),
        ];
        for (spec, needle) in cases {
            let e = Trajectory::parse(spec).unwrap_err().to_string();
            assert!(e.contains(needle), "{spec}: {e}");
        }
    }

    #[test]
    fn wrap_angle_is_in_the_half_open_interval() {
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((wrap_angle(0.1 - 4.0 * TAU) - 0.1).abs() < 1e-12);
    }
}
