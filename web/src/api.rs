//! The functions the page calls, as plain Rust: JSON text in, JSON text out, errors as the
//! library's message (with its causes). `lib.rs` exports each to JavaScript unchanged.

use serde_json::{json, Map, Value};

use crate::options::{self, ExportOptions, OptimizeOptions, SimulationOptions};
use omniform::command::compare as compare_cmd;
use omniform::command::export as export_cmd;
use omniform::command::optimize as optimize_cmd;
use omniform::command::simulate::{self as simulate_cmd, SimulateRequest};
use omniform::report;
use omniform::sim::energy;
use omniform::sim::Structure;
use omniform::Formation;

/// Most samples per series of the time series [`simulate`] returns (the report uses every step).
pub const MAX_TRACE_SAMPLES: usize = 1500;

/// Most directions [`directions`] samples.
pub const MAX_DIRECTIONS: usize = 3600;

/// An error's message followed by its causes, as the CLI prints them (`a: b: c`).
pub fn message(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let part = s.to_string();
        if !text.ends_with(&part) {
            text.push_str(": ");
            text.push_str(&part);
        }
        source = s.source();
    }
    text
}

/// The file stem of `source` ("formations/ring-12.json" → "ring-12"): a formation's default name.
pub fn stem(source: &str) -> &str {
    let base = source.rsplit(['/', '\\']).next().unwrap_or(source);
    match base.rsplit_once('.') {
        Some((s, _)) if !s.is_empty() => s,
        _ if base.is_empty() => "formation",
        _ => base,
    }
}

/// Parses and validates a formation or result file's text, named `source` in errors.
pub fn load(text: &str, source: &str) -> Result<Formation, String> {
    Formation::from_json_str(text, source, stem(source)).map_err(|e| message(&e))
}

fn to_text(value: &Value) -> String {
    value.to_string()
}

fn err(e: omniform::command::CommandError) -> String {
    message(&e)
}

/// The formation's drawing data: modules (file frame, m), docks (module indices), the structure
/// frame positions r_i (m), the lower bound of f and the energy floor n/(2R²) (1/m²).
pub fn validate(text: &str, source: &str) -> Result<String, String> {
    let f = load(text, source)?;
    Ok(to_text(&formation_json(&f)))
}

fn formation_json(f: &Formation) -> Value {
    let modules: Vec<Value> = f
        .modules
        .iter()
        .map(|m| json!({"id": m.id, "x": m.x, "y": m.y, "heading": m.heading}))
        .collect();
    let positions = f.positions();
    let lower_bound = omniform::Objective::new(&positions, f.wheel_radius).lower_bound();
    json!({
        "name": f.name,
        "n": f.len(),
        "wheel_radius": f.wheel_radius,
        "module_diameter": f.module_diameter,
        "origin": f.origin_point(),
        "modules": modules,
        "docks": f.docks,
        "positions": positions,
        "lower_bound": lower_bound,
        "energy_floor": omniform::objective::energy_floor(f.len(), f.wheel_radius),
    })
}

/// `optimize`: the result file's text (`result_file`, the CLI's `--out` file), its numbers, the
/// human summary, the ROS 2 parameter file and the formation's drawing data.
pub fn optimize(text: &str, source: &str, options: &str) -> Result<String, String> {
    let opts: OptimizeOptions = options::parse(options, "options")?;
    let req = opts.request(source)?;
    let formation = load(text, source)?;
    let rep = optimize_cmd::run_on(&req, &formation).map_err(err)?;
    let s = &rep.solution;
    let e = &s.evaluation;
    let out = json!({
        "result_file": rep.result.to_json_string(),
        "summary": rep.summary(),
        "headings": s.headings,
        "objective": s.objective,
        "cond": e.cond,
        "sigma_max": e.sigma_max,
        "sigma_max_squared": e.sigma_max * e.sigma_max,
        "sigma_min": e.sigma_min,
        "rank": e.rank,
        "lower_bound": s.lower_bound,
        "gap": s.gap,
        "dual_certified": s.dual_certified,
        "evaluations": s.evaluations,
        "elapsed_s": s.elapsed_s,
        "certificate": s.certificate.as_ref().map(report::certificate_json),
        "ros_params": report::ros_params_yaml(&req.ros_node, &rep.result, &s.headings),
        "formation": formation_json(&rep.result),
    });
    Ok(to_text(&out))
}

/// Every `stride`-th element of `v` and its last one.
fn thin<T: Clone>(v: &[T], stride: usize) -> Vec<T> {
    let mut out: Vec<T> = v.iter().step_by(stride.max(1)).cloned().collect();
    if let Some(last) = v.last() {
        if (v.len() - 1) % stride.max(1) != 0 {
            out.push(last.clone());
        }
    }
    out
}

/// `simulate`: `report` is the CLI's JSON report, `summary` its human line, `trace` the time
/// series thinned to at most [`MAX_TRACE_SAMPLES`] samples (columns as the CLI's CSV, plus the
/// cumulative energy `energy`, rad²/s).
pub fn simulate(text: &str, source: &str, options: &str) -> Result<String, String> {
    let opts = SimulationOptions::parse(options)?;
    let req = SimulateRequest {
        file: source.into(),
        sim: opts.sim.clone(),
        ..SimulateRequest::default()
    };
    let formation = load(text, source)?;
    let rep = simulate_cmd::run_on(&req, formation, opts.physics.as_ref()).map_err(err)?;
    let steps = rep.trace.t.len();
    let stride = steps.div_ceil(MAX_TRACE_SAMPLES).max(1);
    let mut cumulative = Vec::with_capacity(steps);
    let mut total = 0.0;
    for p in &rep.trace.power {
        cumulative.push(total);
        total += p * rep.settings.dt;
    }
    let mut trace = Map::new();
    for (name, values) in rep.columns() {
        trace.insert(name, json!(thin(&values, stride)));
    }
    trace.insert("energy".into(), json!(thin(&cumulative, stride)));
    let report = serde_json::to_value(&rep).map_err(|e| e.to_string())?;
    let out = json!({
        "report": report,
        "summary": rep.summary(),
        "steps": steps,
        "stride": stride,
        "trace": trace,
        "module_positions": rep.formation.positions(),
        "headings": rep.structure.headings(),
        "module_diameter": rep.formation.module_diameter,
    });
    Ok(to_text(&out))
}

/// `compare`: `report` is the CLI's `--json` report, `summary` its table.
pub fn compare(text: &str, source: &str, options: &str) -> Result<String, String> {
    let opts = SimulationOptions::parse(options)?;
    let req = opts.compare_request(source);
    let formation = load(text, source)?;
    let rep = compare_cmd::run_on(&req, formation, opts.physics.as_ref()).map_err(err)?;
    let report = serde_json::to_value(&rep).map_err(|e| e.to_string())?;
    Ok(to_text(
        &json!({"report": report, "summary": rep.summary(&req)}),
    ))
}

/// `export`: `text` is the file `omniform export FILE --format F` writes (MJCF or URDF), `file_name`
/// the suggested name (`NAME.xml` or `NAME.urdf`), with the model's actuator, module count and
/// total mass (kg).
pub fn export(text: &str, source: &str, options: &str) -> Result<String, String> {
    let opts = ExportOptions::parse(options)?;
    let formation = load(text, source)?;
    let rep = export_cmd::run_formation(&formation, source, &opts.request(source)).map_err(err)?;
    let extension = if rep.format == "urdf" { "urdf" } else { "xml" };
    Ok(to_text(&json!({
        "text": rep.text,
        "file_name": format!("{}.{extension}", rep.name),
        "format": rep.format,
        "actuator": rep.actuator,
        "modules": rep.modules,
        "total_mass": rep.total_mass,
    })))
}

/// Σω² per unit translation speed (rad²/s per (m/s)²) at `count` directions evenly spaced over
/// [0, 2π) (structure frame, rad), for the file's headings; with the exact maximum λ_max, the
/// mean n/(2R²) and the pure rotation's rate.
pub fn directions(text: &str, source: &str, count: usize) -> Result<String, String> {
    if !(1..=MAX_DIRECTIONS).contains(&count) {
        return Err(format!("count: {count} is not in 1..={MAX_DIRECTIONS}"));
    }
    let f = load(text, source)?;
    let structure =
        Structure::from_formation(&f).map_err(|e| format!("{source}: {}", message(&e)))?;
    let phi: Vec<f64> = (0..count)
        .map(|k| std::f64::consts::TAU * k as f64 / count as f64)
        .collect();
    let rate: Vec<f64> = phi
        .iter()
        .map(|p| {
            let (s, c) = omniform::math::sin_cos(*p);
            energy::power(&structure, [c, s, 0.0])
        })
        .collect();
    let sweep = energy::direction_sweep(&structure, count);
    let mut out = Map::new();
    out.insert("direction".into(), json!(phi));
    out.insert("rate".into(), json!(rate));
    out.extend(report::sweep_json(&sweep));
    Ok(to_text(&Value::Object(out)))
}

/// The family spec (`polyhex:n=5`, `grid:2x3`, ...) whose expansion holds the generated shape
/// named `name` (`polyhex-5-0007`, `grid-2x3`, `ring-12`, ...), or None for another name.
pub fn family_spec(name: &str) -> Option<String> {
    let (family, rest) = name.split_once('-')?;
    let size = rest.split('-').next()?;
    match family {
        "ring" | "line" | "polyhex" | "polyomino" => Some(format!("{family}:n={size}")),
        "hexdisc" => Some(format!("hexdisc:radius={size}")),
        "grid" => Some(format!("grid:{size}")),
        _ => None,
    }
}

/// Most generated shapes one [`shapes`] call rebuilds.
pub const MAX_SHAPES: usize = 2000;

/// The module centers (m) of generated shapes by their sweep names (a JSON array of names): an
/// object from each name that is a generated family's to its centers; other names are left out.
pub fn shapes(names: &str) -> Result<String, String> {
    let names: Vec<String> = serde_json::from_str(names).map_err(|e| format!("names: {e}"))?;
    if names.len() > MAX_SHAPES {
        return Err(format!(
            "names: {} names, at most {MAX_SHAPES} at once",
            names.len()
        ));
    }
    let mut specs: std::collections::BTreeMap<String, Vec<&str>> = Default::default();
    for n in &names {
        if let Some(spec) = family_spec(n) {
            specs.entry(spec).or_default().push(n);
        }
    }
    let mut out = Map::new();
    for (spec, wanted) in specs {
        let Ok(spec) = omniform::sweep::spec::Spec::parse(&spec) else {
            continue;
        };
        spec.expand(|f| {
            if wanted.contains(&f.name.as_str()) {
                let centers: Vec<[f64; 2]> = f.modules.iter().map(|m| [m.x, m.y]).collect();
                out.insert(f.name.clone(), json!(centers));
            }
        })
        .map_err(|e| message(&e))?;
    }
    Ok(to_text(&Value::Object(out)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped(name: &str) -> String {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../formations/");
        std::fs::read_to_string(format!("{dir}{name}.json")).unwrap()
    }

    fn parse(text: &str) -> Value {
        serde_json::from_str(text).unwrap()
    }

    /// The result file of a shipped formation, optimized without the energy check.
    fn quick_result(name: &str) -> String {
        let options = r#"{"energy_check": "none"}"#;
        let opt = parse(&optimize(&shipped(name), &format!("{name}.json"), options).unwrap());
        opt["result_file"].as_str().unwrap().to_string()
    }

    #[test]
    fn stems_are_file_names_without_extension() {
        assert_eq!(stem("formations/ring-12.json"), "ring-12");
        assert_eq!(stem("C:\\x\\a.b.json"), "a.b");
        assert_eq!(stem("editor"), "editor");
        assert_eq!(stem(""), "formation");
    }

    #[test]
    fn the_result_file_is_the_library_result_and_certifies_the_hexagon() {
        let text = shipped("hexagon-cage");
        let out = parse(&optimize(&text, "hexagon-cage.json", "{}").unwrap());
        let f = load(&text, "hexagon-cage.json").unwrap();
        let req = optimize_cmd::OptimizeRequest {
            threads: 1,
            ..optimize_cmd::OptimizeRequest::new("hexagon-cage.json")
        };
        let direct = optimize_cmd::run_on(&req, &f).unwrap();
        let mut ours = parse(out["result_file"].as_str().unwrap());
        let mut theirs = parse(&direct.result.to_json_string());
        for v in [&mut ours, &mut theirs] {
            v["optimization"]["elapsed_s"] = json!(0);
        }
        assert_eq!(ours, theirs);
        assert!(out["gap"].as_f64().unwrap().abs() < 1e-9, "{}", out["gap"]);
        assert!(out["ros_params"]
            .as_str()
            .unwrap()
            .contains("omniform_structure"));
    }

    #[test]
    fn bad_input_names_the_field() {
        let e = validate(r#"{"modules": [{"x": 0, "y": "a"}]}"#, "broken.json").unwrap_err();
        assert!(
            e.starts_with("broken.json") && e.contains("modules[0].y"),
            "{e}"
        );
        let e = optimize(&shipped("triangle"), "t.json", r#"{"startz": 3}"#).unwrap_err();
        assert!(e.starts_with("options: ") && e.contains("startz"), "{e}");
        let e = optimize(&shipped("triangle"), "t.json", r#"{"solver": "x"}"#).unwrap_err();
        assert!(e.contains("--solver"), "{e}");
        let e = simulate(&shipped("triangle"), "t.json", "{}").unwrap_err();
        assert!(e.contains("t.json") && e.contains("heading"), "{e}");
        let e = directions(&shipped("triangle"), "t.json", 0).unwrap_err();
        assert!(e.starts_with("count"), "{e}");
    }

    #[test]
    fn simulation_report_is_the_command_report_and_the_trace_is_thinned() {
        let result = &quick_result("triangle");
        let out = parse(
            &simulate(
                result,
                "r.json",
                r#"{"trajectory": "circle", "duration": 30}"#,
            )
            .unwrap(),
        );
        let f = load(result, "r.json").unwrap();
        let req = SimulateRequest {
            file: "r.json".into(),
            sim: simulate_cmd::SimOptions {
                trajectory: "circle".into(),
                duration: Some(30.0),
                ..Default::default()
            },
            ..SimulateRequest::default()
        };
        let direct = simulate_cmd::run_on(&req, f, None).unwrap();
        assert_eq!(out["report"], serde_json::to_value(&direct).unwrap());
        let steps = out["steps"].as_u64().unwrap() as usize;
        assert_eq!(steps, direct.trace.t.len());
        let t = out["trace"]["t"].as_array().unwrap();
        assert!(
            t.len() <= MAX_TRACE_SAMPLES + 1 && t.len() > 100,
            "{}",
            t.len()
        );
        assert_eq!(t.last().unwrap().as_f64(), direct.trace.t.last().copied());
        let e = out["trace"]["energy"].as_array().unwrap();
        assert_eq!(e.len(), t.len());
        assert!(e.last().unwrap().as_f64().unwrap() > 0.0);
    }

    #[test]
    fn directions_average_to_the_floor() {
        let result = &quick_result("rectangle-2x3");
        let out = parse(&directions(result, "r.json", 360).unwrap());
        let rate: Vec<f64> = out["rate"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(rate.len(), 360);
        let mean = rate.iter().sum::<f64>() / 360.0;
        let floor = omniform::objective::energy_floor(6, 0.028);
        assert!((mean - floor).abs() < 1e-6 * floor, "{mean} vs {floor}");
        let max = rate.iter().cloned().fold(f64::MIN, f64::max);
        assert!(max <= out["worst_case_translation_energy"].as_f64().unwrap() * (1.0 + 1e-12));
    }

    #[test]
    fn generated_shapes_are_rebuilt_from_their_sweep_names() {
        assert_eq!(
            family_spec("polyhex-5-0007").as_deref(),
            Some("polyhex:n=5")
        );
        assert_eq!(family_spec("grid-2x3").as_deref(), Some("grid:2x3"));
        assert_eq!(family_spec("hexagon-cage"), None);
        let out = parse(&shapes(r#"["polyomino-4-0002", "grid-2x3", "ring-5", "mine"]"#).unwrap());
        let want = omniform::sweep::spec::Spec::parse("polyomino:n=4")
            .unwrap()
            .formations()
            .unwrap();
        let f = want.iter().find(|f| f.name == "polyomino-4-0002").unwrap();
        assert_eq!(out["polyomino-4-0002"].as_array().unwrap().len(), f.len());
        assert_eq!(out["polyomino-4-0002"][0][0].as_f64(), Some(f.modules[0].x));
        assert_eq!(out["grid-2x3"].as_array().unwrap().len(), 6);
        assert_eq!(out["ring-5"].as_array().unwrap().len(), 5);
        assert!(out.get("mine").is_none());
        assert!(shapes("{").unwrap_err().starts_with("names"));
    }

    #[test]
    fn exports_are_the_cli_files_of_the_result() {
        let result = &quick_result("rectangle-2x3");
        let path = std::env::temp_dir().join(format!(
            "omniform-web-export-{}.result.json",
            std::process::id()
        ));
        std::fs::write(&path, result).unwrap();
        for (format, ext, root) in [("mjcf", "xml", "<mujoco"), ("urdf", "urdf", "<robot")] {
            let out =
                parse(&export(result, "r.json", &format!(r#"{{"format": "{format}"}}"#)).unwrap());
            let cli = export_cmd::run(&export_cmd::ExportRequest {
                file: path.clone(),
                format: Some(format.into()),
                ..Default::default()
            })
            .unwrap();
            let text = out["text"].as_str().unwrap();
            assert_eq!(text, cli.text, "{format}");
            assert!(text.contains(root), "{format}");
            assert_eq!(out["file_name"], format!("rectangle-2x3.{ext}"));
            assert_eq!(out["modules"], 6);
            assert_eq!(out["actuator"], "velocity");
        }
        std::fs::remove_file(&path).unwrap();
        // The page's μ reaches the floor's friction; the default μ is the default file.
        let default = parse(&export(result, "r.json", r#"{"format": "mjcf"}"#).unwrap());
        let mu = |m: f64| {
            let o = format!(r#"{{"format": "mjcf", "physics": {{"wheel_friction": {m}}}}}"#);
            parse(&export(result, "r.json", &o).unwrap())["text"].clone()
        };
        let d = omniform::physics::PhysicsSettings::default().wheel_friction;
        assert_eq!(mu(d), default["text"]);
        let slippery = mu(0.25);
        assert!(slippery.as_str().unwrap().contains(r#"friction="0.25 "#));
        assert_ne!(slippery, default["text"]);
    }

    #[test]
    fn export_errors_name_the_field() {
        let e = export(&shipped("triangle"), "t.json", r#"{"format": "mjcf"}"#).unwrap_err();
        assert!(e.contains("t.json") && e.contains("heading"), "{e}");
        let result = &quick_result("triangle");
        // Each bad options object and what its message must name.
        for (options, names) in [
            (r#"{"format": "sdf"}"#, ["--format", "sdf"]),
            ("{}", ["options", "format"]),
            (
                r#"{"format": "urdf", "actuater": "motor"}"#,
                ["options", "actuater"],
            ),
            (
                r#"{"format": "urdf", "actuator": "servo"}"#,
                ["--actuator", "servo"],
            ),
            (
                r#"{"format": "mjcf", "physics": {"wheel_friction": -1}}"#,
                ["options.physics", "wheel_friction"],
            ),
        ] {
            let e = export(result, "t.json", options).unwrap_err();
            assert!(names.iter().all(|n| e.contains(n)), "{options}: {e}");
        }
    }

    #[test]
    fn compare_runs_with_physics_options() {
        let text = shipped("triangle");
        let out = parse(
            &compare(
                &text,
                "triangle.json",
                r#"{"trajectory": "line:speed=0.02", "duration": 2, "no_alternatives": true}"#,
            )
            .unwrap(),
        );
        let rows = out["report"]["configurations"].as_array().unwrap();
        assert!(
            rows.iter().any(|r| r["configuration"] == "optimized"),
            "{rows:?}"
        );
        assert!(out["summary"].as_str().unwrap().contains("optimized"));
        let e = compare(
            &text,
            "triangle.json",
            r#"{"model": "dynamic", "physics": {"wheel_friction": -1}}"#,
        )
        .unwrap_err();
        assert!(e.contains("wheel_friction"), "{e}");
    }
}
