//! `omniform reproduce`: the paper's study end to end, written as `report.md` plus the figures it
//! links: heading optimization of the hexagon cage and the 2×3 rectangle, the heading-configuration
//! energy comparison (paper Fig. 4), Case 1 (one module on a 0.25 m circle, Fig. 5), Case 2 (the
//! rectangle on a 3-DoF path, Fig. 6), Case 3 (six modules aggregate around a cylinder and carry it,
//! Fig. 7) and Case 4 (payloads of 0.3 and 1.2 kg, Fig. 8).

use std::fmt::Write as _;
use std::path::PathBuf;

use serde_json::{json, Value};

use crate::formation::Formation;
use crate::optimize::{self, Options, Solution};
use crate::plot::{self, Caption};
use crate::sim::compare::{self, Configuration};
use crate::sim::{simulate, Report, SimConfig, Structure};
use crate::trajectory::Trajectory;
use crate::Objective;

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
pub struct Settings {
    /// Directory for `report.md` and the figures (created if missing).
    pub out: PathBuf,
    /// Short runs (CI): 20 s paths instead of full laps, fewer optimizer starts.
    pub quick: bool,
    /// Seed of every random choice.
    pub seed: u64,
}

impl Settings {
    /// Simulated time of a run whose full length is `full` (s): 20 s in the quick setting.
    fn duration(&self, full: f64) -> f64 {
        if self.quick {
            20.0
        } else {
            full
        }
    }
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

/// One row of the tracking-error table.
#[derive(Debug, Clone)]
pub struct ErrorRow {
    /// Case and setting.
    pub case: String,
    /// RMS error (x m, y m, heading rad).
    pub rms: [f64; 3],
    /// Max error (x m, y m, heading rad).
    pub max: [f64; 3],
    /// Energy Σ Σω² Δt, rad²/s (structures only).
    pub energy: Option<f64>,
}

/// What the study wrote.
#[derive(Debug, Clone)]
pub struct Study {
    /// Every file written, `report.md` first.
    pub files: Vec<PathBuf>,
    /// Machine-readable summary (also in `summary.json`).
    pub summary: Value,
}

/// The shipped formations the study uses, compiled in so the study runs from any directory.
fn shipped(name: &str) -> Result<Formation, ReproduceError> {
    let text = match name {
        "hexagon-cage" => include_str!("../formations/hexagon-cage.json"),
        "rectangle-2x3" => include_str!("../formations/rectangle-2x3.json"),
        _ => unreachable!("only shipped formations"),
    };
    Formation::from_json_str(text, &format!("formations/{name}.json"), name)
        .map_err(step("shipped formation"))
}

struct Writer {
    out: PathBuf,
    files: Vec<PathBuf>,
}

impl Writer {
    fn path(&mut self, name: &str) -> PathBuf {
        let p = self.out.join(name);
        self.files.push(p.clone());
        p
    }
}

fn deg_list(h: &[f64]) -> String {
    h.iter()
        .map(|t| format!("{:.1}", t.to_degrees()))
        .collect::<Vec<_>>()
        .join(", ")
}

fn error_row(case: &str, r: &Report) -> ErrorRow {
    ErrorRow {
        case: case.to_string(),
        rms: r.rms_error,
        max: r.max_error,
        energy: Some(r.energy),
    }
}

/// Runs the whole study and writes it to `settings.out`.
pub fn run(settings: &Settings) -> Result<Study, ReproduceError> {
    std::fs::create_dir_all(&settings.out).map_err(|source| ReproduceError::Io {
        path: settings.out.clone(),
        source,
    })?;
    let mut w = Writer {
        out: settings.out.clone(),
        files: Vec::new(),
    };
    let report_path = w.path("report.md");
    let mut md = String::new();
    let mut errors: Vec<ErrorRow> = Vec::new();
    let mut summary = serde_json::Map::new();
    let options = Options {
        starts: if settings.quick { 4 } else { 8 },
        seed: settings.seed,
        ..Options::default()
    };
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

    // 1. Heading optimization.
    let _ = writeln!(
        md,
        "## 1. Heading optimization\n\nminimize f(θ) = cond(M) + σmax(M)²; LB is the certified \
         lower bound (DESIGN.md §4), gap = f − LB.\n\n\
         | formation | n | θ (deg) | cond | σmax² (1/m²) | f | LB | gap | figure |\n|---|---|---|---|---|---|---|---|---|"
    );
    let mut solved: Vec<(Formation, Solution)> = Vec::new();
    for name in ["hexagon-cage", "rectangle-2x3"] {
        let f = shipped(name)?;
        let obj = Objective::new(&f.positions(), f.wheel_radius);
        let sol = optimize::optimize(&obj, &options);
        let result = crate::report::result_formation(&f, &sol, &options);
        let fig = w.path(&format!("{name}.png"));
        let e = &sol.evaluation;
        plot::draw_formation(
            &result,
            &Caption {
                objective: Some(sol.objective),
                cond: Some(e.cond),
                sigma_max: Some(e.sigma_max),
                gap: Some(sol.gap),
                extra: vec![],
            },
            &fig,
        )
        .map_err(step("formation figure"))?;
        let _ = writeln!(
            md,
            "| {name} | {} | {} | {:.4} | {:.1} | {:.4} | {:.4} | {:.2e} | ![{name}]({name}.png) |",
            f.len(),
            deg_list(&sol.headings),
            e.cond,
            e.sigma_max * e.sigma_max,
            sol.objective,
            sol.lower_bound,
            sol.gap
        );
        summary.insert(
            name.to_string(),
            json!({"headings": sol.headings, "cond": e.cond, "sigma_max_squared": e.sigma_max * e.sigma_max,
                   "objective": sol.objective, "lower_bound": sol.lower_bound, "gap": sol.gap}),
        );
        solved.push((result, sol));
    }
    for (f, sol) in &solved {
        let _ = writeln!(
            md,
            "{}- {}: {}",
            if std::ptr::eq(f, &solved[0].0) {
                "\n"
            } else {
                ""
            },
            f.name,
            if sol.gap <= 1e-9 {
                "gap 0: certified global optimum.".to_string()
            } else if sol.dual_certified {
                format!(
                    "σmax² on the energy floor n/(2R²) with the floor's dual certificate; the gap {:.2e} is \
                     the cond part above the bound's (conservative) cond term.",
                    sol.gap
                )
            } else {
                format!("gap {:.2e} (not certified).", sol.gap)
            }
        );
    }
    md.push('\n');

    let duration = |full: f64| settings.duration(full);
    let base = SimConfig {
        seed: settings.seed,
        ..SimConfig::default()
    };

    // 2. Heading configurations on one transport task.
    let (hex, hex_sol) = &solved[0];
    let fig8 = Trajectory::parse("figure8").map_err(step("trajectory"))?;
    let cfg = SimConfig {
        duration: duration(fig8.default_duration()),
        ..base.clone()
    };
    let mut configs = vec![Configuration {
        name: "optimized".into(),
        headings: hex_sol.headings.clone(),
    }];
    configs.extend(compare::alternatives(&hex.positions(), settings.seed));
    let (rows, skipped) =
        compare::compare(&hex.positions(), hex.wheel_radius, configs, &fig8, &cfg)
            .map_err(step("configuration comparison"))?;
    let fig = w.path("compare.png");
    plot::simulation::comparison_grid(
        "hexagon cage on figure8: heading configurations",
        &rows,
        cfg.dt,
    )
    .save(&fig)
    .map_err(step("comparison figure"))?;
    let _ = writeln!(
        md,
        "## 2. Heading configurations on one transport task (paper Fig. 4)\n\n\
         The hexagon cage on the figure-eight ({:.0} s, 20 ms delay, saturation on). energy = \
         Σ Σω² Δt (rad²/s); worst_tr = max over directions of Σω² at unit speed, per (m/s)²; rot = Σω² at unit rotation rate.\n\n\
         | configuration | cond | σmax² | energy | RMS xy (mm) | worst_tr | mean_tr | rot |\n|---|---|---|---|---|---|---|---|",
        cfg.duration
    );
    for r in &rows {
        let rep = &r.report;
        let _ = writeln!(
            md,
            "| {} | {:.3} | {:.1} | {:.2} | {:.3} | {:.1} | {:.1} | {:.2} |",
            r.configuration.name,
            r.structure.evaluation().cond,
            r.structure.sigma_max_sq(),
            rep.energy,
            rep.rms_error[0].hypot(rep.rms_error[1]) * 1e3,
            r.sweep.translation_max_exact,
            r.sweep.translation_mean,
            r.sweep.rotation
        );
    }
    for s in &skipped {
        let _ = writeln!(
            md,
            "| {} | skipped: {} | | | | | | |",
            s.configuration.name, s.reason
        );
    }
    let opt = rows
        .iter()
        .find(|r| r.configuration.name == "optimized")
        .ok_or_else(|| ReproduceError::Step {
            step: "configuration comparison",
            message: "the optimized headings did not run".into(),
        })?;
    let least = &rows[0];
    let _ = writeln!(
        md,
        "\n![comparison](compare.png)\n\n**Finding.** Least energy on this path: **{}** ({:.2} vs {:.2} \
         for the optimized headings, {:+.2} %). The paper reports that the optimized configuration \
         uses the least energy; here {}. What the optimum guarantees is the worst case: no \
         configuration has a lower worst-case translation energy ({:.1} per (m/s)², the floor \
         n/(2R²)), while the mean over directions is the same n/(2R²) for every configuration, so \
         on a path that visits all directions the energies differ only through rotation and the \
         path's direction bias.\n",
        least.configuration.name,
        least.report.energy,
        opt.report.energy,
        100.0 * (opt.report.energy / least.report.energy - 1.0),
        if least.configuration.name == "optimized" {
            "we agree".to_string()
        } else {
            "we do not reproduce that claim on this path".to_string()
        },
        opt.sweep.translation_max_exact,
    );
    summary.insert(
        "comparison".into(),
        json!({"least_energy": least.configuration.name,
               "energies": rows.iter().map(|r| json!({"configuration": r.configuration.name, "energy": r.report.energy})).collect::<Vec<_>>()}),
    );

    // Case 1 goes here (module controller).
    md.push_str(&case1(settings, &mut w, &mut errors)?);

    // Case 2: the rectangle on a 3-DoF path.
    let (rect, rect_sol) = &solved[1];
    let rect_structure = Structure::new(&rect.positions(), &rect_sol.headings, rect.wheel_radius)
        .map_err(step("case 2"))?;
    let spin =
        Trajectory::parse("spin-translate:speed=0.03,rate=0.1").map_err(step("trajectory"))?;
    let cfg2 = SimConfig {
        duration: duration(60.0),
        initial_offset: [0.03, -0.02, 0.2],
        ..base.clone()
    };
    let (rep2, trace2) = simulate(&rect_structure, &spin, &cfg2).map_err(step("case 2"))?;
    let fig = w.path("case2.png");
    plot::simulation::simulation_grid(
        "Case 2: 2×3 rectangle, translate while turning (3-DoF)",
        &rect_structure,
        trace2.as_ref().expect("recorded"),
        cfg2.dt,
        rect.module_diameter,
        cfg2.max_wheel_speed,
    )
    .save(&fig)
    .map_err(step("case 2 figure"))?;
    errors.push(error_row("Case 2: rectangle, spin-translate", &rep2));
    let _ = writeln!(
        md,
        "## 4. Case 2: the 2×3 rectangle tracks a 3-DoF trajectory (paper Fig. 6)\n\n\
         Straight line at {} m/s while the heading turns at {} rad/s, from an offset of {}; \
         structure PI controller, {:.0} ms delay. Energy {:.2} rad²/s, \
         bound Σω² ≤ σmax²‖V‖² {} at all {} steps; final error {:.2} mm, {:.2} mm, {:.3}°.\n\n![case 2](case2.png)\n",
        param(&spin, "speed"),
        param(&spin, "rate"),
        offset_text(cfg2.initial_offset),
        rep2.delay * 1e3,
        rep2.energy,
        if rep2.bound_holds { "held" } else { "FAILED" },
        rep2.steps,
        rep2.final_error[0] * 1e3,
        rep2.final_error[1] * 1e3,
        rep2.final_error[2].to_degrees()
    );

    // Case 3 goes here (aggregation).
    md.push_str(&case3(settings, &mut w, &mut errors, &mut summary, hex)?);

    // Case 4: payloads.
    let hex_structure = Structure::new(&hex.positions(), &hex_sol.headings, hex.wheel_radius)
        .map_err(step("case 4"))?;
    let scurve = Trajectory::parse("s-curve").map_err(step("trajectory"))?;
    let masses = PAYLOADS.map(|m| format!("{m} kg")).join(" and ");
    let _ = writeln!(
        md,
        "## 6. Case 4: transport with a payload (paper Fig. 8)\n\n\
         The hexagon cage on the s-curve (tight turns, heading along the tangent) carrying \
         nothing, {masses} (payload model in README: lag and speed loss growing with \
         load).\n\n| payload (kg) | RMS x (mm) | RMS y (mm) | RMS ψ (deg) | max xy (mm) | energy |\n|---|---|---|---|---|---|"
    );
    let mut payload_rows = Vec::new();
    let mut payload_figures = String::new();
    for mass in std::iter::once(0.0).chain(PAYLOADS) {
        let cfg4 = SimConfig {
            duration: duration(scurve.default_duration()),
            payload_mass: mass,
            ..base.clone()
        };
        let (rep4, trace4) = simulate(&hex_structure, &scurve, &cfg4).map_err(step("case 4"))?;
        let _ = writeln!(
            md,
            "| {mass} | {:.3} | {:.3} | {:.3} | {:.3} | {:.2} |",
            rep4.rms_error[0] * 1e3,
            rep4.rms_error[1] * 1e3,
            rep4.rms_error[2].to_degrees(),
            rep4.max_error[0].hypot(rep4.max_error[1]) * 1e3,
            rep4.energy
        );
        if mass > 0.0 {
            let name = format!("case4-{}kg.png", mass);
            let _ = writeln!(payload_figures, "![{mass} kg]({name})");
            let fig = w.path(&name);
            plot::simulation::simulation_grid(
                &format!("Case 4: hexagon cage on the s-curve carrying {mass} kg"),
                &hex_structure,
                trace4.as_ref().expect("recorded"),
                cfg4.dt,
                hex.module_diameter,
                cfg4.max_wheel_speed,
            )
            .save(&fig)
            .map_err(step("case 4 figure"))?;
            errors.push(error_row(
                &format!("Case 4: hexagon, s-curve, {mass} kg"),
                &rep4,
            ));
        }
        payload_rows
            .push(json!({"payload_kg": mass, "rms_error": rep4.rms_error, "energy": rep4.energy}));
    }
    let _ = writeln!(
        md,
        "\n{payload_figures}\nAs in the paper, tracking degrades with the heavier payload; the \
         magnitudes follow from our payload model, not from measurement.\n"
    );
    summary.insert("payload".into(), Value::Array(payload_rows));

    // Tracking-error table.
    let _ = writeln!(
        md,
        "## Tracking errors\n\n| case | RMS x (mm) | RMS y (mm) | RMS heading (deg) | max x (mm) | max y (mm) | max heading (deg) | energy (rad²/s) |\n|---|---|---|---|---|---|---|---|"
    );
    for e in &errors {
        let _ = writeln!(
            md,
            "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {} |",
            e.case,
            e.rms[0] * 1e3,
            e.rms[1] * 1e3,
            e.rms[2].to_degrees(),
            e.max[0] * 1e3,
            e.max[1] * 1e3,
            e.max[2].to_degrees(),
            e.energy.map_or("—".to_string(), |v| format!("{v:.2}"))
        );
    }
    summary.insert(
        "tracking_errors".into(),
        Value::Array(
            errors
                .iter()
                .map(|e| json!({"case": e.case, "rms_error": e.rms, "max_error": e.max, "energy": e.energy}))
                .collect(),
        ),
    );
    let _ = writeln!(
        md,
        "\n## Where we differ from the paper\n\n\
         - Kinematic simulation only: no wheel slip (except the payload model), no motor dynamics; \
         with ideal kinematics the structure's tracking error does not depend on the headings \
         (M⁺M = I), only the energy does.\n\
         - Energy: see §2: the optimized headings minimize the worst case, and need not be the \
         cheapest on a given path.\n\
         - Rates: control at 100 Hz with the paper's 20 ms delay; the paper's motors run at 500 Hz.\n"
    );

    crate::io::write_atomic(&report_path, md.as_bytes()).map_err(|source| ReproduceError::Io {
        path: report_path.clone(),
        source,
    })?;
    let summary = Value::Object(summary);
    let sp = w.path("summary.json");
    crate::io::write_atomic(
        &sp,
        (serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n").as_bytes(),
    )
    .map_err(|source| ReproduceError::Io {
        path: sp.clone(),
        source,
    })?;
    Ok(Study {
        files: w.files,
        summary,
    })
}

/// Case 1: one lone module (the module controller) tracks the 0.25 m circle from an offset.
fn case1(
    settings: &Settings,
    w: &mut Writer,
    errors: &mut Vec<ErrorRow>,
) -> Result<String, ReproduceError> {
    use crate::control::module::{simulate_module, ModuleSimConfig};
    let circle = Trajectory::parse("circle:radius=0.25").map_err(step("trajectory"))?;
    let config = ModuleSimConfig {
        duration: settings.duration(circle.default_duration()),
        initial_offset: [0.05, -0.05, 0.4],
        seed: settings.seed,
        ..ModuleSimConfig::default()
    };
    let (rep, trace) = simulate_module(&circle, &config).map_err(step("case 1"))?;
    let fig = w.path("case1.png");
    crate::aggregate::plot::module_tracking_grid(
        "Case 1: one module tracks a 0.25 m circle",
        trace.as_ref().expect("recorded"),
    )
    .save(&fig)
    .map_err(step("case 1 figure"))?;
    errors.push(ErrorRow {
        case: "Case 1: one module, 0.25 m circle (after the first 20 %)".into(),
        rms: [rep.rms_error.x, rep.rms_error.y, rep.rms_error.theta],
        max: [rep.max_error.x, rep.max_error.y, rep.max_error.theta],
        energy: None,
    });
    Ok(format!(
        "## 3. Case 1: one module tracks a 0.25 m circle (paper Fig. 5)\n\n\
         A lone module (unicycle: wheel speed and steering rate, |v| ≤ 0.073 m/s) with the module \
         controller of DESIGN.md §5 starts {} off the circle (speed {} m/s, {:.0} s, {:.0} ms \
         delay). After the first 20 % of the run: RMS error x {:.3} mm, \
         y {:.3} mm, heading {:.3}°; max {:.3} mm, {:.3} mm, {:.3}°; final {:.2e} m.\n\n![case 1](case1.png)\n\n",
        offset_text(config.initial_offset),
        param(&circle, "speed"),
        rep.duration,
        rep.delay * 1e3,
        rep.rms_error.x * 1e3,
        rep.rms_error.y * 1e3,
        rep.rms_error.theta.to_degrees(),
        rep.max_error.x * 1e3,
        rep.max_error.y * 1e3,
        rep.max_error.theta.to_degrees(),
        rep.final_error.x.hypot(rep.final_error.y),
    ))
}

/// Case 3: six lone modules aggregate around a cylinder into the hexagon cage, dock, turn their
/// wheels to the optimized headings and carry the cylinder along a figure-eight.
fn case3(
    settings: &Settings,
    w: &mut Writer,
    errors: &mut Vec<ErrorRow>,
    summary: &mut serde_json::Map<String, Value>,
    hex: &Formation,
) -> Result<String, ReproduceError> {
    use crate::aggregate::{self, plot as aplot, Object, StartSpec};
    let object = Object::parse("cylinder:radius=0.045").map_err(step("case 3 object"))?;
    let trajectory = Trajectory::parse("figure8").map_err(step("trajectory"))?;
    let start = StartSpec::parse(&format!("random:seed={}", settings.seed % 1000))
        .map_err(step("case 3 start"))?;
    let starts =
        aggregate::resolve_start(&start, hex, &trajectory).map_err(step("case 3 start"))?;
    let options = aggregate::AggregateSettings {
        transport_duration: Some(settings.duration(trajectory.default_duration())),
        payload_mass: PAYLOADS[0],
        ..aggregate::AggregateSettings::default()
    };
    let outcome =
        aggregate::run(hex, &object, &starts, &trajectory, &options).map_err(step("case 3"))?;
    let r = &outcome.report;
    let paths = w.path("case3-paths.png");
    aplot::paths_grid(&outcome, &trajectory)
        .save(&paths)
        .map_err(step("case 3 figure"))?;
    let gif = w.path("case3.gif");
    let frames = if settings.quick { 40 } else { 120 };
    aplot::animate(&outcome, &gif, frames, (480, 480), 80).map_err(step("case 3 animation"))?;
    let t = &r.transport;
    summary.insert(
        "aggregation".into(),
        json!({"caged": r.caged, "min_clearance_undocked": r.min_clearance_undocked.clearance,
               "overlap_free": r.overlap_free, "stages": r.stages.iter().map(|s| json!({"name": s.name, "start": s.start, "end": s.end})).collect::<Vec<_>>(),
               "transport_rms_error": t.rms_error}),
    );
    errors.push(ErrorRow {
        case: format!(
            "Case 3: hexagon cage carrying the cylinder ({} kg), figure8",
            options.payload_mass
        ),
        rms: t.rms_error,
        max: t.max_error,
        energy: Some(t.energy),
    });
    let mut stages = String::new();
    for s in &r.stages {
        let _ = write!(stages, "{} {:.1}–{:.1} s; ", s.name, s.start, s.end);
    }
    Ok(format!(
        "## 5. Case 3: six modules aggregate around a cylinder and carry it (paper Fig. 7)\n\n\
         {} lone modules from seeded random starts; the object is {} \
         (caged: {}, clearance to the modules {:.1} mm, largest gap between neighbours {}). \
         Slots by the Hungarian method on travel distance ({:.3} m in all); modules dock one at a \
         time, each onto one already in place, the last {:.0} cm along the docking face normal; \
         then every wheel turns on the spot to its optimized heading (base motion {:.1e} m) and \
         the structure carries {} kg along the figure-eight. Stages: {}\
         minimum clearance between bodies not docked to each other: {:.2} mm (at t = {:.1} s, {} / {}); \
         overlap-free: {}. Transport RMS error {:.3} mm, {:.3} mm, {:.3}°, energy {:.2} rad²/s.\n\n\
         ![paths](case3-paths.png)\n\n![animation](case3.gif)\n\n",
        starts.len(),
        object.spec(),
        r.caged,
        r.cage.clearance * 1e3,
        r.cage.escape_gap.map_or("—".to_string(), |g| format!("{:.1} mm", g * 1e3)),
        r.assignment_distance,
        aggregate::FINAL_APPROACH * 100.0,
        r.reorient_base_motion,
        options.payload_mass,
        stages,
        r.min_clearance_undocked.clearance * 1e3,
        r.min_clearance_undocked.t,
        r.min_clearance_undocked.between[0],
        r.min_clearance_undocked.between[1],
        r.overlap_free,
        t.rms_error[0] * 1e3,
        t.rms_error[1] * 1e3,
        t.rms_error[2].to_degrees(),
        t.energy,
    ))
}
