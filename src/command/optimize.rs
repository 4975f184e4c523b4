//! `optimize`: a formation → the optimal headings, the result file (with its energy check), the
//! figures and the ROS 2 parameter file.

use std::path::{Path, PathBuf};

use serde::{Serialize, Serializer};

use super::{bad, read_formation, worker_threads, CommandError, Context, Verdict};
use crate::formation::Formation;
use crate::io::{FigureName, OutputSet};
use crate::optimize::{self, OptimizeSettings, Solution, SolverChoice, DEFAULT_SEED};
use crate::sim::energy_check::{CheckPlan, EnergyCheck, EnergyCheckLevel};
use crate::sim::StructureBody;
use crate::{plot, report, Objective};
use std::sync::OnceLock;

/// Most random starts `optimize` and `sweep` accept.
pub const MAX_STARTS: usize = 100_000;

/// Checks a number of random starts: 1 ..= [`MAX_STARTS`].
pub fn check_starts(starts: usize) -> Result<(), CommandError> {
    if (1..=MAX_STARTS).contains(&starts) {
        Ok(())
    } else {
        Err(bad(format!(
            "--starts: {starts} is out of range (1 to {MAX_STARTS})"
        )))
    }
}

/// Default number of random starts of `optimize`.
pub const DEFAULT_STARTS: usize = 8;

/// Headings the human summary lists (a larger formation's are all in the result file).
pub const SUMMARY_HEADINGS: usize = 24;
/// Default node name of the ROS 2 parameter file.
pub const DEFAULT_ROS_NODE: &str = "omniform_structure";

/// The settings of one `optimize` run and where its outputs go.
#[derive(Debug, Clone)]
pub struct OptimizeRequest {
    /// Formation file (JSON, schema v1); `-` reads stdin.
    pub formation: PathBuf,
    /// Seed of every random choice.
    pub seed: u64,
    /// Number of random starts (1..=100,000).
    pub starts: usize,
    /// Derivative-free search(es) before the polish.
    pub solver: SolverChoice,
    /// Worker threads (0 = every core; never changes the result).
    pub threads: usize,
    /// Energy check recorded in the result (None: no check).
    pub energy_check: Option<EnergyCheckLevel>,
    /// Result file (None or `-`: stdout).
    pub out: Option<PathBuf>,
    /// Figure of the result (see [`FigureName`]); with an energy check also `NAME-energy`.
    pub plot: Option<PathBuf>,
    /// ROS 2 parameter YAML file.
    pub ros_params: Option<PathBuf>,
    /// Node name in the ROS 2 parameter file.
    pub ros_node: String,
    /// σ-weight W (m²) of f = cond + W·σ_max² (1: the paper's f).
    pub sigma_weight: f64,
    /// `--certify`: (relative tolerance T, node limit) of the branch-and-bound certificate.
    pub certify: Option<(f64, u64)>,
}

impl Default for OptimizeRequest {
    fn default() -> Self {
        Self {
            formation: PathBuf::from("-"),
            seed: DEFAULT_SEED,
            starts: DEFAULT_STARTS,
            solver: OptimizeSettings::default().solver,
            threads: 0,
            energy_check: Some(EnergyCheckLevel::Quick),
            out: None,
            plot: None,
            ros_params: None,
            ros_node: DEFAULT_ROS_NODE.to_string(),
            sigma_weight: crate::objective::DEFAULT_SIGMA_WEIGHT,
            certify: None,
        }
    }
}

impl OptimizeRequest {
    /// The default request for `formation`.
    pub fn new(formation: impl Into<PathBuf>) -> Self {
        Self {
            formation: formation.into(),
            ..Self::default()
        }
    }
}

/// What `optimize` found: the result formation (serializes to the result file), the solution and
/// the energy check.
#[derive(Debug, Clone)]
pub struct OptimizeReport {
    /// The formation with the optimal headings, its `optimization` and `energy_check` objects.
    pub result: Formation,
    /// The optimizer's solution.
    pub solution: Solution,
    /// The optimizer settings used.
    pub settings: OptimizeSettings,
    /// The energy check, when asked for.
    pub check: Option<EnergyCheck>,
    /// The figure name, when asked for.
    plot: Option<FigureName>,
}

impl Serialize for OptimizeReport {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.result.to_file_model().serialize(s)
    }
}

/// The energy check level named `none` (None), `quick`, `full` or `dynamic`.
pub fn energy_check_level(name: &str) -> Result<Option<EnergyCheckLevel>, CommandError> {
    Ok(Some(match name {
        "none" => return Ok(None),
        "quick" => EnergyCheckLevel::Quick,
        "full" => EnergyCheckLevel::Full,
        "dynamic" => EnergyCheckLevel::Dynamic,
        other => {
            return Err(bad(format!(
                "--energy-check: unknown energy check \"{other}\" (expected none, quick, full or dynamic)"
            )))
        }
    }))
}

/// The solver named `polish`, `both`, `nelder-mead` or `pso`.
pub fn solver_choice(name: &str) -> Result<SolverChoice, CommandError> {
    match name {
        "polish" => Ok(SolverChoice::Polish),
        "both" => Ok(SolverChoice::Both),
        "nelder-mead" => Ok(SolverChoice::NelderMead),
        "pso" => Ok(SolverChoice::Pso),
        other => Err(bad(format!(
            "--solver: unknown solver \"{other}\" (expected polish, both, nelder-mead or pso)"
        ))),
    }
}

/// Runs `optimize` on the formation file `req.formation`.
pub fn run(req: &OptimizeRequest) -> Result<OptimizeReport, CommandError> {
    req.plot.as_deref().map(FigureName::parse).transpose()?;
    let formation = read_formation(&req.formation)?;
    run_on(req, &formation)
}

/// Runs `optimize` on an already loaded `formation` (`req.formation` is not read).
pub fn run_on(
    req: &OptimizeRequest,
    formation: &Formation,
) -> Result<OptimizeReport, CommandError> {
    let plot = req.plot.as_deref().map(FigureName::parse).transpose()?;
    check_starts(req.starts)?;
    let settings = OptimizeSettings {
        solver: req.solver,
        starts: req.starts,
        seed: req.seed,
        threads: worker_threads(req.threads)?,
        polish: true,
    };
    let objective = Objective::new(&formation.positions(), formation.wheel_radius)
        .with_sigma_weight(req.sigma_weight)
        .ctx(|| "--sigma-weight".to_string())?;
    let certify = super::certify_settings(req.certify)?;
    let positions = formation.positions();
    let body = StructureBody::of(formation);
    let plan = req.energy_check.map(|level| {
        CheckPlan::new(
            &positions,
            formation.wheel_radius,
            &body,
            level,
            plot.is_some(),
        )
    });
    let search = || {
        let mut solution = optimize::optimize(&objective, &settings);
        if let Some(c) = &certify {
            optimize::certify_solution(&objective, &mut solution, c);
        }
        solution
    };
    let finite = |s: &Solution| report::non_finite_field(s).is_none();
    let (solution, runs) = if check_beside_search(settings.threads, formation.len()) {
        // The check's baseline (and the reference samples both its runs read) needs no
        // headings: it runs on a thread of its own while the search (and the certificate) and
        // then the optimum's run go on here. The samples are taken once, by whichever thread
        // needs them first (the other waits for them); the results are the same either way.
        let table = OnceLock::new();
        let ((solution, optimal), baseline) = beside(
            true,
            || {
                let solution = search();
                let optimal = plan
                    .as_ref()
                    .filter(|_| finite(&solution))
                    .map(|p| p.optimal_run(&solution.headings, table.get_or_init(|| p.table())));
                (solution, optimal)
            },
            plan.as_ref()
                .map(|p| || p.baseline_run(table.get_or_init(|| p.table()))),
        );
        (solution, optimal.zip(baseline))
    } else {
        // A smaller formation's two runs take less than starting a thread: after the search,
        // in step (each reference sample taken once for both).
        let solution = search();
        let runs = plan
            .as_ref()
            .filter(|_| finite(&solution))
            .map(|p| p.both_runs(&solution.headings));
        (solution, runs)
    };
    if let Some(field) = report::non_finite_field(&solution) {
        return Err(bad(format!(
            "{}: the optimum's `{field}` is not a finite number; no result written",
            req.formation.display()
        )));
    }
    let mut result = report::result_formation(formation, &solution, &settings);
    let check = plan
        .zip(runs)
        .map(|(plan, (optimal, baseline))| {
            plan.assemble(optimal, baseline)
                .ctx(|| format!("{}: energy check", req.formation.display()))
        })
        .transpose()?;
    if let Some(c) = &check {
        result.energy_check = Some(report::energy_check_json(c));
    }
    Ok(OptimizeReport {
        result,
        solution,
        settings,
        check,
        plot,
    })
}

/// Whether the energy check's baseline runs on a thread of its own during the search, with
/// `threads` worker threads for a formation of `modules` modules: as the search's pool, from
/// [`optimize::POOL_MIN_MODULES`] modules (below, the thread costs more than the baseline's run).
fn check_beside_search(threads: usize, modules: usize) -> bool {
    threads > 1 && modules >= optimize::POOL_MIN_MODULES
}

/// Runs `main` here and `side` (when there is one) beside it: on a scoped thread of its own when
/// `parallel`, else after `main`. Neither sees the other, so the results are the same either way.
fn beside<A, B: Send>(
    parallel: bool,
    main: impl FnOnce() -> A,
    side: Option<impl FnOnce() -> B + Send>,
) -> (A, Option<B>) {
    match side {
        Some(side) if parallel => std::thread::scope(|scope| {
            let handle = scope.spawn(side);
            let a = main();
            let b = handle
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            (a, Some(b))
        }),
        side => {
            let a = main();
            (a, side.map(|f| f()))
        }
    }
}

impl OptimizeReport {
    /// Stages the figures, the ROS parameters and the result file (`req.out`, or stdout).
    pub fn stage(&self, req: &OptimizeRequest) -> Result<OutputSet, CommandError> {
        let mut set = OutputSet::new();
        if let Some(name) = &self.plot {
            let e = &self.solution.evaluation;
            let caption = plot::Caption {
                objective: Some(self.solution.objective),
                cond: Some(e.cond),
                sigma_max: Some(e.sigma_max),
                gap: Some(self.solution.gap),
                extra: vec![],
            };
            name.stage(&mut set, |p: &Path| {
                plot::draw_formation(&self.result, &caption, p)
            })?;
            if let Some(c) = &self.check {
                let grid = plot::simulation::energy_check_grid(&self.result.name, c);
                name.with_suffix("energy")
                    .stage(&mut set, |p: &Path| grid.save(p))?;
            }
        }
        if let Some(p) = &req.ros_params {
            let yaml =
                report::ros_params_yaml(&req.ros_node, &self.result, &self.solution.headings);
            set.file(p, yaml)?;
        }
        set.text(req.out.as_deref(), &self.result.to_json_string())?;
        Ok(set)
    }

    /// The human summary (stderr): the optimum, then the energy check's lines.
    pub fn summary(&self) -> String {
        let (s, e) = (&self.solution, &self.solution.evaluation);
        let mut degs: Vec<String> = s
            .headings
            .iter()
            .take(SUMMARY_HEADINGS)
            .map(|t| format!("{:.2}", t.to_degrees()))
            .collect();
        if s.headings.len() > SUMMARY_HEADINGS {
            degs.push(format!("… {} in all, in the result", s.headings.len()));
        }
        let certified = if s.gap <= 1e-9 * s.objective.abs().max(1.0) {
            " (certified global optimum)"
        } else if s.dual_certified {
            " (dual-certified on the floor)"
        } else {
            ""
        };
        let mut text = format!(
            "{}: {} modules, objective f = {:.6} (cond {:.4} + σmax² {:.4} 1/m²), lower bound {:.6}, gap {:.3e}{certified}; \
             rank {}, σmin {:.4} 1/m; headings_deg [{}]; {} evaluations in {:.1} ms (seed {}, {} starts, found by {}).\n",
            self.result.name, self.result.len(), s.objective, e.cond, e.sigma_max * e.sigma_max,
            s.lower_bound, s.gap, e.rank, e.sigma_min, degs.join(", "), s.evaluations,
            s.elapsed_s * 1e3, self.settings.seed, self.settings.starts, s.origin.name(),
        );
        if let Some(c) = &s.certificate {
            text.push_str(&report::certificate_line(c));
            text.push('\n');
        }
        if let Some(c) = &self.check {
            text.push_str(&energy_check_summary(c));
        }
        text
    }

    /// Failed when the energy bound failed under the kinematic model (a bug).
    pub fn verdict(&self) -> Verdict {
        match &self.check {
            Some(c) if !bound_holds(c) && c.optimal.report.extras.is_none() => {
                Verdict::Failed(String::new())
            }
            _ => Verdict::Passed,
        }
    }
}

/// Whether the energy bound held for the optimum and the baseline.
fn bound_holds(c: &EnergyCheck) -> bool {
    c.optimal.report.bound_holds && c.baseline.as_ref().is_none_or(|b| b.report.bound_holds)
}

/// The energy check's summary lines (and the dynamic model's, when it ran).
fn energy_check_summary(c: &EnergyCheck) -> String {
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
    let mut text = format!(
        "energy check ({}, {} for {:.1} s): E = {:.2} rad²/s, bound Σω² ≤ σmax²‖V‖² {}{}.\n",
        c.level.name(),
        c.trajectory.name(),
        o.report.duration,
        o.report.energy,
        if bound_holds(c) {
            "holds at every step"
        } else {
            "FAILED"
        },
        baseline,
    );
    let extras = (
        &o.report.extras,
        c.baseline.as_ref().map(|b| &b.report.extras),
    );
    if let (Some(x), Some(Some(y))) = extras {
        text.push_str(&format!(
            "dynamic: electrical {:.3} J vs baseline {:.3} J, copper loss {:.3} J vs {:.3} J, {} dock failure(s).\n",
            x.electrical_energy, y.electrical_energy, x.copper_loss_energy, y.copper_loss_energy, x.dock_failures
        ));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    fn triangle() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("formations/triangle.json")
    }

    #[test]
    fn starts_out_of_range_are_bad_input() {
        assert!(check_starts(1).is_ok() && check_starts(MAX_STARTS).is_ok());
        for bad_starts in [0, MAX_STARTS + 1, usize::MAX] {
            let req = OptimizeRequest {
                starts: bad_starts,
                ..OptimizeRequest::default()
            };
            let f = crate::formation::families::ring(3).unwrap();
            let Err(e) = run_on(&req, &f) else {
                panic!("{bad_starts} starts accepted");
            };
            let e = e.to_string();
            assert!(e.contains("--starts") && e.contains("out of range"), "{e}");
        }
    }

    #[test]
    fn the_report_serializes_to_the_result_file() {
        let req = OptimizeRequest {
            starts: 2,
            threads: 1,
            ..OptimizeRequest::new(triangle())
        };
        let rep = run(&req).unwrap();
        let json = serde_json::to_string_pretty(&rep).unwrap() + "\n";
        assert_eq!(json, rep.result.to_json_string());
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert!(v["energy_check"]["bound_min_relative_slack"].is_number());
        assert_eq!(rep.verdict(), Verdict::Passed);
        assert!(rep.summary().contains("energy check (quick"));
    }

    #[test]
    fn names_parse_and_a_loaded_formation_gives_the_file_result() {
        assert_eq!(energy_check_level("none").unwrap(), None);
        assert_eq!(
            energy_check_level("full").unwrap(),
            Some(EnergyCheckLevel::Full)
        );
        let e = energy_check_level("fast").unwrap_err().to_string();
        assert!(
            e.starts_with("--energy-check: ") && e.contains("\"fast\""),
            "{e}"
        );
        assert_eq!(solver_choice("pso").unwrap(), SolverChoice::Pso);
        assert!(solver_choice("x")
            .unwrap_err()
            .to_string()
            .starts_with("--solver"));
        let req = OptimizeRequest {
            starts: 1,
            threads: 1,
            energy_check: None,
            ..OptimizeRequest::new(triangle())
        };
        let from_file = run(&req).unwrap();
        let f = read_formation(&triangle()).unwrap();
        let loaded = run_on(&req, &f).unwrap();
        assert_eq!(loaded.solution.headings, from_file.solution.headings);
        assert!(loaded.result.energy_check.is_none());
    }

    #[test]
    fn beside_runs_the_side_on_its_own_thread_only_when_parallel() {
        let here = std::thread::current().id();
        let side = || std::thread::current().id();
        let (a, b) = beside(true, || 1, Some(side));
        assert_eq!(a, 1);
        assert_ne!(b, Some(here));
        assert_eq!(beside(false, || 2, Some(side)), (2, Some(here)));
        let none: Option<fn() -> u8> = None;
        assert_eq!(beside(true, || 3, none), (3, None));
    }

    #[test]
    fn the_baseline_beside_the_search_gives_the_sequential_check() {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("formations/rectangle-2x3.json");
        let rectangle = read_formation(&path).unwrap();
        // The smallest formation whose baseline runs beside the search with two threads.
        let disc = crate::formation::families::compact_disc(optimize::POOL_MIN_MODULES).unwrap();
        assert!(!check_beside_search(2, rectangle.len()) && !check_beside_search(1, disc.len()));
        assert!(check_beside_search(2, disc.len()));
        for f in [rectangle, disc] {
            let run_with = |threads| {
                let req = OptimizeRequest {
                    threads,
                    starts: 2,
                    ..OptimizeRequest::new(&path)
                };
                run_on(&req, &f).unwrap().check.unwrap()
            };
            let (one, two) = (run_with(1), run_with(2));
            assert_eq!(one.optimal.report, two.optimal.report);
            let (b1, b2) = (one.baseline.unwrap(), two.baseline.unwrap());
            assert_eq!(b1.configuration.name, "tangential");
            assert_eq!((&b1.report, &b1.sweep), (&b2.report, &b2.sweep));
            assert_eq!(one.optimal.sweep, two.optimal.sweep);
        }
    }

    #[test]
    fn a_bad_figure_name_is_rejected_before_the_work() {
        let req = OptimizeRequest {
            plot: Some(PathBuf::from("p.jpg")),
            formation: PathBuf::from("no/such/file.json"),
            ..OptimizeRequest::default()
        };
        let e = run(&req).unwrap_err().to_string();
        assert!(e.contains("p.jpg"), "{e}");
    }
}
