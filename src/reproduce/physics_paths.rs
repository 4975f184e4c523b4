//! Part of "Energy under physics": the paper's claim (the optimized headings use the least
//! energy) judged per metric — Σω², electrical energy, rim work — over a set of paths: the
//! figure-eight, a circle, straight lines in eight directions, Case 2's spin-translate and a
//! seeded random path. Each metric's verdict is "holds on k of m paths", and every path gets
//! one sentence saying why, built from the run's own numbers.

use std::fmt::Write as _;
use std::path::Path;

use rand::{Rng, SeedableRng};
use serde_json::{json, Value};

use super::physics_energy::{compare_dynamic, same_lines};
use super::{step, Context, ReproduceError, Section};
use crate::physics::PhysicsSettings;
use crate::sim::compare::ConfigurationRow;
use crate::trajectory::{Trajectory, Waypoints};

/// Seconds of each path in the quick setting (the full setting runs each path's default).
const QUICK_DURATION: f64 = 5.0;
/// Knots of the random path, one every `RANDOM_STEP` s.
const RANDOM_KNOTS: usize = 7;
/// Time between the random path's knots, s.
const RANDOM_STEP: f64 = 10.0;

/// One metric of the claim.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Metric {
    /// The paper's indicator Σω² on the reached wheel speeds, rad²/s.
    SumOmega,
    /// Electrical energy drawn, J.
    Electrical,
    /// Mechanical work at the wheel rims, J.
    RimWork,
}

impl Metric {
    const ALL: [Metric; 3] = [Metric::SumOmega, Metric::Electrical, Metric::RimWork];

    fn name(self) -> &'static str {
        match self {
            Metric::SumOmega => "Σω²",
            Metric::Electrical => "electrical energy",
            Metric::RimWork => "rim work",
        }
    }

    fn key(self) -> &'static str {
        match self {
            Metric::SumOmega => "sum_omega_squared",
            Metric::Electrical => "electrical_energy_j",
            Metric::RimWork => "rim_work_j",
        }
    }

    fn of(self, r: &ConfigurationRow) -> f64 {
        let x = r.report.extras.clone().unwrap_or_default();
        match self {
            Metric::SumOmega => r.report.energy,
            Metric::Electrical => x.electrical_energy,
            Metric::RimWork => x.ledger.rim_work(),
        }
    }
}

/// A straight line along `degrees` (heading constant).
fn line(degrees: f64) -> Result<Trajectory, ReproduceError> {
    Trajectory::parse(&format!("line:direction={}", degrees.to_radians()))
        .map_err(step("trajectory"))
}

/// A seeded random path: a spline through knots every 10 s, each a random step of up to
/// ±0.15 m in x and y and ±0.5 rad in ψ from the last (≈ 0.02 m/s on average).
fn random_path(seed: u64) -> Result<Trajectory, ReproduceError> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut knot = [0.0f64; 4];
    let mut rows = vec![knot];
    for k in 1..RANDOM_KNOTS {
        knot = [
            k as f64 * RANDOM_STEP,
            knot[1] + rng.random_range(-0.15..0.15),
            knot[2] + rng.random_range(-0.15..0.15),
            knot[3] + rng.random_range(-0.5..0.5),
        ];
        rows.push(knot);
    }
    let name = format!("random-seed-{seed}");
    Waypoints::from_rows(Path::new(&name), &rows)
        .map(Trajectory::Waypoints)
        .map_err(step("trajectory"))
}

/// The paths, named for the report.
fn paths(seed: u64) -> Result<Vec<(String, Trajectory)>, ReproduceError> {
    let parse = |s: &str| Trajectory::parse(s).map_err(step("trajectory"));
    let mut v = vec![
        ("figure-eight".to_string(), parse("figure8")?),
        ("circle".to_string(), parse("circle")?),
    ];
    for k in 0..8 {
        let deg = 45.0 * k as f64;
        v.push((format!("line {deg:.0}°"), line(deg)?));
    }
    v.push((
        "spin-translate (Case 2)".to_string(),
        parse("spin-translate:speed=0.03,rate=0.1")?,
    ));
    v.push((format!("random (seed {seed})"), random_path(seed)?));
    Ok(v)
}

/// `a` relative to `b`, percent.
fn percent(a: f64, b: f64) -> f64 {
    100.0 * (a / b - 1.0)
}

/// The optimized row and the other rows that drive along other lines (a configuration whose
/// headings equal the optimized ones modulo π is the same structure and is left out).
fn contenders(rows: &[ConfigurationRow]) -> Option<(&ConfigurationRow, Vec<&ConfigurationRow>)> {
    let opt = rows.iter().find(|r| r.configuration.name == "optimized")?;
    let others = rows
        .iter()
        .filter(|r| r.configuration.name != "optimized" && !same_lines(r, opt))
        .collect();
    Some((opt, others))
}

/// The other row least on `metric`.
fn best_of<'a>(metric: Metric, others: &[&'a ConfigurationRow]) -> Option<&'a ConfigurationRow> {
    others
        .iter()
        .copied()
        .min_by(|a, b| metric.of(a).total_cmp(&metric.of(b)))
}

/// Whether the optimized headings are least on `metric`, and the sentence saying why.
fn judge(metric: Metric, rows: &[ConfigurationRow]) -> Option<(bool, String)> {
    let (opt, others) = contenders(rows)?;
    let best_other = best_of(metric, &others)?;
    let (v_opt, v_other) = (metric.of(opt), metric.of(best_other));
    let other = &best_other.configuration.name;
    let x = opt.report.extras.clone().unwrap_or_default();
    let e = &x.ledger;
    let holds = v_opt <= v_other;
    let lead = if holds {
        format!(
            "the optimized headings are {:.2} % below the next, {other}",
            -percent(v_opt, v_other)
        )
    } else {
        format!(
            "{other} is {:.2} % below the optimized headings",
            -percent(v_other, v_opt)
        )
    };
    let why = match metric {
        Metric::SumOmega if holds => {
            "the optimum's small worst case also pays least on this path's twists".to_string()
        }
        Metric::SumOmega => format!(
            "its worst-case translation rate is {:+.1} % and its rotation rate {:+.1} % against \
             the optimum's: the optimum minimizes the worst case, not this path's mix of twists",
            percent(
                best_other.sweep.translation_max_exact,
                opt.sweep.translation_max_exact
            ),
            percent(best_other.sweep.rotation, opt.sweep.rotation)
        ),
        Metric::Electrical => {
            let share = format!(
                "the drivetrain friction, which grows with ω², takes {:.0} % of the input and \
                 the copper loss {:.0} %",
                100.0 * e.drivetrain() / x.electrical_energy,
                100.0 * x.copper_loss_energy / x.electrical_energy
            );
            let sum_best = best_of(Metric::SumOmega, &others)?;
            let sum_holds = Metric::SumOmega.of(opt) <= Metric::SumOmega.of(sum_best);
            if sum_holds == holds {
                format!("{share}, so the joules rank as Σω² does")
            } else {
                let copper = |r: &ConfigurationRow| {
                    r.report
                        .extras
                        .as_ref()
                        .map_or(0.0, |x| x.copper_loss_energy)
                };
                format!(
                    "{share}; here the joules and Σω² disagree, the copper loss (∝ torque², not \
                     ω²) differing by {:+.4} J from the optimized headings'",
                    copper(best_other) - copper(opt)
                )
            }
        }
        Metric::RimWork => format!(
            "{:.0} % of the optimized rim work is the rollers' rolling resistance, set by the \
             lateral roller speeds rather than by Σω²; slip takes {:.1} %",
            100.0 * e.lateral_loss / e.rim_work(),
            100.0 * e.slip / e.rim_work()
        ),
    };
    Some((holds, format!("{lead}: {why}")))
}

/// Runs every path and writes the per-metric verdicts and the table of reasons.
pub(super) fn by_path(sec: &mut Section, ctx: &Context) -> Result<(), ReproduceError> {
    let paths = paths(ctx.settings.seed)?;
    let mut results = Vec::new();
    for (name, trajectory) in &paths {
        let duration = if ctx.settings.quick {
            QUICK_DURATION
        } else {
            trajectory.default_duration()
        };
        let rows = compare_dynamic(ctx, trajectory, duration, PhysicsSettings::default())?;
        let verdicts: Vec<(bool, String)> = Metric::ALL
            .iter()
            .map(|&m| judge(m, &rows))
            .collect::<Option<_>>()
            .ok_or_else(|| ReproduceError::Step {
                step: "energy under physics",
                message: format!("{name}: the optimized headings or every alternative did not run"),
            })?;
        results.push((name.clone(), duration, verdicts));
    }
    let m = results.len();
    let _ = writeln!(
        sec.body,
        "The claim per metric over {m} paths (the hexagon cage under the same configurations, \
         {} of each path; default physics; a configuration driving along the optimized lines is \
         the same structure and is not counted against it):\n",
        if ctx.settings.quick {
            format!("{QUICK_DURATION:.0} s")
        } else {
            "the default duration".to_string()
        }
    );
    let mut summary = serde_json::Map::new();
    for (k, metric) in Metric::ALL.iter().enumerate() {
        let holds = results.iter().filter(|r| r.2[k].0).count();
        let _ = writeln!(
            sec.body,
            "- **{}**: the claim holds on {holds} of {m} paths.",
            metric.name()
        );
        let per_path: Vec<Value> = results
            .iter()
            .map(|(name, duration, v)| {
                json!({"path": name, "duration_s": duration, "holds": v[k].0, "reason": v[k].1})
            })
            .collect();
        summary.insert(
            metric.key().into(),
            json!({"holds_on": holds, "paths": m, "per_path": per_path}),
        );
    }
    let _ = writeln!(
        sec.body,
        "\n| path | Σω² | electrical | rim work |\n|---|---|---|---|"
    );
    for (name, _, v) in &results {
        let cell = |(holds, reason): &(bool, String)| {
            format!("{}: {reason}", if *holds { "holds" } else { "fails" })
        };
        let _ = writeln!(
            sec.body,
            "| {name} | {} | {} | {} |",
            cell(&v[0]),
            cell(&v[1]),
            cell(&v[2])
        );
    }
    let _ = writeln!(sec.body);
    sec.summary
        .push(("claim_by_path".into(), Value::Object(summary)));
    Ok(())
}
