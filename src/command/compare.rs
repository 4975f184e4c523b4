//! `compare`: one task under several heading configurations (the paper's Fig. 4 study), with the
//! verdict on what beat the optimized headings and whether that is possible.

use crate::math;
use std::path::{Path, PathBuf};

use serde::{Serialize, Serializer};
use serde_json::{json, Value};

use super::simulate::SimOptions;
use super::{bad, read_formation, CommandError, Verdict};
use crate::formation::Formation;
use crate::io::{FigureName, OutputSet};
use crate::objective::energy_floor;
use crate::optimize::{self, OptimizeSettings};
use crate::physics::PhysicsSettings;
use crate::sim::compare::{self, Configuration, ConfigurationRow, Skipped};
use crate::sim::SimSettings;
use crate::trajectory::Trajectory;
use crate::{plot, report, Objective};

/// Relative tolerance when comparing worst-case energies with the optimized one's: the optimizer
/// converges to about 1e-9 in f, and λ_max of the translational block moves to first order in θ.
pub const WORST_CASE_TOLERANCE: f64 = 1e-6;
/// Relative margin by which a configuration must use less energy on the task to count as cheaper.
pub const TASK_ENERGY_TOLERANCE: f64 = 1e-9;

/// The settings of one `compare` run.
#[derive(Debug, Clone, Default)]
pub struct CompareRequest {
    /// Formation or result file; `-` reads stdin.
    pub formation: PathBuf,
    /// Simulation settings (its seed also draws the random configuration).
    pub sim: SimOptions,
    /// Further configurations: files with every module's heading, named by their file stem.
    pub headings: Vec<PathBuf>,
    /// Leave out the hand-designed alternatives.
    pub no_alternatives: bool,
    /// Print the JSON report on stdout instead of the table (the table then is the summary).
    pub json: bool,
    /// JSON report file.
    pub out: Option<PathBuf>,
    /// Figure: cumulative energy per configuration and energy against direction.
    pub plot: Option<PathBuf>,
}

/// What the comparison says about the optimized headings.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareVerdict {
    /// The configuration with the least energy on the task (ties go to "optimized").
    pub least_energy: String,
    /// Configurations that used less energy than the optimized headings on this path.
    pub cheaper_on_task: Vec<String>,
    /// Configurations with a lower worst-case translation energy than the optimized headings.
    pub beaten: Vec<String>,
    /// Configurations whose headings are the optimized ones (modulo π) under another name.
    pub same_as_optimized: Vec<String>,
    /// The energy floor n/(2R²), 1/m².
    pub floor: f64,
    /// Whether the optimized worst case lies on the floor (then nothing can beat it).
    pub on_floor: bool,
    /// Configurations whose energy bound failed under the kinematic model (a bug).
    pub bound_failed: Vec<String>,
    /// The verdict sentence.
    pub text: String,
}

/// The comparison: its rows, the skipped configurations and the verdict.
#[derive(Debug)]
pub struct CompareReport {
    /// The formation.
    pub formation: Formation,
    /// The task.
    pub trajectory: Trajectory,
    /// The settings used.
    pub settings: SimSettings,
    /// One row per configuration that ran.
    pub rows: Vec<ConfigurationRow>,
    /// Rank-deficient configurations, with why.
    pub skipped: Vec<Skipped>,
    /// The verdict.
    pub verdict: CompareVerdict,
}

fn names(rows: &[ConfigurationRow], keep: impl Fn(&ConfigurationRow) -> bool) -> Vec<String> {
    rows.iter()
        .filter(|r| keep(r))
        .map(|r| r.configuration.name.clone())
        .collect()
}

/// The verdict of `rows` (sorted by energy, as [`compare::compare`] returns them) against `opt`.
pub fn judge(
    rows: &[ConfigurationRow],
    opt: &ConfigurationRow,
    n: usize,
    wheel_radius: f64,
    task: &str,
) -> CompareVerdict {
    let worst = opt.sweep.translation_max_exact;
    let beaten = names(rows, |r| {
        r.sweep.translation_max_exact < worst * (1.0 - WORST_CASE_TOLERANCE)
    });
    // On the floor n/(2R²) nothing can have a lower worst case (tr A = n/R²), so being beaten there
    // is a bug; above it (a kink optimum, which trades worst-case energy for cond) it is a fact.
    let floor = energy_floor(n, wheel_radius);
    let on_floor = worst <= floor * (1.0 + WORST_CASE_TOLERANCE);
    // Under the dynamic model the reached wheel speeds may leave the range of M (slip): not a bug.
    let bound_failed = names(rows, |r| !r.report.bound_holds && r.report.extras.is_none());
    let cheaper_on_task = names(rows, |r| {
        r.report.energy < opt.report.energy * (1.0 - TASK_ENERGY_TOLERANCE)
    });
    let least_energy = match cheaper_on_task.is_empty() {
        true => "optimized".to_string(),
        false => rows[0].configuration.name.clone(),
    };
    let mut text = format!("least energy on {task}: {least_energy}");
    if !beaten.is_empty() {
        text.push_str(&format!(
            "; {} {} a lower worst-case translation energy than the optimized headings, whose \
             optimum lies above the floor n/(2R²) (a kink optimum: it trades worst-case energy for a \
             better cond)",
            beaten.join(", "),
            if beaten.len() == 1 { "has" } else { "have" }
        ));
    }
    if !cheaper_on_task.is_empty() {
        text.push_str(&format!(
            "; on this path {} used less energy than the optimized headings (the optimum bounds the \
             worst case over directions, not every path)",
            cheaper_on_task.join(", ")
        ));
    }
    let same_as_optimized = compare::duplicates_of(rows, "optimized")
        .into_iter()
        .map(String::from)
        .collect();
    CompareVerdict {
        least_energy,
        cheaper_on_task,
        beaten,
        same_as_optimized,
        floor,
        on_floor,
        bound_failed,
        text,
    }
}

/// The configurations to run: the optimized headings (the file's, or optimized now), the
/// `headings` files and, unless `no_alternatives`, the hand-designed alternatives.
fn configurations(
    req: &CompareRequest,
    formation: &Formation,
) -> Result<Vec<Configuration>, CommandError> {
    let positions = formation.positions();
    let optimized = match (formation.headings(), &formation.optimization) {
        (Some(h), Some(_)) => h,
        _ => {
            let objective = Objective::new(&positions, formation.wheel_radius);
            optimize::optimize(&objective, &OptimizeSettings::default()).headings
        }
    };
    let mut out = vec![Configuration {
        name: "optimized".into(),
        headings: optimized,
    }];
    for path in &req.headings {
        out.push(configuration_file(path, positions.len())?);
    }
    if !req.no_alternatives {
        out.extend(compare::alternatives(&positions, req.sim.seed));
    }
    Ok(out)
}

/// A configuration from a file with every module's heading, named by the file stem.
fn configuration_file(path: &Path, n: usize) -> Result<Configuration, CommandError> {
    let f = read_formation(path)?;
    let h = f.headings().ok_or_else(|| {
        bad(format!(
            "{}: not every module has a \"heading\"",
            path.display()
        ))
    })?;
    if h.len() != n {
        return Err(bad(format!(
            "{}: has {} modules, the formation has {n}",
            path.display(),
            h.len()
        )));
    }
    let name = path
        .file_stem()
        .map_or_else(|| "file".into(), |s| s.to_string_lossy().into_owned());
    Ok(Configuration { name, headings: h })
}

/// Runs `compare`.
pub fn run(req: &CompareRequest) -> Result<CompareReport, CommandError> {
    req.plot.as_deref().map(FigureName::parse).transpose()?;
    let formation = read_formation(&req.formation)?;
    run_on(req, formation, None)
}

/// Runs `compare` on an already loaded `formation` (`req.formation` is not read), with `physics`
/// (when given) in place of the `physics` file.
pub fn run_on(
    req: &CompareRequest,
    formation: Formation,
    physics: Option<&PhysicsSettings>,
) -> Result<CompareReport, CommandError> {
    req.plot.as_deref().map(FigureName::parse).transpose()?;
    let (trajectory, settings) = req.sim.build_with(&formation, physics)?;
    let configurations = configurations(req, &formation)?;
    let (rows, skipped) = compare::compare(
        &formation.positions(),
        formation.wheel_radius,
        Some(&crate::sim::StructureBody::of(&formation)),
        configurations,
        &trajectory,
        &settings,
    )
    .map_err(super::other)?;
    let Some(opt) = rows.iter().find(|r| r.configuration.name == "optimized") else {
        let reason = skipped
            .iter()
            .find(|s| s.configuration.name == "optimized")
            .map(|s| s.reason.to_string())
            .unwrap_or_default();
        return Err(bad(format!("the optimized headings cannot run: {reason}")));
    };
    let verdict = judge(
        &rows,
        opt,
        formation.len(),
        formation.wheel_radius,
        trajectory.name(),
    );
    Ok(CompareReport {
        formation,
        trajectory,
        settings,
        rows,
        skipped,
        verdict,
    })
}

impl CompareReport {
    /// The JSON value of the report.
    pub fn to_value(&self) -> Value {
        let v = &self.verdict;
        json!({
            "formation": self.formation.name,
            "n": self.formation.len(),
            "trajectory": self.trajectory.to_string(),
            "settings": report::sim_config_json(&self.settings),
            "least_energy": v.least_energy,
            "cheaper_than_optimized_on_task": v.cheaper_on_task,
            "beats_optimized_worst_case_translation": v.beaten,
            "same_as_optimized": v.same_as_optimized,
            "optimized_on_energy_floor": v.on_floor,
            "energy_floor": v.floor,
            "verdict": v.text,
            "configurations": self.rows.iter().map(report::configuration_json).collect::<Vec<_>>(),
            "skipped": self.skipped.iter().map(|s| json!({
                "configuration": s.configuration.name,
                "headings": s.configuration.headings,
                "reason": s.reason.to_string(),
            })).collect::<Vec<_>>(),
        })
    }

    /// Stages the JSON report (`req.out`), the figure (`req.plot`) and stdout: the JSON report
    /// with `req.json`, else the table.
    pub fn stage(&self, req: &CompareRequest) -> Result<OutputSet, CommandError> {
        let mut set = OutputSet::new();
        if let Some(p) = &req.out {
            set.file(p, super::pretty(self))?;
        }
        if let Some(p) = &req.plot {
            let title = format!(
                "{} on {}: heading configurations",
                self.formation.name,
                self.trajectory.name()
            );
            let grid = plot::simulation::comparison_grid(&title, &self.rows, self.settings.dt);
            FigureName::parse(p)?.stage(&mut set, |q: &Path| grid.save(q))?;
        }
        let stdout = if req.json {
            super::pretty(self)
        } else {
            self.table()
        };
        set.text(None, &stdout)?;
        Ok(set)
    }

    /// The human summary (stderr): the table when stdout carries the JSON report, else nothing.
    pub fn summary(&self, req: &CompareRequest) -> String {
        if req.json {
            self.table()
        } else {
            String::new()
        }
    }

    /// The human table, the skipped configurations and the verdict.
    pub fn table(&self) -> String {
        let beaten: Vec<&str> = self.verdict.beaten.iter().map(String::as_str).collect();
        let same: Vec<&str> = self
            .verdict
            .same_as_optimized
            .iter()
            .map(String::as_str)
            .collect();
        let mut human = table(&self.rows, &beaten, &same);
        for s in &self.skipped {
            human.push_str(&format!(
                "{:<22} skipped: {}\n",
                s.configuration.name, s.reason
            ));
        }
        human.push_str(&self.verdict.text);
        human.push('\n');
        human
    }

    /// Failed when a configuration beat an optimum on the energy floor or an energy bound failed:
    /// neither can happen without a bug.
    pub fn verdict(&self) -> Verdict {
        let v = &self.verdict;
        let impossible = v.on_floor && !v.beaten.is_empty();
        if !impossible && v.bound_failed.is_empty() {
            return Verdict::Passed;
        }
        let mut msg = String::new();
        if impossible {
            msg = format!(
                "{} beat the optimized worst-case translation energy on the floor (impossible: a bug); ",
                v.beaten.join(", ")
            );
        }
        if !v.bound_failed.is_empty() {
            msg.push_str(&format!(
                "the energy bound failed for {}",
                v.bound_failed.join(", ")
            ));
        }
        Verdict::Failed(msg)
    }
}

impl Serialize for CompareReport {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.to_value().serialize(s)
    }
}

/// The human table; rows named in `beaten` get a marker, and so do rows in `same` (the optimized
/// headings under another name: their figures repeat the optimized row's).
fn table(rows: &[ConfigurationRow], beaten: &[&str], same: &[&str]) -> String {
    let dynamic = rows.iter().any(|r| r.report.extras.is_some());
    let mut s = format!(
        "{:<22} {:>8} {:>10} {:>11} {:>9} {:>9} {:>9} {:>10} {:>10} {:>10}",
        "configuration",
        "cond",
        "σmax²",
        "energy",
        "rms_xy_mm",
        "rms_psi°",
        "sat_%",
        "worst_tr",
        "mean_tr",
        "rot"
    );
    if dynamic {
        s.push_str(&format!(
            " {:>9} {:>9} {:>8} {:>10}",
            "elec_J", "copper_J", "slip_%", "slip_mm/s"
        ));
    }
    s.push('\n');
    for r in rows {
        let name = r.configuration.name.as_str();
        let marker = if beaten.contains(&name) {
            " ← lower worst case than optimized"
        } else if same.contains(&name) {
            " = optimized (same headings)"
        } else {
            ""
        };
        s.push_str(&table_row(r, marker));
    }
    s
}

/// One row of the human table, ending in `marker`.
fn table_row(r: &ConfigurationRow, marker: &str) -> String {
    let rep = &r.report;
    let mut s = format!(
        "{:<22} {:>8.4} {:>10.1} {:>11.3} {:>9.3} {:>9.3} {:>9.1} {:>10.1} {:>10.1} {:>10.3}",
        r.configuration.name,
        r.structure.evaluation().cond,
        r.structure.sigma_max_sq(),
        rep.energy,
        math::hypot(rep.rms_error.x, rep.rms_error.y) * 1e3,
        rep.rms_error.heading.to_degrees(),
        100.0 * rep.saturated_fraction,
        r.sweep.translation_max_exact,
        r.sweep.translation_mean,
        r.sweep.rotation,
    );
    if let Some(x) = &rep.extras {
        s.push_str(&format!(
            " {:>9.3} {:>9.3} {:>8.3} {:>10.3}",
            x.electrical_energy,
            x.copper_loss_energy,
            100.0 * x.slip_fraction(),
            x.max_slip_speed * 1e3
        ));
    }
    s.push_str(marker);
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(file: &str, trajectory: &str) -> CompareRequest {
        CompareRequest {
            formation: PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("formations")
                .join(file),
            sim: SimOptions {
                trajectory: trajectory.into(),
                duration: Some(5.0),
                ..SimOptions::default()
            },
            ..CompareRequest::default()
        }
    }

    #[test]
    fn an_optimum_on_the_floor_is_never_beaten() {
        let rep = run(&request("rectangle-2x3.json", "figure8")).unwrap();
        let v = &rep.verdict;
        assert!(v.on_floor, "{v:?}");
        assert_eq!(v.floor, 6.0 / (2.0 * 0.028 * 0.028));
        assert!(v.beaten.is_empty(), "{v:?}");
        assert_eq!(rep.verdict(), Verdict::Passed);
        assert!(rep.table().ends_with(&format!("{}\n", v.text)));
        let cheapest = &rep.rows[0].configuration.name;
        assert!(v.least_energy == "optimized" || &v.least_energy == cheapest);
    }

    #[test]
    fn a_faked_floor_beating_is_a_failure() {
        let rep = run(&request("rectangle-2x3.json", "line")).unwrap();
        let opt = rep
            .rows
            .iter()
            .find(|r| r.configuration.name == "optimized")
            .unwrap();
        let mut worse = opt.clone();
        worse.sweep.translation_max_exact *= 2.0;
        let v = judge(&rep.rows, &worse, 6, 0.028, "line");
        assert!(!v.beaten.is_empty() && !v.on_floor, "{v:?}");
        assert!(v.text.contains("kink optimum"), "{}", v.text);
    }
}
