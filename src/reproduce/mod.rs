//! `omniform reproduce`: the paper's study end to end, written as `report.md` plus the figures it
//! links: heading optimization of the hexagon cage and the 2×3 rectangle, the heading-configuration
//! energy comparison (paper Fig. 4), Case 1 (one module on a 0.25 m circle, Fig. 5), Case 2 (the
//! rectangle on a 3-DoF path, Fig. 6), Case 3 (six modules aggregate around a cylinder and carry it,
//! Fig. 7), Case 4 (payloads of 0.3 and 1.2 kg, Fig. 8), and the energy comparison rerun on the
//! dynamic model in joules, with a traction sweep (section "Energy under physics").
//!
//! Each report section is one module returning a [`Section`]: its markdown, the figures it wrote,
//! its part of the summary JSON and its rows of the tracking-error table. [`run`] runs them in the
//! order of [`SectionKind::ALL`] and numbers the numbered ones in that order, so a section's number
//! (and every reference to it) follows from where it runs.

mod case1;
mod case2;
mod case3;
mod case4;
mod configurations;
mod differences;
mod errors;
mod optimization;
mod physics_energy;
mod physics_paths;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::formation::Formation;
use crate::optimize::{self, Solution};
use crate::sim::stats::DofError;
use crate::sim::{SimReport, SimSettings, SimTrace, Structure};
use crate::trajectory::Trajectory;

/// The paper's payloads, kg (Case 4).
const PAYLOADS: [f64; 2] = [0.3, 1.2];

/// Why the study could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    /// A step of the study failed (names the step).
    #[error("{step}: {message}")]
    Step {
        /// Which part of the study.
        step: &'static str,
        /// What went wrong.
        message: String,
    },
    /// A file could not be written.
    #[error("cannot write {}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
}

fn step<E: std::fmt::Display>(step: &'static str) -> impl FnOnce(E) -> ReproduceError {
    move |e| ReproduceError::Step {
        step,
        message: e.to_string(),
    }
}

/// Settings of the study.
#[derive(Debug, Clone)]
pub struct ReproduceSettings {
    /// Directory for `report.md` and the figures (created if missing).
    pub out: PathBuf,
    /// Short runs (CI): 20 s paths instead of full laps, fewer optimizer starts.
    pub quick: bool,
    /// Seed of every random choice.
    pub seed: u64,
}

impl ReproduceSettings {
    /// Simulated time of a run whose full length is `full` (s): 20 s in the quick setting.
    fn duration(&self, full: f64) -> f64 {
        if self.quick {
            20.0
        } else {
            full
        }
    }
}

/// One row of the tracking-error table.
#[derive(Debug, Clone)]
pub struct ErrorRow {
    /// Case and setting.
    pub case: String,
    /// RMS error (`{x, y, heading}`: m, m, rad).
    pub rms: DofError,
    /// Max error (`{x, y, heading}`: m, m, rad).
    pub max: DofError,
    /// Energy Σ Σω² Δt, rad²/s (structures only).
    pub energy: Option<f64>,
}

impl ErrorRow {
    /// The row of a structure simulation's `report` under the name `case`.
    fn of(case: &str, report: &SimReport) -> ErrorRow {
        ErrorRow {
            case: case.to_string(),
            rms: report.rms_error,
            max: report.max_error,
            energy: Some(report.energy),
        }
    }
}

/// What the study wrote.
#[derive(Debug, Clone)]
pub struct Study {
    /// Every file written, `report.md` first.
    pub files: Vec<PathBuf>,
    /// Machine-readable summary (also in `summary.json`).
    pub summary: Value,
}

/// What one section of the report produced.
#[derive(Debug, Clone)]
pub struct Section {
    /// Heading text, without the number.
    pub title: String,
    /// Markdown below the heading, ending in a blank line.
    pub body: String,
    /// The figures it wrote, in order.
    pub figures: Vec<PathBuf>,
    /// Its entries of the summary JSON, in order.
    pub summary: Vec<(String, Value)>,
    /// Its rows of the tracking-error table, in order.
    pub errors: Vec<ErrorRow>,
}

impl Section {
    /// An empty section headed `title`.
    fn new(title: impl Into<String>) -> Section {
        Section {
            title: title.into(),
            body: String::new(),
            figures: Vec::new(),
            summary: Vec::new(),
            errors: Vec::new(),
        }
    }

    /// The path of the figure `name` in `dir`, listed as one this section writes.
    fn figure(&mut self, dir: &Path, name: &str) -> PathBuf {
        let p = dir.join(name);
        self.figures.push(p.clone());
        p
    }
}

/// The report's sections, in the order they run and appear.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SectionKind {
    /// Heading optimization of the shipped formations.
    Optimization,
    /// Heading configurations on one transport task (paper Fig. 4).
    Configurations,
    /// Case 1: one module tracks a circle (Fig. 5).
    Case1,
    /// Case 2: the rectangle on a 3-DoF path (Fig. 6).
    Case2,
    /// Case 3: aggregation around a cylinder (Fig. 7).
    Case3,
    /// Case 4: payloads (Fig. 8).
    Case4,
    /// The configuration comparison and the payloads on the dynamic model, in joules.
    PhysicsEnergy,
    /// The tracking-error table of every case.
    TrackingErrors,
    /// Where the study differs from the paper.
    Differences,
}

impl SectionKind {
    /// Every section, in run order.
    pub const ALL: [SectionKind; 9] = [
        SectionKind::Optimization,
        SectionKind::Configurations,
        SectionKind::Case1,
        SectionKind::Case2,
        SectionKind::Case3,
        SectionKind::Case4,
        SectionKind::PhysicsEnergy,
        SectionKind::TrackingErrors,
        SectionKind::Differences,
    ];

    /// Whether the heading carries a number (the summaries at the end do not).
    pub fn numbered(self) -> bool {
        !matches!(self, SectionKind::TrackingErrors | SectionKind::Differences)
    }

    /// The section's number: its place among the numbered sections of [`SectionKind::ALL`]
    /// (1 first), None for an unnumbered one.
    pub fn number(self) -> Option<usize> {
        if !self.numbered() {
            return None;
        }
        let before = SectionKind::ALL.iter().take_while(|&&k| k != self);
        Some(before.filter(|k| k.numbered()).count() + 1)
    }

    /// Runs the section.
    fn run(self, ctx: &mut Context) -> Result<Section, ReproduceError> {
        match self {
            SectionKind::Optimization => optimization::section(ctx),
            SectionKind::Configurations => configurations::section(ctx),
            SectionKind::Case1 => case1::section(ctx),
            SectionKind::Case2 => case2::section(ctx),
            SectionKind::Case3 => case3::section(ctx),
            SectionKind::Case4 => case4::section(ctx),
            SectionKind::PhysicsEnergy => physics_energy::section(ctx),
            SectionKind::TrackingErrors => errors::section(ctx),
            SectionKind::Differences => differences::section(ctx),
        }
    }

    /// The markdown heading of `section` as this kind ("## n. title" or "## title").
    fn heading(self, section: &Section) -> String {
        match self.number() {
            Some(n) => format!("## {n}. {}\n\n", section.title),
            None => format!("## {}\n\n", section.title),
        }
    }
}

/// A shipped formation with its optimized headings.
#[derive(Debug, Clone)]
struct Solved {
    /// The formation with the optimized headings written in.
    formation: Formation,
    /// The optimizer's result.
    solution: Solution,
}

/// What the sections share while the study runs.
struct Context<'s> {
    settings: &'s ReproduceSettings,
    /// Heading optimizer settings.
    optimizer: optimize::OptimizeSettings,
    /// Simulation settings every case starts from.
    base: SimSettings,
    /// The shipped formations once optimized, in [`SHIPPED`] order.
    solved: Vec<Solved>,
    /// Rows of the tracking-error table from the sections run so far.
    errors: Vec<ErrorRow>,
}

/// The shipped formations the study optimizes and uses: the hexagon cage, then the rectangle.
const SHIPPED: [&str; 2] = ["hexagon-cage", "rectangle-2x3"];

impl Context<'_> {
    /// Simulated time of a run whose full length is `full` (s).
    fn duration(&self, full: f64) -> f64 {
        self.settings.duration(full)
    }

    /// The optimized shipped formation `SHIPPED[k]`.
    fn solved(&self, k: usize) -> Result<&Solved, ReproduceError> {
        self.solved.get(k).ok_or_else(|| ReproduceError::Step {
            step: "shipped formation",
            message: format!("{} has not been optimized yet", SHIPPED[k]),
        })
    }

    /// The optimized hexagon cage.
    fn hexagon(&self) -> Result<&Solved, ReproduceError> {
        self.solved(0)
    }

    /// The optimized 2×3 rectangle.
    fn rectangle(&self) -> Result<&Solved, ReproduceError> {
        self.solved(1)
    }
}

/// An error triple (x m, y m, heading rad) in table units: mm, mm, degrees.
fn mm_deg(e: [f64; 3]) -> [f64; 3] {
    [e[0] * 1e3, e[1] * 1e3, e[2].to_degrees()]
}

/// `[x, y, ψ]` offsets as "(x mm, y mm, ψ rad)".
fn offset_text(o: [f64; 3]) -> String {
    format!("({:.0} mm, {:.0} mm, {} rad)", o[0] * 1e3, o[1] * 1e3, o[2])
}

/// The value of `key` among a trajectory's parameters (SI units).
fn param(tr: &Trajectory, key: &str) -> f64 {
    tr.parameters()
        .iter()
        .find(|(k, _)| *k == key)
        .map_or(f64::NAN, |(_, v)| *v)
}

/// The shipped formations the study uses, compiled in so the study runs from any directory.
fn shipped(name: &str) -> Result<Formation, ReproduceError> {
    let text = match name {
        "hexagon-cage" => include_str!("../../formations/hexagon-cage.json"),
        "rectangle-2x3" => include_str!("../../formations/rectangle-2x3.json"),
        _ => unreachable!("only shipped formations"),
    };
    Formation::from_json_str(text, &format!("formations/{name}.json"), name)
        .map_err(step("shipped formation"))
}

/// The report's opening: the title and which numbers are the paper's and which are ours.
fn preamble(settings: &ReproduceSettings) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# omniform reproduce: Wang, Su et al., \"Aggregating Single-wheeled Mobile Robots for \
         Omnidirectional Movements\" (arXiv 2308.03328)\n\n\
         Written by omniform {} (seed {}, {} setting). **From the paper** (Table I and §VI): module \
         diameter 0.100 m, wheel radius R = 0.028 m, v_max = 0.073 m/s, module mass 0.253 kg, rated \
         payload 0.330 kg per module, 20 ms communication delay, 100 Hz motion capture, the 0.25 m \
         circle of Case 1, the 2×3 rectangle and the six-module hexagon cage, payloads of 0.3 and \
         1.2 kg. **Ours**: every number below is computed by this run; the payload model and the \
         controller gains are our choices (README). The paper's own result values (its figures' \
         curves) were not available to this build, so comparisons with it are qualitative and \
         stated as such.\n",
        env!("CARGO_PKG_VERSION"),
        settings.seed,
        if settings.quick { "quick" } else { "full" },
    );
    md
}

/// A figure a section draws: file name, title, and the step named when drawing fails.
struct Figure<'a> {
    name: &'a str,
    title: &'a str,
    step: &'static str,
}

/// Draws a structure simulation (of `structure` under `config`, modules of diameter `diameter`
/// m) from its recorded `trace` as `figure` of `sec`.
fn draw_simulation(
    sec: &mut Section,
    ctx: &Context,
    figure: Figure,
    structure: &Structure,
    trace: Option<&SimTrace>,
    config: &SimSettings,
    diameter: f64,
) -> Result<(), ReproduceError> {
    let trace = trace.ok_or_else(|| ReproduceError::Step {
        step: figure.step,
        message: "the simulation recorded no trace".into(),
    })?;
    let path = sec.figure(&ctx.settings.out, figure.name);
    crate::plot::simulation::simulation_grid(
        figure.title,
        structure,
        trace,
        config.dt,
        diameter,
        config.max_wheel_speed,
    )
    .save(&path)
    .map_err(step(figure.step))
}

/// Writes `text` to `path` atomically.
fn write_file(path: &Path, text: &str) -> Result<(), ReproduceError> {
    crate::io::write_atomic(path, text.as_bytes()).map_err(|source| ReproduceError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Runs the whole study and writes it to `settings.out`.
pub fn run(settings: &ReproduceSettings) -> Result<Study, ReproduceError> {
    std::fs::create_dir_all(&settings.out).map_err(|source| ReproduceError::Io {
        path: settings.out.clone(),
        source,
    })?;
    let report_path = settings.out.join("report.md");
    let mut files = vec![report_path.clone()];
    let mut md = preamble(settings);
    let mut summary = serde_json::Map::new();
    let mut ctx = Context {
        settings,
        optimizer: optimize::OptimizeSettings {
            starts: if settings.quick { 4 } else { 8 },
            seed: settings.seed,
            ..optimize::OptimizeSettings::default()
        },
        base: SimSettings {
            seed: settings.seed,
            ..SimSettings::default()
        },
        solved: Vec::new(),
        errors: Vec::new(),
    };
    for kind in SectionKind::ALL {
        let section = kind.run(&mut ctx)?;
        md.push_str(&kind.heading(&section));
        md.push_str(&section.body);
        files.extend(section.figures);
        summary.extend(section.summary);
        ctx.errors.extend(section.errors);
    }
    write_file(&report_path, &md)?;
    let summary = Value::Object(summary);
    let summary_path = settings.out.join("summary.json");
    files.push(summary_path.clone());
    write_file(
        &summary_path,
        &(serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n"),
    )?;
    Ok(Study { files, summary })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbered_sections_count_up_from_one_in_run_order() {
        let numbers: Vec<Option<usize>> = SectionKind::ALL.iter().map(|k| k.number()).collect();
        assert_eq!(
            numbers,
            [
                Some(1),
                Some(2),
                Some(3),
                Some(4),
                Some(5),
                Some(6),
                Some(7),
                None,
                None
            ]
        );
        let s = Section::new("Case 1: one module");
        assert_eq!(
            SectionKind::Case1.heading(&s),
            "## 3. Case 1: one module\n\n"
        );
        assert_eq!(
            SectionKind::TrackingErrors.heading(&s),
            "## Case 1: one module\n\n"
        );
    }

    #[test]
    fn a_section_lists_the_figures_it_writes_in_order() {
        let mut s = Section::new("t");
        let dir = Path::new("/tmp/x");
        assert_eq!(s.figure(dir, "a.png"), dir.join("a.png"));
        s.figure(dir, "b.gif");
        assert_eq!(s.figures, [dir.join("a.png"), dir.join("b.gif")]);
    }
}
