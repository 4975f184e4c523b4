//! Result files, the full-rank check, and exports (JUnit XML, ROS 2 parameters).

use serde_json::{json, Map, Value};

use crate::formation::Formation;
use crate::objective::{Evaluation, Objective};
use crate::optimize::{OptimizeSettings, Solution};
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

/// The dynamic model's run totals: electrical energy and copper loss (J), peak current (A),
/// largest slip speed (m/s), share of sliding wheel-substeps and failed docks.
pub fn dynamic_json(x: &ExtrasTotals) -> Map<String, Value> {
    object(json!({
        "model": "dynamic",
        "electrical_energy_j": x.electrical_energy,
        "copper_loss_j": x.copper_loss_energy,
        "max_current_a": x.peak_current,
        "max_slip_speed": x.max_slip_speed,
        "slip_fraction": x.slip_fraction(),
        "dock_failures": x.dock_failures,
    }))
}

/// The keys [`dynamic_json`] writes.
pub const DYNAMIC_KEYS: [&str; 7] = [
    "model",
    "electrical_energy_j",
    "copper_loss_j",
    "max_current_a",
    "max_slip_speed",
    "slip_fraction",
    "dock_failures",
];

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
        for key in DYNAMIC_KEYS {
            m.insert(key.to_string(), opt[key].clone());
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
    m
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

/// Verdict of the full-rank check for one formation.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckRow {
    /// File the formation came from.
    pub file: String,
    /// Formation name.
    pub name: String,
    /// Number of modules.
    pub n: usize,
    /// f, cond and singular values of M from faer's SVD.
    pub evaluation: Evaluation,
    /// Whether a recorded `energy_check` says its bound held (None when the file has none).
    pub bound_holds: Option<bool>,
    /// None when the check passes, else why it fails.
    pub failure: Option<String>,
    /// The recorded `optimization.certificate` of a result file, when it has one.
    pub certificate: Option<Value>,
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
    CheckRow {
        file: file.to_string(),
        name: formation.name.clone(),
        n: formation.len(),
        evaluation,
        bound_holds,
        failure,
        certificate,
    }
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
        "verdict": if row.failure.is_none() { "pass" } else { "fail" },
        "reason": row.failure,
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

/// JUnit XML for check rows: one test case per formation, failures with their reason.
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
            "    <testcase classname=\"omniform.check\" name=\"{}\" file=\"{}\">\n      <system-out>rank={} cond={:.6} sigma_min={:.6} sigma_max={:.6}</system-out>\n",
            xml_escape(&r.name),
            xml_escape(&r.file),
            e.rank,
            e.cond,
            e.sigma_min,
            e.sigma_max
        );
        if let Some(why) = &r.failure {
            s += &format!("      <failure message=\"{}\"/>\n", xml_escape(why));
        }
        s += "    </testcase>\n";
    }
    s += "  </testsuite>\n</testsuites>\n";
    s
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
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
