//! `omniform compare`: one task under several heading configurations (the paper's Fig. 4 study).

use std::path::PathBuf;

use anyhow::Context;
use serde_json::json;

use super::simulate::SimArgs;
use super::{read_formation, write_output, Failure};
use omniform::formation::Formation;
use omniform::optimize::{self, OptimizeSettings};
use omniform::sim::compare::{self, Configuration, ConfigurationRow};
use omniform::{plot, report, Objective};

const EXAMPLES: &str = "\
Examples:
  omniform compare formations/rectangle-2x3.json --trajectory figure8
  omniform compare rect.result.json --trajectory figure8 --plot compare.png --json > compare.json
  omniform compare formations/hexagon-cage.json --trajectory line:direction=0 --headings mine.json
  omniform compare rect.result.json --trajectory s-curve --no-alternatives --headings a.json b.json

Configurations: `optimized` (the file's headings when it is a result of `optimize`, else optimized
now with the default settings), the files given with --headings, and unless --no-alternatives:
tangential, parallel+rotated (all 0 with every third wheel at 90°), alternating 0/90°, random
(seeded). Rank-deficient configurations are listed as skipped: they cannot follow a 3-DoF path.
A configuration whose headings equal the optimized ones (modulo π, within 1e-9 rad) is marked
\"= optimized\" in the table, listed in the JSON's same_as_optimized and drawn dashed in --plot.

Columns: cond(M); σmax² (1/m², the worst-case Σω² per unit twist); energy on the task (rad²/s);
RMS position and heading error; saturated share; worst_tr = max over directions of Σω² at unit
translation speed, mean_tr its mean over 360 directions, rot = Σω² at unit rotation rate.
The optimum bounds the worst case, not every path: a configuration specialised to one direction
can use less energy on a straight line in that direction, and the table shows it when it happens.
When the optimum sits on the energy floor n/(2R²) (σmax² = n/(2R²): most formations), no
configuration can have a lower worst-case translation energy; a kink optimum lies above the floor
(it trades worst-case energy for cond), and the verdict then names what beats it.
Exit status: 0 ok, 1 a configuration beat an optimum on the floor or an energy bound failed
(neither can happen without a bug), 2 bad input.";

/// Relative tolerance when comparing worst-case energies with the optimized one's: the optimizer
/// converges to about 1e-9 in f, and λ_max of the translational block moves to first order in θ.
const WORST_CASE_TOLERANCE: f64 = 1e-6;

/// Compare heading configurations on one trajectory.
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Formation or result file; `-` reads stdin.
    formation: PathBuf,
    #[command(flatten)]
    sim: SimArgs,
    /// Further configurations: files with every module's heading (result files).
    #[arg(long, num_args = 1..)]
    headings: Vec<PathBuf>,
    /// Do not add the hand-designed alternatives.
    #[arg(long)]
    no_alternatives: bool,
    /// Print JSON on stdout instead of the table (the table then goes to stderr).
    #[arg(long)]
    json: bool,
    /// Also write the JSON here.
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Draw cumulative energy per configuration and energy vs direction (.png or .svg).
    #[arg(long)]
    plot: Option<PathBuf>,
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
        let rep = &r.report;
        let name = r.configuration.name.as_str();
        let marker = if beaten.contains(&name) {
            " ← lower worst case than optimized"
        } else if same.contains(&name) {
            " = optimized (same headings)"
        } else {
            ""
        };
        s.push_str(&format!(
            "{:<22} {:>8.4} {:>10.1} {:>11.3} {:>9.3} {:>9.3} {:>9.1} {:>10.1} {:>10.1} {:>10.3}",
            r.configuration.name,
            r.structure.evaluation().cond,
            r.structure.sigma_max_sq(),
            rep.energy,
            rep.rms_error.x.hypot(rep.rms_error.y) * 1e3,
            rep.rms_error.heading.to_degrees(),
            100.0 * rep.saturated_fraction,
            r.sweep.translation_max_exact,
            r.sweep.translation_mean,
            r.sweep.rotation,
        ));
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
    }
    s
}

/// The configurations to run: the optimized headings (the file's, or optimized now), the
/// `--headings` files and, unless `--no-alternatives`, the hand-designed alternatives.
fn configurations(
    args: &Args,
    formation: &Formation,
    positions: &[[f64; 2]],
) -> anyhow::Result<Vec<Configuration>> {
    let optimized = match (formation.headings(), &formation.optimization) {
        (Some(h), Some(_)) => h,
        _ => {
            let objective = Objective::new(positions, formation.wheel_radius);
            optimize::optimize(&objective, &OptimizeSettings::default()).headings
        }
    };
    let mut configurations = vec![Configuration {
        name: "optimized".into(),
        headings: optimized,
    }];
    for path in &args.headings {
        let f = read_formation(path)?;
        let h = f
            .headings()
            .with_context(|| format!("{}: not every module has a \"heading\"", path.display()))?;
        if h.len() != positions.len() {
            anyhow::bail!(
                "{}: has {} modules, the formation has {}",
                path.display(),
                h.len(),
                positions.len()
            );
        }
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "file".into());
        configurations.push(Configuration {
            name: stem,
            headings: h,
        });
    }
    if !args.no_alternatives {
        configurations.extend(compare::alternatives(positions, args.sim.seed));
    }
    Ok(configurations)
}

pub(super) fn run(args: Args) -> Result<(), Failure> {
    let formation = read_formation(&args.formation)?;
    let positions = formation.positions();
    let (trajectory, settings) = args.sim.build(formation.wheel_radius)?;
    let configurations = configurations(&args, &formation, &positions)?;
    let (rows, skipped) = compare::compare(
        &positions,
        formation.wheel_radius,
        configurations,
        &trajectory,
        &settings,
    )
    .map_err(anyhow::Error::from)?;
    let Some(opt) = rows.iter().find(|r| r.configuration.name == "optimized") else {
        let reason = skipped
            .iter()
            .find(|s| s.configuration.name == "optimized")
            .map(|s| s.reason.to_string())
            .unwrap_or_default();
        return Err(anyhow::anyhow!("the optimized headings cannot run: {reason}").into());
    };
    let same = compare::duplicates_of(&rows, "optimized");
    let worst = opt.sweep.translation_max_exact;
    let beaten: Vec<&str> = rows
        .iter()
        .filter(|r| r.sweep.translation_max_exact < worst * (1.0 - WORST_CASE_TOLERANCE))
        .map(|r| r.configuration.name.as_str())
        .collect();
    // On the floor n/(2R²) nothing can have a lower worst case (tr A = n/R²), so being beaten there
    // is a bug; above it (a kink optimum, which trades worst-case energy for cond) it is a fact to
    // report.
    let floor = positions.len() as f64 / (2.0 * formation.wheel_radius * formation.wheel_radius);
    let on_floor = worst <= floor * (1.0 + WORST_CASE_TOLERANCE);
    // Under the dynamic model the reached wheel speeds may leave the range of M (slip): not a bug.
    let bound_failed: Vec<&str> = rows
        .iter()
        .filter(|r| !r.report.bound_holds && r.report.extras.is_none())
        .map(|r| r.configuration.name.as_str())
        .collect();
    let cheaper_on_task: Vec<&str> = rows
        .iter()
        .filter(|r| r.report.energy < opt.report.energy * (1.0 - 1e-9))
        .map(|r| r.configuration.name.as_str())
        .collect();
    // Ties (within 1e-9) go to the optimized headings.
    let least = if cheaper_on_task.is_empty() {
        "optimized".to_string()
    } else {
        rows[0].configuration.name.clone()
    };
    let mut verdict = format!("least energy on {}: {least}", trajectory.name());
    if !beaten.is_empty() {
        verdict.push_str(&format!(
            "; {} {} a lower worst-case translation energy than the optimized headings, whose \
             optimum lies above the floor n/(2R²) (a kink optimum: it trades worst-case energy for a \
             better cond)",
            beaten.join(", "),
            if beaten.len() == 1 { "has" } else { "have" }
        ));
    }
    if !cheaper_on_task.is_empty() {
        verdict.push_str(&format!(
            "; on this path {} used less energy than the optimized headings (the optimum bounds the \
             worst case over directions, not every path)",
            cheaper_on_task.join(", ")
        ));
    }
    let json_out = json!({
        "formation": formation.name,
        "n": formation.len(),
        "trajectory": trajectory.to_string(),
        "settings": report::sim_config_json(&settings),
        "least_energy": least,
        "cheaper_than_optimized_on_task": cheaper_on_task,
        "beats_optimized_worst_case_translation": beaten,
        "same_as_optimized": same,
        "optimized_on_energy_floor": on_floor,
        "energy_floor": floor,
        "verdict": verdict,
        "configurations": rows.iter().map(report::configuration_json).collect::<Vec<_>>(),
        "skipped": skipped.iter().map(|s| json!({
            "configuration": s.configuration.name,
            "headings": s.configuration.headings,
            "reason": s.reason.to_string(),
        })).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&json_out).context("cannot encode the report")? + "\n";
    if let Some(p) = &args.out {
        write_output(Some(p), &text)?;
    }
    if let Some(p) = &args.plot {
        let title = format!(
            "{} on {}: heading configurations",
            formation.name,
            trajectory.name()
        );
        plot::simulation::comparison_grid(&title, &rows, settings.dt)
            .save(p)
            .with_context(|| format!("cannot draw {}", p.display()))?;
    }
    let mut human = table(&rows, &beaten, &same);
    for s in &skipped {
        human.push_str(&format!(
            "{:<22} skipped: {}\n",
            s.configuration.name, s.reason
        ));
    }
    human.push_str(&verdict);
    human.push('\n');
    if args.json {
        write_output(None, &text)?;
        eprint!("{human}");
    } else {
        write_output(None, &human)?;
    }
    fail_if_impossible(on_floor, &beaten, &bound_failed)
}

/// Exit 1 (after saying why) when a configuration beat an optimum on the energy floor or an
/// energy bound failed: neither can happen without a bug.
fn fail_if_impossible(
    on_floor: bool,
    beaten: &[&str],
    bound_failed: &[&str],
) -> Result<(), Failure> {
    let impossible = on_floor && !beaten.is_empty();
    if impossible || !bound_failed.is_empty() {
        eprintln!(
            "error: {}{}",
            if !impossible {
                String::new()
            } else {
                format!(
                    "{} beat the optimized worst-case translation energy on the floor (impossible: a bug); ",
                    beaten.join(", ")
                )
            },
            if bound_failed.is_empty() {
                String::new()
            } else {
                format!("the energy bound failed for {}", bound_failed.join(", "))
            }
        );
        return Err(Failure::CheckFailed);
    }
    Ok(())
}
