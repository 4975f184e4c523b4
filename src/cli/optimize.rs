//! `omniform optimize`: formation → optimal headings, result file, plot, ROS parameters.

use std::path::PathBuf;

use anyhow::Context;
use clap::ValueEnum;

use super::{read_formation, write_output, Failure};
use omniform::optimize::{self, certify, OptimizeSettings, SolverChoice, DEFAULT_SEED};
use omniform::sim::energy_check::{self, EnergyCheck, EnergyCheckLevel};
use omniform::{plot, report, Objective};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum EnergyCheckMode {
    None,
    Quick,
    Full,
    Dynamic,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Solver {
    Both,
    NelderMead,
    Pso,
}

const EXAMPLES: &str = "\
Examples:
  omniform optimize formations/rectangle-2x3.json
  omniform optimize formations/hexagon-cage.json --out cage.result.json --plot cage.png
  omniform optimize formations/ring-12.json --seed 7 --starts 32 --threads 2
  omniform optimize formations/rectangle-2x3.json --ros-params wheels.yaml --ros-node omni_structure
  cat my.json | omniform optimize -

The result (stdout or --out) is the formation with every heading filled in (radians, in [0, π))
plus an `optimization` report: objective, cond, sigma_max, sigma_min, rank, lower_bound, gap, ...
A gap of 0 certifies the global optimum.

The result also carries an `energy_check` (unless --energy-check none): the structure controller
with the optimal headings on a figure-eight (peak speed 0.6·v_max, heading ±0.5 rad): energy
Σ_steps Σ_i ω_i² Δt (rad²/s), bound_holds / bound_min_slack for Σω² ≤ σmax²‖V‖² at every step,
rms_error, worst-case translation and rotation energy (unit-speed direction sweep), and the same
for a baseline (all wheels tangential, or the first full-rank alternative). quick: one lap, no
delay or saturation; full: two laps with 20 ms delay and saturation; dynamic: one lap with 20 ms
delay on the dynamic model, adding electrical_energy_j, copper_loss_j, max_current_a,
max_slip_speed, slip_fraction and dock_failures (and the baseline's). With --plot, the cumulative
energy (optimal vs baseline) goes to a second figure, FIGURE-energy.EXT.
Exit status: 0 ok, 1 the energy bound failed (a bug), 2 bad input.";

/// Optimize the wheel headings of a formation (minimize cond(M) + σmax(M)²).
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Formation file (JSON, schema v1); `-` reads stdin.
    formation: PathBuf,
    /// Write the result file here instead of stdout.
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Also draw the result (.svg or .png).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Seed of every random choice (same seed, same result, any thread count).
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
    /// Number of random starts.
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    starts: u64,
    /// Global search solver(s) before the polish.
    #[arg(long, value_enum, default_value_t = Solver::Both)]
    solver: Solver,
    /// Worker threads (default: all cores; never changes the result).
    #[arg(long)]
    threads: Option<usize>,
    /// Also write the headings as a ROS 2 parameter YAML file.
    #[arg(long)]
    ros_params: Option<PathBuf>,
    /// Node name used in the ROS 2 parameter file.
    #[arg(long, default_value = "omniform_structure")]
    ros_node: String,
    /// σ-weight W (m²) of f = cond + W·σmax² (1: the paper's f; recorded in the result when ≠ 1).
    #[arg(long, default_value_t = omniform::objective::DEFAULT_SIGMA_WEIGHT)]
    sigma_weight: f64,
    /// Prove global optimality by branch and bound; the result gains a `certificate`.
    #[arg(long)]
    certify: bool,
    /// Relative tolerance T of --certify: proven when the certified bound ≥ f·(1 − T).
    #[arg(long, default_value_t = certify::DEFAULT_TOLERANCE, requires = "certify")]
    certify_tol: f64,
    /// Most boxes --certify splits before it stops with status "open".
    #[arg(long, default_value_t = certify::DEFAULT_NODE_LIMIT, requires = "certify")]
    certify_limit: u64,
    /// Energy check of the structure controller recorded in the result (dynamic: on the rapier2d model).
    #[arg(long, value_enum, default_value_t = EnergyCheckMode::Quick)]
    energy_check: EnergyCheckMode,
}

/// `FIGURE-energy.EXT` beside `FIGURE.EXT`.
fn energy_figure_path(plot: &std::path::Path) -> PathBuf {
    let stem = plot
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = plot
        .extension()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    plot.with_file_name(format!("{stem}-energy.{ext}"))
}

pub(super) fn run(args: Args) -> Result<(), Failure> {
    let formation = read_formation(&args.formation)?;
    let threads = super::threads(args.threads);
    let options = OptimizeSettings {
        solver: match args.solver {
            Solver::Both => SolverChoice::Both,
            Solver::NelderMead => SolverChoice::NelderMead,
            Solver::Pso => SolverChoice::Pso,
        },
        starts: args.starts as usize,
        seed: args.seed,
        threads,
        polish: true,
    };
    let objective = Objective::new(&formation.positions(), formation.wheel_radius)
        .with_sigma_weight(args.sigma_weight)
        .context("--sigma-weight")?;
    let mut solution = optimize::optimize(&objective, &options);
    if args.certify {
        let settings = certify::CertifySettings::new(args.certify_tol, args.certify_limit)
            .context("--certify-tol")?;
        optimize::certify_solution(&objective, &mut solution, &settings);
    }
    let mut result = report::result_formation(&formation, &solution, &options);
    let level = match args.energy_check {
        EnergyCheckMode::None => None,
        EnergyCheckMode::Quick => Some(EnergyCheckLevel::Quick),
        EnergyCheckMode::Full => Some(EnergyCheckLevel::Full),
        EnergyCheckMode::Dynamic => Some(EnergyCheckLevel::Dynamic),
    };
    let check = match level {
        Some(level) => Some(
            energy_check::run(
                &formation.positions(),
                &solution.headings,
                formation.wheel_radius,
                level,
                args.plot.is_some(),
            )
            .context("energy check")?,
        ),
        None => None,
    };
    if let Some(c) = &check {
        result.energy_check = Some(report::energy_check_json(c));
    }
    if let Some(p) = &args.plot {
        let e = &solution.evaluation;
        let caption = plot::Caption {
            objective: Some(solution.objective),
            cond: Some(e.cond),
            sigma_max: Some(e.sigma_max),
            gap: Some(solution.gap),
            extra: vec![],
        };
        plot::draw_formation(&result, &caption, p)
            .with_context(|| format!("cannot draw {}", p.display()))?;
        if let Some(c) = &check {
            let q = energy_figure_path(p);
            plot::simulation::energy_check_grid(&result.name, c)
                .save(&q)
                .with_context(|| format!("cannot draw {}", q.display()))?;
        }
    }
    if let Some(p) = &args.ros_params {
        let yaml = report::ros_params_yaml(&args.ros_node, &result, &solution.headings);
        omniform::io::write_atomic(p, yaml.as_bytes())
            .with_context(|| format!("cannot write {}", p.display()))?;
    }
    write_output(args.out.as_ref(), &result.to_json_string())?;
    let e = &solution.evaluation;
    let degs: Vec<String> = solution
        .headings
        .iter()
        .map(|t| format!("{:.2}", t.to_degrees()))
        .collect();
    eprintln!(
        "{}: {} modules, objective f = {:.6} (cond {:.4} + σmax² {:.4} 1/m²), lower bound {:.6}, gap {:.3e}{}; \
         rank {}, σmin {:.4} 1/m; headings_deg [{}]; {} evaluations in {:.1} ms (seed {}, {} starts, found by {}).",
        result.name,
        result.len(),
        solution.objective,
        e.cond,
        e.sigma_max * e.sigma_max,
        solution.lower_bound,
        solution.gap,
        if solution.gap <= 1e-9 { " (certified global optimum)" } else if solution.dual_certified { " (dual-certified on the floor)" } else { "" },
        e.rank,
        e.sigma_min,
        degs.join(", "),
        solution.evaluations,
        solution.elapsed_s * 1e3,
        options.seed,
        options.starts,
        solution.origin.name(),
    );
    if let Some(c) = &solution.certificate {
        eprintln!("{}", report::certificate_line(c));
    }
    let Some(c) = &check else {
        return Ok(());
    };
    energy_check_verdict(c)
}

/// Prints the energy check's summary line; exit 1 when its bound failed (a bug).
fn energy_check_verdict(c: &EnergyCheck) -> Result<(), Failure> {
    let o = &c.optimal;
    let baseline = match &c.baseline {
        Some(b) => format!(
            "; baseline {}: E = {:.2} ({:+.2} % for the optimum), worst-case translation {:.1} vs {:.1} per (m/s)²",
            b.configuration.name,
            b.report.energy,
            100.0 * (o.report.energy / b.report.energy - 1.0),
            o.sweep.translation_max_exact,
            b.sweep.translation_max_exact,
        ),
        None => "; no full-rank baseline".to_string(),
    };
    let holds = o.report.bound_holds && c.baseline.as_ref().is_none_or(|b| b.report.bound_holds);
    // Under the dynamic model slipping wheels may leave the range of M: reported, not a bug.
    let dynamic = o.report.extras.is_some();
    eprintln!(
        "energy check ({}, {} for {:.1} s): E = {:.2} rad²/s, bound Σω² ≤ σmax²‖V‖² {}{}.",
        c.level.name(),
        c.trajectory.name(),
        o.report.duration,
        o.report.energy,
        if holds {
            "holds at every step"
        } else {
            "FAILED"
        },
        baseline,
    );
    if let (Some(x), Some(b)) = (&o.report.extras, &c.baseline) {
        if let Some(y) = &b.report.extras {
            eprintln!(
                "dynamic: electrical {:.3} J vs baseline {:.3} J, copper loss {:.3} J vs {:.3} J, {} dock failure(s).",
                x.electrical_energy, y.electrical_energy, x.copper_loss_energy, y.copper_loss_energy, x.dock_failures
            );
        }
    }
    if holds || dynamic {
        Ok(())
    } else {
        Err(Failure::CheckFailed)
    }
}
