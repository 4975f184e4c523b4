//! Where the lone modules start: a start file or seeded random poses around the object.
//!
//! Start file (JSON): `{"modules": [{"id": "r0", "x": 0.6, "y": 0.1, "theta": 0.0}, ...]}`, world
//! frame, metres and radians (`theta`, the wheel heading, defaults to 0; `id` to the index). Unknown
//! fields are an error. On the command line: `FILE` or `random:seed=S[,n=N]`.

use crate::math;
use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use serde::Deserialize;

use super::{AggregateError, Object};
use crate::formation::DOCK_TOLERANCE;
use crate::spec::{split_name, ParamError, Params};

/// One lone module's starting pose.
#[derive(Debug, Clone, PartialEq)]
pub struct StartPose {
    /// Module id.
    pub id: String,
    /// Pose (x m, y m, wheel heading θ rad), world frame.
    pub pose: [f64; 3],
}

/// How to choose the starting poses.
#[derive(Debug, Clone, PartialEq)]
pub enum StartSpec {
    /// Read them from a JSON file.
    File(PathBuf),
    /// `n` modules (default: one per slot) at seeded random poses around the object.
    Random {
        /// Seed of the random poses.
        seed: u64,
        /// Number of modules (None: as many as slots).
        n: Option<usize>,
    },
}

impl StartSpec {
    /// Parses `random:seed=S[,n=N]` (or `random`, with the default seed); anything else is a file.
    pub fn parse(spec: &str) -> Result<StartSpec, AggregateError> {
        let (name, body) = split_name(spec);
        if name != "random" {
            return Ok(StartSpec::File(PathBuf::from(spec)));
        }
        let bad = |e: ParamError| AggregateError::StartSpec {
            spec: spec.to_string(),
            message: e.to_string(),
        };
        let params = Params::parse(body, &["seed", "n"]).map_err(bad)?;
        let seed = params
            .whole("seed", 0..=u64::MAX)
            .map_err(bad)?
            .unwrap_or(crate::optimize::DEFAULT_SEED);
        let n = params
            .whole("n", 1..=1000)
            .map_err(bad)?
            .map(|n| n as usize);
        Ok(StartSpec::Random { seed, n })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StartFile {
    modules: Vec<StartEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StartEntry {
    #[serde(default)]
    id: Option<String>,
    x: f64,
    y: f64,
    #[serde(default)]
    theta: Option<f64>,
}

/// Reads a start file (see the module docs); checks numbers and ids, not overlaps.
pub fn read_start_file(path: &Path) -> Result<Vec<StartPose>, AggregateError> {
    let file = path.display().to_string();
    let bad = |field: String, message: String| AggregateError::StartFile {
        file: file.clone(),
        field,
        message,
    };
    let text =
        std::fs::read_to_string(path).map_err(|e| bad(".".into(), format!("cannot read: {e}")))?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        bad(
            ".".into(),
            format!(
                "malformed JSON at line {}, column {}: {e}",
                e.line(),
                e.column()
            ),
        )
    })?;
    let raw: StartFile = serde_path_to_error::deserialize(&value).map_err(|e| {
        let field = e.path().to_string();
        bad(field, e.into_inner().to_string())
    })?;
    if raw.modules.is_empty() {
        return Err(bad("modules".into(), "no modules".into()));
    }
    let mut out = Vec::with_capacity(raw.modules.len());
    for (i, m) in raw.modules.into_iter().enumerate() {
        let id = m.id.unwrap_or_else(|| format!("r{i}"));
        if id.is_empty() {
            return Err(bad(format!("modules[{i}].id"), "must not be empty".into()));
        }
        if out.iter().any(|s: &StartPose| s.id == id) {
            return Err(bad(
                format!("modules[{i}].id"),
                format!("duplicate id \"{id}\""),
            ));
        }
        let theta = m.theta.unwrap_or(0.0);
        for (name, v) in [("x", m.x), ("y", m.y), ("theta", theta)] {
            if !v.is_finite() {
                return Err(bad(
                    format!("modules[{i}].{name}"),
                    format!("{v} must be finite"),
                ));
            }
        }
        out.push(StartPose {
            id,
            pose: [m.x, m.y, theta],
        });
    }
    Ok(out)
}

/// `n` seeded random poses in an annulus about `centre` (m) from `inner` to `outer` radius (m),
/// centres at least `spacing` (m) apart, headings uniform; errors if they do not fit.
pub fn random_start(
    n: usize,
    seed: u64,
    centre: [f64; 2],
    inner: f64,
    outer: f64,
    spacing: f64,
) -> Result<Vec<StartPose>, AggregateError> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut out: Vec<StartPose> = Vec::with_capacity(n);
    let mut tries = 0usize;
    while out.len() < n {
        tries += 1;
        if tries > 200_000 {
            return Err(AggregateError::StartSpec {
                spec: format!("random:seed={seed},n={n}"),
                message: format!(
                    "could not place {n} modules {spacing} m apart between {inner:.3} and {outer:.3} m from the object"
                ),
            });
        }
        // Uniform over the annulus's area.
        let u: f64 = rng.random();
        let r = (inner * inner + u * (outer * outer - inner * inner)).sqrt();
        let a = rng.random::<f64>() * std::f64::consts::TAU;
        let p = [centre[0] + r * math::cos(a), centre[1] + r * math::sin(a)];
        if out
            .iter()
            .any(|s| math::hypot(s.pose[0] - p[0], s.pose[1] - p[1]) < spacing)
        {
            continue;
        }
        let theta = rng.random::<f64>() * std::f64::consts::TAU - std::f64::consts::PI;
        out.push(StartPose {
            id: format!("r{}", out.len()),
            pose: [p[0], p[1], theta],
        });
    }
    Ok(out)
}

/// Checks that no two start modules overlap (centres closer than d, less the dock tolerance) and
/// none overlaps the object at `object_pose`; the error names the modules.
pub fn validate_start(
    starts: &[StartPose],
    diameter: f64,
    object: &Object,
    object_pose: [f64; 3],
    source: &str,
) -> Result<(), AggregateError> {
    let tol = DOCK_TOLERANCE * diameter;
    for (i, a) in starts.iter().enumerate() {
        for b in &starts[i + 1..] {
            let dist = math::hypot(a.pose[0] - b.pose[0], a.pose[1] - b.pose[1]);
            if dist < diameter - tol {
                return Err(AggregateError::StartOverlap {
                    origin: source.to_string(),
                    what: format!("modules \"{}\" and \"{}\"", a.id, b.id),
                    distance: dist,
                    needed: diameter,
                });
            }
        }
        let d = object.signed_distance([a.pose[0], a.pose[1]], object_pose);
        if d < 0.5 * diameter - tol {
            return Err(AggregateError::StartOverlap {
                origin: source.to_string(),
                what: format!("module \"{}\" and the object", a.id),
                distance: d,
                needed: 0.5 * diameter,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_starts_are_seeded_and_spaced() {
        let a = random_start(8, 3, [0.0, 0.0], 0.3, 0.8, 0.15).unwrap();
        let b = random_start(8, 3, [0.0, 0.0], 0.3, 0.8, 0.15).unwrap();
        let c = random_start(8, 4, [0.0, 0.0], 0.3, 0.8, 0.15).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        for (i, s) in a.iter().enumerate() {
            let r = s.pose[0].hypot(s.pose[1]);
            assert!((0.3..=0.8).contains(&r));
            for t in &a[i + 1..] {
                assert!((s.pose[0] - t.pose[0]).hypot(s.pose[1] - t.pose[1]) >= 0.15);
            }
        }
        assert!(random_start(100, 1, [0.0; 2], 0.3, 0.4, 0.15).is_err());
    }

    #[test]
    fn specs_parse() {
        assert_eq!(
            StartSpec::parse("random:seed=7,n=9").unwrap(),
            StartSpec::Random {
                seed: 7,
                n: Some(9)
            }
        );
        assert_eq!(
            StartSpec::parse("starts.json").unwrap(),
            StartSpec::File("starts.json".into())
        );
        for bad in ["random:seed=x", "random:n=0", "random:k=1", "random:seed"] {
            assert!(StartSpec::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn overlapping_starts_are_rejected() {
        let cyl = Object::Cylinder { radius: 0.05 };
        let s = |id: &str, x: f64, y: f64| StartPose {
            id: id.into(),
            pose: [x, y, 0.0],
        };
        let ok = [s("a", 1.0, 0.0), s("b", 1.1, 0.0)];
        assert!(validate_start(&ok, 0.1, &cyl, [0.0; 3], "f").is_ok());
        let e = validate_start(
            &[s("a", 1.0, 0.0), s("b", 1.05, 0.0)],
            0.1,
            &cyl,
            [0.0; 3],
            "f",
        )
        .unwrap_err();
        assert!(e.to_string().contains("\"a\" and \"b\""), "{e}");
        let e = validate_start(&[s("a", 0.08, 0.0)], 0.1, &cyl, [0.0; 3], "f").unwrap_err();
        assert!(e.to_string().contains("the object"), "{e}");
    }
}
