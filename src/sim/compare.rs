//! One task under several heading configurations (the paper's Fig. 4 study).
//!
//! What the optimum promises: it minimizes cond(M) + σ_max², so it bounds the *worst-case* energy per
//! unit twist; it does not minimize the energy of every path. A configuration specialised to one
//! direction can beat it on a straight line in that direction; the rows show that when it happens.

use crate::math;
use std::f64::consts::{FRAC_PI_2, PI};

use rand::{Rng, SeedableRng};

use super::energy::{direction_sweep, DirectionSweep};
use super::{simulate, SimError, SimReport, SimSettings, SimTrace, Structure, StructureBody};
use crate::kinematics::tangential_headings;
use crate::trajectory::Trajectory;

/// Number of translation directions in the sweep (one per degree).
pub const SWEEP_DIRECTIONS: usize = 360;

/// A named heading vector (radians, structure frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Configuration {
    /// Short name for tables ("optimized", "tangential", ...).
    pub name: String,
    /// θ_i, radians.
    pub headings: Vec<f64>,
}

/// Every wheel perpendicular to its radius, θ_i = atan2(r_iy, r_ix) + π/2, as
/// [`tangential_headings`], except that a module within 1e-12 m of the origin gets 0: the
/// baselines of the comparison and of the energy check (e.g. the flower's centre module) have
/// always used that rule, while the optimizer's start keeps atan2's answer bit for bit.
pub fn tangential(positions: &[[f64; 2]]) -> Vec<f64> {
    let mut headings = tangential_headings(positions);
    for (h, r) in headings.iter_mut().zip(positions) {
        if math::hypot(r[0], r[1]) < 1e-12 {
            *h = 0.0;
        }
    }
    headings
}

/// Headings closer than this (rad, modulo π) count as the same configuration: θ and θ + π give
/// the same M up to a row sign, and the optimizer's output agrees with a closed form to ~1e-15.
pub const SAME_HEADINGS_TOLERANCE: f64 = 1e-9;

/// Whether `a` and `b` are the same configuration: equal length and every heading within
/// [`SAME_HEADINGS_TOLERANCE`] rad of the other's, modulo π.
pub fn same_headings(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            let d = (x - y).rem_euclid(PI);
            d.min(PI - d) <= SAME_HEADINGS_TOLERANCE
        })
}

/// Names of the rows other than `reference` whose headings are `reference`'s (in row order);
/// empty when no row is named `reference`.
pub fn duplicates_of<'a>(rows: &'a [ConfigurationRow], reference: &str) -> Vec<&'a str> {
    let Some(r) = rows.iter().find(|r| r.configuration.name == reference) else {
        return Vec::new();
    };
    rows.iter()
        .filter(|o| o.configuration.name != reference)
        .filter(|o| same_headings(&o.configuration.headings, &r.configuration.headings))
        .map(|o| o.configuration.name.as_str())
        .collect()
}

/// The hand-designed alternatives: tangential, all parallel with every third wheel turned 90°,
/// alternating 0/90°, and uniformly random in [0, π) from `seed`.
pub fn alternatives(positions: &[[f64; 2]], seed: u64) -> Vec<Configuration> {
    let n = positions.len();
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    vec![
        Configuration {
            name: "tangential".into(),
            headings: tangential(positions),
        },
        Configuration {
            name: "parallel+rotated".into(),
            headings: (0..n)
                .map(|i| if i % 3 == 0 { FRAC_PI_2 } else { 0.0 })
                .collect(),
        },
        Configuration {
            name: "alternating".into(),
            headings: (0..n)
                .map(|i| if i % 2 == 1 { FRAC_PI_2 } else { 0.0 })
                .collect(),
        },
        Configuration {
            name: "random".into(),
            headings: (0..n).map(|_| rng.random::<f64>() * PI).collect(),
        },
    ]
}

/// The outcome of one configuration.
#[derive(Debug, Clone)]
pub struct ConfigurationRow {
    /// The configuration.
    pub configuration: Configuration,
    /// The structure (M, σ) under it.
    pub structure: Structure,
    /// The simulation report on the task.
    pub report: SimReport,
    /// The time series (when recorded).
    pub trace: Option<SimTrace>,
    /// Path-independent energy rates.
    pub sweep: DirectionSweep,
}

/// A configuration that could not run, with the reason (e.g. rank M < 3).
#[derive(Debug)]
pub struct Skipped {
    /// The configuration.
    pub configuration: Configuration,
    /// Why.
    pub reason: SimError,
}

/// Simulates `trajectory` with one configuration's `structure` and sweeps its directions.
pub fn run_configuration(
    configuration: Configuration,
    structure: Structure,
    trajectory: &Trajectory,
    settings: &SimSettings,
) -> Result<ConfigurationRow, SimError> {
    let run = simulate(&structure, trajectory, settings)?;
    Ok(ConfigurationRow::of_run(configuration, structure, run))
}

impl ConfigurationRow {
    /// The row of `configuration` on its `structure` from its simulation `run` (report and
    /// trace), with the structure's direction sweep.
    pub fn of_run(
        configuration: Configuration,
        structure: Structure,
        (report, trace): (SimReport, Option<SimTrace>),
    ) -> ConfigurationRow {
        let sweep = direction_sweep(&structure, SWEEP_DIRECTIONS);
        ConfigurationRow {
            configuration,
            structure,
            report,
            trace,
            sweep,
        }
    }
}

/// Simulates `trajectory` under every configuration; rows sorted by energy (then name). `body`
/// (module diameter and docks, e.g. [`StructureBody::of`] a formation) sizes the dynamic model.
pub fn compare(
    positions: &[[f64; 2]],
    wheel_radius: f64,
    body: Option<&StructureBody>,
    configurations: Vec<Configuration>,
    trajectory: &Trajectory,
    settings: &SimSettings,
) -> Result<(Vec<ConfigurationRow>, Vec<Skipped>), SimError> {
    settings.validate()?;
    let mut rows = Vec::new();
    let mut skipped = Vec::new();
    for configuration in configurations {
        let structure = match Structure::new(positions, &configuration.headings, wheel_radius) {
            Ok(s) => s.with_body(body.cloned()),
            Err(reason) => {
                skipped.push(Skipped {
                    configuration,
                    reason,
                });
                continue;
            }
        };
        rows.push(run_configuration(
            configuration,
            structure,
            trajectory,
            settings,
        )?);
    }
    rows.sort_by(|a, b| {
        a.report
            .energy
            .total_cmp(&b.report.energy)
            .then_with(|| a.configuration.name.cmp(&b.configuration.name))
    });
    Ok((rows, skipped))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alternatives_are_deterministic_and_tangential_is_perpendicular() {
        let pos = [[0.1, 0.0], [0.0, 0.1], [-0.1, 0.0], [0.0, 0.0]];
        let a = alternatives(&pos, 5);
        assert_eq!(a, alternatives(&pos, 5));
        assert_ne!(a[3].headings, alternatives(&pos, 6)[3].headings);
        let t = &a[0].headings;
        for (r, th) in pos.iter().zip(t).take(3) {
            assert!((r[0] * th.cos() + r[1] * th.sin()).abs() < 1e-15);
        }
        assert_eq!(t[3], 0.0);
    }

    /// Compares the named heading vectors on a circle of `duration` s, unrecorded.
    fn run_named<const K: usize>(
        pos: &[[f64; 2]],
        named: [(&str, Vec<f64>); K],
        duration: f64,
    ) -> (Vec<ConfigurationRow>, Vec<Skipped>) {
        let configs = named
            .into_iter()
            .map(|(name, headings)| Configuration {
                name: name.into(),
                headings,
            })
            .collect();
        let cfg = SimSettings {
            duration,
            record: false,
            ..SimSettings::default()
        };
        let tr = Trajectory::parse("circle").unwrap();
        compare(pos, 0.028, None, configs, &tr, &cfg).unwrap()
    }

    #[test]
    fn same_headings_is_modulo_pi_and_duplicates_are_found() {
        assert!(same_headings(&[0.1, 3.0], &[0.1 + PI, 3.0 - PI]));
        assert!(same_headings(&[0.0], &[PI - 1e-12]));
        assert!(!same_headings(&[0.1, 3.0], &[0.1, 3.0 + 1e-6]));
        assert!(!same_headings(&[0.1], &[0.1, 0.2]));
        let pos = [[0.1, 0.0], [-0.05, 0.0866], [-0.05, -0.0866]];
        let t = tangential(&pos);
        let shifted = t.iter().map(|h| h + PI).collect();
        let named = [
            ("optimized", shifted),
            ("tangential", t),
            ("other", vec![0.0, 1.0, 2.0]),
        ];
        let (rows, _) = run_named(&pos, named, 1.0);
        assert_eq!(duplicates_of(&rows, "optimized"), ["tangential"]);
        assert!(duplicates_of(&rows, "missing").is_empty());
    }

    #[test]
    fn rank_deficient_configurations_are_skipped_with_the_reason() {
        let pos: [[f64; 2]; 3] = [[0.1, 0.0], [-0.05, 0.0866], [-0.05, -0.0866]];
        let radial: Vec<f64> = pos.iter().map(|p| p[1].atan2(p[0])).collect();
        let named = [("radial", radial), ("tangential", tangential(&pos))];
        let (rows, skipped) = run_named(&pos, named, 5.0);
        assert_eq!(rows.len(), 1);
        assert_eq!(skipped[0].configuration.name, "radial");
        assert!(matches!(skipped[0].reason, SimError::RankDeficient { .. }));
    }
}
