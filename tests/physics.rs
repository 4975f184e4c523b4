//! The dynamic model's fidelity through the binary: traction whose small-slip stiffness does not
//! depend on μ, formations scaled up behaving like the originals, and the energy ledger by
//! destination closing in the JSON and the CSV.

use serde_json::Value;

mod common;
use common::{formation_arg as formation, Scratch};

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
}

/// RMS position error of a simulate report, m.
fn rms_xy(v: &Value) -> f64 {
    num(&v["rms_error"], "x").hypot(num(&v["rms_error"], "y"))
}

/// `formation` (a shipped file name) optimized into `dir/NAME.result.json`.
fn optimized(dir: &Scratch, name: &str) -> String {
    let out = dir.arg(&format!("{name}.result.json"));
    dir.run(&[
        "optimize",
        &formation(&format!("{name}.json")),
        "--out",
        &out,
    ])
    .expect_code(0, "optimize");
    out
}

/// `CMD FILE --trajectory figure8 --model dynamic EXTRA...` as JSON.
fn on_figure8(dir: &Scratch, cmd: &str, file: &str, extra: &[&str]) -> Value {
    let mut args = vec![cmd, file, "--trajectory", "figure8", "--model", "dynamic"];
    args.extend_from_slice(extra);
    dir.run(&args).expect_code(0, cmd).json(cmd)
}

/// `simulate FILE --trajectory figure8 --model dynamic EXTRA...` as JSON.
fn dynamic_figure8(dir: &Scratch, file: &str, extra: &[&str]) -> Value {
    on_figure8(dir, "simulate", file, extra)
}

#[test]
fn low_friction_changes_tracking_only_where_wheels_slide() {
    // The former law F = μN·s/5 mm/s made a gripping wheel creep 16× more at μ = 0.05 and the
    // RMS error grow from 0.44 mm to 1.31 mm with 0.26 % of the wheel-steps sliding.
    let dir = Scratch::new("phys-mu");
    let rect = optimized(&dir, "rectangle-2x3");
    let high = dir.write("high.json", r#"{"wheel_friction": 0.8}"#);
    let low = dir.write("low.json", r#"{"wheel_friction": 0.05}"#);
    let a = dynamic_figure8(&dir, &rect, &["--physics", &high]);
    let b = dynamic_figure8(&dir, &rect, &["--physics", &low]);
    assert_eq!(num(&a, "slip_fraction"), 0.0);
    let sliding = num(&b, "slip_fraction");
    assert!(sliding > 0.0 && sliding < 0.01, "{sliding}");
    let (ra, rb) = (rms_xy(&a), rms_xy(&b));
    assert!(
        rb > ra && rb - ra < 0.25e-3,
        "RMS {rb} m at μ = 0.05 vs {ra} m at μ = 0.8"
    );
    let (ea, eb) = (num(&a, "energy"), num(&b, "energy"));
    assert!((eb / ea - 1.0).abs() < 0.01, "Σω² {eb} vs {ea}");
}

/// A copy of the result file `file` with positions (and origin) × 2, module diameter × 2 and
/// wheel radius 0.05 m, written as `dir/NAME.x2.json`.
fn scaled(dir: &Scratch, file: &str, name: &str) -> String {
    let mut f: Value = serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
    let o = f.as_object_mut().unwrap();
    o.remove("optimization");
    o.remove("energy_check");
    let d = o
        .get("module_diameter")
        .and_then(Value::as_f64)
        .unwrap_or(0.1);
    o.insert("module_diameter".into(), (2.0 * d).into());
    o.insert("wheel_radius".into(), 0.05.into());
    if let Some(origin) = o.get_mut("origin") {
        for v in origin.as_array_mut().unwrap() {
            *v = (2.0 * v.as_f64().unwrap()).into();
        }
    }
    for m in o["modules"].as_array_mut().unwrap() {
        for k in ["x", "y"] {
            if let Some(v) = m.get(k).and_then(Value::as_f64) {
                m[k] = (2.0 * v).into();
            }
        }
    }
    dir.write(&format!("{name}.x2.json"), &f.to_string())
}

#[test]
fn shipped_formations_scaled_up_behave_like_the_originals() {
    let dir = Scratch::new("phys-scaled");
    let names: Vec<String> = std::fs::read_dir(common::crate_path("formations"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter_map(|n| n.strip_suffix(".json").map(str::to_string))
        .collect();
    assert!(names.len() >= 9, "{names:?}");
    for name in names {
        let original = optimized(&dir, &name);
        let big = scaled(&dir, &original, &name);
        let a = dynamic_figure8(&dir, &original, &[]);
        let b = dynamic_figure8(&dir, &big, &[]);
        let (fa, fb) = (num(&a, "dock_failures"), num(&b, "dock_failures"));
        assert!(
            fa > 0.0 || fb == 0.0,
            "{name}: {fb} dock failures, none at d = 0.1 m"
        );
        assert_eq!(
            b["settings"]["physics"]["module_diameter"],
            2.0 * num(&a["settings"]["physics"], "module_diameter"),
            "{name}"
        );
        let (ra, rb) = (rms_xy(&a), rms_xy(&b));
        assert!((rb / ra - 1.0).abs() < 0.1, "{name}: RMS {rb} vs {ra}");
        let (sa, sb) = (num(&a, "slip_fraction"), num(&b, "slip_fraction"));
        assert!((sa - sb).abs() < 0.01, "{name}: slip {sb} vs {sa}");
    }
}

/// Column `name` of a CSV, summed.
fn column_sum(csv: &str, name: &str) -> f64 {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse::<f64>().unwrap())
        .sum()
}

#[test]
fn the_energy_ledger_closes_in_the_json_and_the_csv_adds_up_to_it() {
    let dir = Scratch::new("phys-ledger");
    let rect = optimized(&dir, "rectangle-2x3");
    let csv = dir.arg("run.csv");
    let v = dynamic_figure8(&dir, &rect, &["--csv", &csv]);
    let electrical = num(&v, "electrical_energy_j");
    let parts = [
        "copper_loss_j",
        "drivetrain_loss_j",
        "rim_work_j",
        "stored_energy_change_j",
        "numerical_loss_j",
    ]
    .iter()
    .map(|k| num(&v, k))
    .sum::<f64>();
    assert!(
        (electrical - parts).abs() < 1e-9 * electrical,
        "{electrical} J drawn, {parts} J accounted"
    );
    let rim = num(&v, "rim_work_j");
    let split = ["slip_loss_j", "rolling_loss_j", "structure_work_j"]
        .iter()
        .map(|k| num(&v, k))
        .sum::<f64>();
    assert!((rim - split).abs() < 1e-12 * electrical, "{rim} vs {split}");
    assert!(num(&v, "slip_loss_j") > 0.0 && num(&v, "rolling_loss_j") > 0.0);
    assert!(
        rim > 0.0 && rim < 0.05 * electrical,
        "{rim} of {electrical}"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    for key in [
        "electrical_energy_j",
        "copper_loss_j",
        "drivetrain_loss_j",
        "rim_work_j",
        "slip_loss_j",
        "rolling_loss_j",
    ] {
        let (total, steps) = (num(&v, key), column_sum(&text, key));
        assert!(
            (total - steps).abs() < 1e-9 * electrical,
            "{key}: {total} vs {steps}"
        );
    }
    // compare --json carries the same keys for every configuration.
    let c = on_figure8(&dir, "compare", &rect, &["--duration", "10", "--json"]);
    for row in c["configurations"].as_array().unwrap() {
        for key in [
            "drivetrain_loss_j",
            "rim_work_j",
            "slip_loss_j",
            "rolling_loss_j",
        ] {
            assert!(num(row, key) > 0.0, "{key} in {row}");
        }
    }
}
