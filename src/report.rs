//! Result files, the full-rank check, and exports (JUnit XML, ROS 2 parameters).

use serde_json::{json, Map, Value};

use crate::formation::Formation;
use crate::objective::{Evaluation, Objective};
use crate::optimize::{OptimizeSettings, Solution};
use crate::physics::ledger::destinations;
use crate::sim::compare::ConfigurationRow;
use crate::sim::energy::{DirectionSweep, ExtrasTotals};
use crate::sim::energy_check::EnergyCheck;
use crate::sim::{SimReport, SimSettings};

fn object(v: Value) -> Map<String, Value> {
    match v {
        Value::Object(m) => m,
        _ => unreachable!("json! object"),
    }
}

fn xyz(v: [f64; 3]) -> Value {
    json!({"x": v[0], "y": v[1], "psi": v[2]})
}

/// The figures of one simulation: energy (rad²/s), bound, tracking errors (m, rad), wheel speeds,
/// and under the dynamic model its electrical figures (J, A), slip (m/s, share) and dock failures.
pub fn simulation_json(report: &SimReport) -> Map<String, Value> {
    let mut m = object(json!({
        "energy": report.energy,
        "bound_holds": report.bound_holds,
        "bound_min_slack": report.bound_min_slack,
        "bound_violations": report.bound_violations,
        "bound_min_relative_slack": report.bound_min_relative_slack,
        "rms_error": report.rms_error,
        "max_error": report.max_error,
        "final_error": report.final_error,
        "max_wheel_speed": report.max_wheel_speed,
        "saturated_fraction": report.saturated_fraction,
        "steps": report.steps,
        "dt": report.dt,
        "duration": report.duration,
        "delay": report.delay,
    }));
    if let Some(x) = &report.extras {
        m.extend(dynamic_json(x));
    }
    m
}

/// The dynamic model's run totals: electrical energy and where it went (J: copper, drivetrain,
/// rim work split into slip, rolling and structure work, the change of stored wheel energy and
/// the integrator's loss), peak current (A), largest slip speed (m/s), share of sliding
/// wheel-substeps and failed docks.
pub fn dynamic_json(x: &ExtrasTotals) -> Map<String, Value> {
    let mut m = object(json!({"model": "dynamic"}));
    for (key, value) in destinations(x.electrical_energy, x.copper_loss_energy, &x.ledger) {
        m.insert(key.into(), json!(value));
    }
    m.extend(object(json!({
        "max_current_a": x.peak_current,
        "max_slip_speed": x.max_slip_speed,
        "slip_fraction": x.slip_fraction(),
        "dock_failures": x.dock_failures,
    })));
    m
}

/// The keys [`dynamic_json`] writes, in order.
pub fn dynamic_keys() -> Vec<String> {
    dynamic_json(&ExtrasTotals::default())
        .into_iter()
        .map(|(k, _)| k)
        .collect()
}

/// The settings of a simulation (SI units), for reports.
pub fn sim_config_json(config: &SimSettings) -> Map<String, Value> {
    let mut m = object(json!({
        "duration": config.duration,
        "dt": config.dt,
        "delay": config.delay,
        "noise": config.noise_position,
        "noise_psi": config.noise_heading,
        "seed": config.seed,
        "saturation": config.saturation,
        "max_wheel_speed": config.max_wheel_speed,
        "initial_offset": xyz(config.initial_offset),
        "kp": xyz(config.gains.kp),
        "ki": xyz(config.gains.ki),
        "payload_mass": config.payload_mass,
    }));
    if let Some(d) = config.model.dynamic_settings() {
        m.insert("model".into(), json!(config.model.name()));
        m.insert("wheel_scaling".into(), json!(d.scale_wheels));
        m.insert("physics".into(), json!(d.physics));
        if let Some(o) = &d.object {
            m.insert("object".into(), json!(o));
        }
    }
    m
}

/// Direction-sweep figures: worst-case and mean translation energy rates, rotation energy rate.
pub fn sweep_json(sweep: &DirectionSweep) -> Map<String, Value> {
    object(json!({
        "worst_case_translation_energy": sweep.translation_max_exact,
        "worst_case_translation_direction_deg": sweep.translation_max_direction.to_degrees(),
        "sampled_max_translation_energy": sweep.translation_max,
        "mean_translation_energy": sweep.translation_mean,
        "worst_case_rotation_energy": sweep.rotation,
        "directions": sweep.directions,
    }))
}

/// One heading configuration's figures: name, headings (rad), cond, σ_max² (1/m²), the
/// simulation report and the direction sweep.
pub fn configuration_json(row: &ConfigurationRow) -> Map<String, Value> {
    let mut m = object(json!({
        "configuration": row.configuration.name,
        "headings": row.configuration.headings,
        "cond": row.structure.evaluation().cond,
        "sigma_max_squared": row.structure.sigma_max_sq(),
    }));
    m.extend(simulation_json(&row.report));
    m.extend(sweep_json(&row.sweep));
    m
}

/// The `energy_check` object of a result file (`bound_holds` covers the baseline's run too).
pub fn energy_check_json(check: &EnergyCheck) -> Map<String, Value> {
    let mut m = object(json!({
        "mode": check.level.name(),
        "trajectory": check.trajectory.to_string(),
        "settings": sim_config_json(&check.settings),
    }));
    let opt = configuration_json(&check.optimal);
    for key in [
        "energy",
        "bound_holds",
        "bound_min_slack",
        "bound_violations",
        "bound_min_relative_slack",
        "rms_error",
        "max_error",
        "max_wheel_speed",
        "saturated_fraction",
        "worst_case_translation_energy",
        "worst_case_rotation_energy",
        "mean_translation_energy",
        "sigma_max_squared",
    ] {
        m.insert(key.to_string(), opt[key].clone());
    }
    if check.optimal.report.extras.is_some() {
        for key in dynamic_keys() {
            m.insert(key.clone(), opt[&key].clone());
        }
    }
    match &check.baseline {
        Some(b) => {
            let bj = configuration_json(b);
            if !b.report.bound_holds {
                m.insert("bound_holds".into(), json!(false));
            }
            m.insert(
                "energy_saving_vs_baseline".into(),
                json!(1.0 - check.optimal.report.energy / b.report.energy),
            );
            if let (Some(x), Some(y)) = (&check.optimal.report.extras, &b.report.extras) {
                m.insert(
                    "electrical_saving_vs_baseline".into(),
                    json!(1.0 - x.electrical_energy / y.electrical_energy),
                );
            }
            m.insert("baseline".into(), Value::Object(bj));
        }
        None => {
            m.insert("baseline".into(), Value::Null);
        }
    }
    m
}

/// The `optimization` object of a result file (angles in radians, `headings_deg` in degrees).
pub fn optimization_report(solution: &Solution, options: &OptimizeSettings) -> Map<String, Value> {
    let e = &solution.evaluation;
    let mut m = object(json!({
        "objective": solution.objective,
        "cond": e.cond,
        "sigma_max": e.sigma_max,
        "sigma_min": e.sigma_min,
        "sigma_max_squared": e.sigma_max * e.sigma_max,
        "rank": e.rank,
        "lower_bound": solution.lower_bound,
        "gap": solution.gap,
        "dual_certified": solution.dual_certified,
        "solver": options.solver.name(),
        "found_by": solution.origin.name(),
        "starts": options.starts,
        "seed": options.seed,
        "evaluations": solution.evaluations,
        "polish_iterations": solution.polish_iterations,
        "elapsed_s": solution.elapsed_s,
        "headings_deg": solution.headings.iter().map(|t| t.to_degrees()).collect::<Vec<f64>>(),
    }));
    // Recorded only off the paper's default, so default results stay as they were.
    if solution.sigma_weight != crate::objective::DEFAULT_SIGMA_WEIGHT {
        m.insert("sigma_weight".into(), json!(solution.sigma_weight));
    }
    if let Some(c) = &solution.certificate {
        m.insert("certificate".into(), certificate_json(c));
    }
    // Recorded only where the budget differs from the full one, so small results stay as they were.
    if solution.search.budget.large {
        m.insert("search".into(), search_json(&solution.search));
    }
    m
}

/// The `search` object of a large formation's result: what Nelder-Mead, the swarms and the kink
/// polish ran with and reached (raw values of f before the floor polish; null when none ran).
pub fn search_json(s: &crate::optimize::SearchSummary) -> Value {
    let b = &s.budget;
    json!({
        "budget": "large-formation",
        "nelder_mead": {
            "starts": s.nelder_mead_starts,
            "headings_per_start": b.nelder_mead_block,
            "max_iterations": b.nelder_mead_iterations,
            "evaluations": s.nelder_mead_evaluations,
            "best_raw_objective": s.nelder_mead_best.filter(|v| v.is_finite()),
        },
        "particle_swarm": {
            "swarms": s.swarms,
            "particles": b.swarm_particles,
            "iterations": b.swarm_iterations,
            "evaluations": s.swarm_evaluations,
            "best_raw_objective": s.swarm_best.filter(|v| v.is_finite()),
        },
        "kink_polishes": s.kink_polishes,
    })
}

/// The `certificate` object of a result file (present only with `optimize --certify`).
pub fn certificate_json(c: &crate::optimize::certify::Certificate) -> Value {
    json!({
        "status": c.status.name(),
        "lower_bound": c.lower_bound,
        "gap": c.gap,
        "tolerance": c.tolerance,
        "nodes": c.nodes,
        "elapsed_s": c.elapsed_s,
    })
}

/// The first figure of `solution` that is not a finite number (headings, objective, cond, σ,
/// bound, gap), or None. Writers refuse such a solution rather than write `null` or `inf`.
pub fn non_finite_field(solution: &Solution) -> Option<&'static str> {
    let e = &solution.evaluation;
    if solution.headings.iter().any(|h| !h.is_finite()) {
        return Some("headings");
    }
    [
        ("objective", solution.objective),
        ("cond", e.cond),
        ("sigma_max", e.sigma_max),
        ("sigma_min", e.sigma_min),
        ("lower_bound", solution.lower_bound),
        ("gap", solution.gap),
    ]
    .into_iter()
    .find(|(_, v)| !v.is_finite())
    .map(|(k, _)| k)
}

/// The result formation: `formation` with the optimal headings and the `optimization` report.
pub fn result_formation(
    formation: &Formation,
    solution: &Solution,
    options: &OptimizeSettings,
) -> Formation {
    let mut f = formation.with_headings(&solution.headings);
    f.optimization = Some(optimization_report(solution, options));
    f
}

/// `check` marks M near-singular when cond(M) exceeds this many times the reference cond: the
/// optimum's (recorded in a result file's `optimization`, else found by a short optimization for
/// formations of at most [`NEAR_SINGULAR_OPTIMIZE_MAX_N`] modules), or for larger formations the
/// certified floor max(1, √(n/(2Σ|r_i|²))) that no headings can beat. At 100 times the best
/// achievable cond the weakest twist direction needs 100 times more wheel speed, relative to the
/// strongest, than the best headings would: rank is still full, but such headings are a mistake.
pub const NEAR_SINGULAR_FACTOR: f64 = 100.0;

/// Largest formation for which `check` runs the optimizer to quote the optimum's cond.
pub const NEAR_SINGULAR_OPTIMIZE_MAX_N: usize = 64;

/// Verdict of the full-rank check for one formation.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckRow {
    /// File the formation came from.
    pub file: String,
    /// Formation name.
    pub name: String,
    /// Number of modules.
    pub n: usize,
    /// f, cond and singular values of M from its SVD ([`crate::linalg::svd3`]).
    pub evaluation: Evaluation,
    /// Whether a recorded `energy_check` says its bound held (None when the file has none).
    pub bound_holds: Option<bool>,
    /// None when the check passes, else why it fails.
    pub failure: Option<String>,
    /// The recorded `optimization.certificate` of a result file, when it has one.
    pub certificate: Option<Value>,
    /// Whether M is near-singular: full rank, but cond above [`NEAR_SINGULAR_FACTOR`] × the reference.
    pub near_singular: bool,
    /// The warning to print when `near_singular`, with the reference (optimum's) cond.
    pub warning: Option<String>,
}

/// Checks that M is full rank (and cond ≤ `max_cond` when given) at the given headings (radians).
pub fn check(
    file: &str,
    formation: &Formation,
    headings: &[f64],
    max_cond: Option<f64>,
) -> CheckRow {
    let objective = Objective::new(&formation.positions(), formation.wheel_radius);
    let evaluation = objective.evaluate_svd(headings);
    let bound_holds = formation
        .energy_check
        .as_ref()
        .and_then(|m| m.get("bound_holds"))
        .and_then(Value::as_bool);
    let failure = if evaluation.rank < 3 {
        Some(format!(
            "M has rank {} < 3: the structure cannot follow an arbitrary 3-DoF twist",
            evaluation.rank
        ))
    } else if let Some(limit) = max_cond.filter(|&c| evaluation.cond > c) {
        Some(format!(
            "cond(M) = {:.4} exceeds --max-cond {limit}",
            evaluation.cond
        ))
    } else if bound_holds == Some(false) {
        Some("the recorded energy check failed (bound_holds = false)".to_string())
    } else {
        None
    };
    let certificate = formation
        .optimization
        .as_ref()
        .and_then(|m| m.get("certificate"))
        .cloned();
    let warning = if evaluation.rank == 3 {
        near_singular_warning(formation, &objective, evaluation.cond)
    } else {
        None
    };
    CheckRow {
        file: file.to_string(),
        name: formation.name.clone(),
        n: formation.len(),
        evaluation,
        bound_holds,
        failure,
        certificate,
        near_singular: warning.is_some(),
        warning,
    }
}

/// The near-singular warning for headings with `cond`, or None (see [`NEAR_SINGULAR_FACTOR`]).
fn near_singular_warning(
    formation: &Formation,
    objective: &Objective,
    cond: f64,
) -> Option<String> {
    let floor = crate::objective::cond_floor(&formation.positions());
    if cond <= NEAR_SINGULAR_FACTOR * floor {
        return None;
    }
    let recorded = formation
        .optimization
        .as_ref()
        .and_then(|m| m.get("cond"))
        .and_then(Value::as_f64)
        .filter(|c| c.is_finite());
    let optimum = recorded.or_else(|| {
        (formation.len() <= NEAR_SINGULAR_OPTIMIZE_MAX_N).then(|| {
            let quick = OptimizeSettings {
                starts: 2,
                threads: 1,
                ..OptimizeSettings::default()
            };
            crate::optimize::optimize(objective, &quick).evaluation.cond
        })
    });
    let (reference, what) = match optimum {
        Some(c) => (c.max(floor), format!("the optimum's cond is {c:.4}")),
        None => (floor, format!("no headings can get below cond {floor:.4}")),
    };
    (cond > NEAR_SINGULAR_FACTOR * reference).then(|| {
        format!(
            "near-singular M: cond {cond:.4} is more than {NEAR_SINGULAR_FACTOR} times the best \
             achievable ({what}); the weakest twist direction needs {:.0} times the wheel speed",
            cond / reference
        )
    })
}

/// The text report of check rows: one line per file, `PASS`/`FAIL`, rank, cond, σ (1/m), and a
/// `warning:` line under a near-singular one.
pub fn check_text(rows: &[CheckRow]) -> String {
    let mut s = String::new();
    for r in rows {
        let e = &r.evaluation;
        s += &format!(
            "{}: {} (n = {}, rank {}, cond {:.4}, σmin {:.4} 1/m, σmax {:.4} 1/m{}{}){}\n",
            r.file,
            if r.failure.is_none() { "PASS" } else { "FAIL" },
            r.n,
            e.rank,
            e.cond,
            e.sigma_min,
            e.sigma_max,
            r.bound_holds
                .map(|b| format!(", bound_holds {b}"))
                .unwrap_or_default(),
            check_certificate_text(r),
            r.failure
                .as_ref()
                .map(|w| format!(": {w}"))
                .unwrap_or_default()
        );
        if let Some(w) = &r.warning {
            s += &format!("{}: warning: {w}\n", r.file);
        }
    }
    s
}

/// ", certificate proven (lower bound …, gap …)" for a check line, or "" without a certificate.
pub fn check_certificate_text(row: &CheckRow) -> String {
    let Some(c) = &row.certificate else {
        return String::new();
    };
    let num = |k: &str| c.get(k).and_then(Value::as_f64).unwrap_or(f64::NAN);
    format!(
        ", certificate {} (lower bound {:.9}, gap {:.3e})",
        c.get("status").and_then(Value::as_str).unwrap_or("?"),
        num("lower_bound"),
        num("gap")
    )
}

/// The summary line of a certificate: status, certified bound, gap, boxes and time.
pub fn certificate_line(c: &crate::optimize::certify::Certificate) -> String {
    format!(
        "certificate: {} (certified lower bound {:.9}, gap {:.3e}, tolerance {:e}; {} boxes in {:.3} s).",
        c.status.name(),
        c.lower_bound,
        c.gap,
        c.tolerance,
        c.nodes,
        c.elapsed_s
    )
}

/// JSON value of a check row.
pub fn check_row_json(row: &CheckRow) -> Value {
    let e = &row.evaluation;
    let mut v = json!({
        "file": row.file,
        "name": row.name,
        "n": row.n,
        "rank": e.rank,
        "cond": finite_or_null(e.cond),
        "sigma_min": e.sigma_min,
        "sigma_max": e.sigma_max,
        "objective": finite_or_null(e.objective),
        "bound_holds": row.bound_holds,
        "near_singular": row.near_singular,
        "verdict": if row.failure.is_none() { "pass" } else { "fail" },
        "reason": row.failure,
        "warning": row.warning,
    });
    if let (Some(c), Some(m)) = (&row.certificate, v.as_object_mut()) {
        m.insert("certificate".into(), c.clone());
    }
    v
}

fn finite_or_null(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// JUnit XML for check rows: one test case per formation, failures with their reason, a
/// `near_singular` property and the warning in `system-err`. Well-formed XML 1.0 for any names:
/// markup characters are escaped, and characters XML 1.0 forbids (see [`xml_text`]) are replaced.
pub fn junit_xml(rows: &[CheckRow]) -> String {
    let failures = rows.iter().filter(|r| r.failure.is_some()).count();
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    s += &format!(
        "<testsuites name=\"omniform check\" tests=\"{}\" failures=\"{failures}\">\n  <testsuite name=\"omniform check\" tests=\"{}\" failures=\"{failures}\">\n",
        rows.len(),
        rows.len()
    );
    for r in rows {
        let e = &r.evaluation;
        s += &format!(
            "    <testcase classname=\"omniform.check\" name=\"{}\" file=\"{}\">\n      <properties><property name=\"near_singular\" value=\"{}\"/></properties>\n",
            xml_text(&r.name),
            xml_text(&r.file),
            r.near_singular
        );
        if let Some(why) = &r.failure {
            s += &format!("      <failure message=\"{}\"/>\n", xml_text(why));
        }
        s += &format!(
            "      <system-out>rank={} cond={:.6} sigma_min={:.6} sigma_max={:.6}</system-out>\n",
            e.rank, e.cond, e.sigma_min, e.sigma_max
        );
        if let Some(w) = &r.warning {
            s += &format!("      <system-err>warning: {}</system-err>\n", xml_text(w));
        }
        s += "    </testcase>\n";
    }
    s += "  </testsuite>\n</testsuites>\n";
    s
}

/// `s` as XML 1.0 character data or attribute value: `&`, `<`, `>`, `"`, `'` escaped, tab, line
/// feed and carriage return as character references (so attribute values keep them), and every
/// character XML 1.0 forbids even escaped (U+0000–U+001F but those three, U+FFFE, U+FFFF)
/// replaced by U+FFFD.
pub fn xml_text(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' => out.push_str("&#9;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\u{0}'..='\u{1f}' | '\u{fffe}' | '\u{ffff}' => out.push('\u{fffd}'),
            c => out.push(c),
        }
    }
    out
}

/// ROS 2 parameter YAML for a robot controller: module ids, wheel headings (rad), wheel radius (m).
pub fn ros_params_yaml(node: &str, formation: &Formation, headings: &[f64]) -> String {
    let ids: Vec<String> = formation
        .modules
        .iter()
        .map(|m| json!(m.id).to_string())
        .collect();
    let th: Vec<String> = headings.iter().map(|t| format!("{t:?}")).collect();
    format!(
        "{node}:\n  ros__parameters:\n    module_ids: [{}]\n    wheel_headings: [{}]\n    wheel_radius: {:?}\n",
        ids.join(", "),
        th.join(", "),
        formation.wheel_radius
    )
}

#[cfg(test)]
#[path = "report_tests.rs"]
mod builder_tests;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::families;

    #[test]
    fn check_fails_parallel_wheels_and_passes_tangential() {
        let f = families::ring(6).unwrap();
        let bad = check("r.json", &f, &[0.0; 6], None);
        assert_eq!(bad.evaluation.rank, 2);
        assert!(bad.failure.is_some());
        let t = crate::kinematics::tangential_headings(&f.positions());
        let good = check("r.json", &f, &t, None);
        assert!(good.failure.is_none(), "{good:?}");
        let strict = check("r.json", &f, &t, Some(2.0));
        assert!(strict.failure.unwrap().contains("max-cond"));
    }

    #[test]
    fn junit_has_one_case_per_row_and_escapes() {
        let f = families::ring(6).unwrap();
        let rows = vec![check("a<b>.json", &f, &[0.0; 6], None)];
        let x = junit_xml(&rows);
        assert_eq!(x.matches("<testcase").count(), 1);
        assert!(x.contains("a&lt;b&gt;.json") && x.contains("<failure"));
    }

    #[test]
    fn energy_check_carries_the_relative_slack_at_top_level() {
        let f = families::ring(4).unwrap();
        let t = crate::kinematics::tangential_headings(&f.positions());
        let c = crate::sim::energy_check::run(
            &f.positions(),
            &t,
            f.wheel_radius,
            &crate::sim::StructureBody::of(&f),
            crate::sim::energy_check::EnergyCheckLevel::Quick,
            false,
        )
        .unwrap();
        let m = energy_check_json(&c);
        assert_eq!(
            m["bound_min_relative_slack"],
            json!(c.optimal.report.bound_min_relative_slack)
        );
    }

    #[test]
    fn ros_yaml_lists_ids_and_headings() {
        let f = families::line(3).unwrap();
        let y = ros_params_yaml("omni", &f, &[0.5, 1.0, 1.5]);
        assert!(y.starts_with("omni:\n  ros__parameters:\n"));
        assert!(y.contains("module_ids: [\"0\", \"1\", \"2\"]"));
        assert!(y.contains("wheel_headings: [0.5, 1.0, 1.5]"));
        assert!(y.contains("wheel_radius: 0.028"));
    }
}
