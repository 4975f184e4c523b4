//! `omniform simulate`, `compare` and the energy check of `optimize`, running the real binary.

use std::process::{Command, Output};

use serde_json::Value;

mod common;
use common::{formation_arg as formation, Scratch, SHIPPED};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_omniform"))
        .args(args)
        .output()
        .unwrap()
}

fn describe(o: &Output) -> String {
    format!(
        "exit {:?}\n--- stdout ---\n{}\n--- stderr ---\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn ok_json(o: &Output) -> Value {
    assert_eq!(o.status.code(), Some(0), "{}", describe(o));
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("not JSON: {e}\n{}", describe(o)))
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number in {v}"))
}

/// Optimizes a shipped formation into `dir/NAME.result.json` and returns the path.
fn optimized(dir: &Scratch, name: &str, extra: &[&str]) -> String {
    let out = dir.arg(&format!("{name}.result.json"));
    let f = formation(name);
    let mut args: Vec<&str> = vec!["optimize", &f, "--out", &out];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert_eq!(o.status.code(), Some(0), "{}", describe(&o));
    out
}

#[test]
fn simulate_report_matches_its_csv_and_the_bound_holds_row_by_row() {
    let d = Scratch::new("csv");
    let result = optimized(&d, "rectangle-2x3.json", &["--energy-check", "none"]);
    let csv = d.arg("run.csv");
    let png = d.arg("run.png");
    let o = run(&[
        "simulate",
        &result,
        "--trajectory",
        "figure8",
        "--noise",
        "0.001",
        "--seed",
        "5",
        "--offset",
        "0.02,-0.01,0.1",
        "--csv",
        &csv,
        "--plot",
        &png,
    ]);
    let rep = ok_json(&o);
    for key in [
        "energy",
        "bound_min_slack",
        "max_wheel_speed",
        "saturated_fraction",
        "cond",
        "sigma_max_squared",
        "worst_case_translation_energy",
        "worst_case_rotation_energy",
    ] {
        assert!(rep[key].is_number(), "{key} missing: {rep}");
    }
    for key in ["rms_error", "max_error", "final_error"] {
        for c in ["x", "y", "heading"] {
            assert!(rep[key][c].is_number(), "{key}.{c} missing");
        }
    }
    assert_eq!(rep["bound_holds"], Value::Bool(true));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("holds at every step"), "{stderr}");
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");

    // Recompute the energy and the bound from the CSV alone.
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let wheels: Vec<usize> = (0..6).map(|i| col(&format!("w{i}"))).collect();
    for name in [
        "t", "x_ref", "y_ref", "psi_ref", "x", "y", "psi", "vx", "vy", "wz",
    ] {
        col(name);
    }
    let s2 = num(&rep, "sigma_max_squared");
    let dt = num(&rep["settings"], "dt");
    let (mut energy, mut steps, mut min_slack) = (0.0, 0, f64::INFINITY);
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        let p: f64 = wheels.iter().map(|&i| v[i] * v[i]).sum();
        let tw = [v[col("vx")], v[col("vy")], v[col("wz")]];
        let bound = s2 * (tw[0] * tw[0] + tw[1] * tw[1] + tw[2] * tw[2]);
        assert!(
            p <= bound * (1.0 + 1e-9) + 1e-300,
            "step {steps}: Σω² {p} > {bound}"
        );
        min_slack = f64::min(min_slack, bound - p);
        energy += p * dt;
        steps += 1;
    }
    assert_eq!(steps as f64, num(&rep, "steps"));
    let e = num(&rep, "energy");
    assert!((energy - e).abs() <= 1e-9 * e, "{energy} vs {e}");
    assert!((min_slack - num(&rep, "bound_min_slack")).abs() <= 1e-9 * s2 * 1e-4);
}

#[test]
fn simulate_rejects_bad_input_with_exit_2() {
    let d = Scratch::new("bad");
    let result = optimized(&d, "triangle.json", &["--energy-check", "none"]);
    let parallel = d.path("parallel.json");
    std::fs::write(
        &parallel,
        r#"{"modules": [{"x": 0, "y": 0, "heading": 0}, {"x": 0.1, "y": 0, "heading": 0},
            {"x": 0.05, "y": 0.0866, "heading": 0}]}"#,
    )
    .unwrap();
    let bare = formation("triangle.json");
    let par = parallel.display().to_string();
    let out = d.arg("never.json");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![&result, "--trajectory", "zigzag"],
            "unknown trajectory",
        ),
        (vec![&result, "--trajectory", "circle:radius=-1"], "radius"),
        (vec![&result, "--trajectory", "circle:radius=nan"], "radius"),
        (
            vec![&result, "--trajectory", "line", "--duration", "0"],
            "duration",
        ),
        (vec![&result, "--trajectory", "line", "--dt=-0.01"], "dt"),
        (vec![&result, "--trajectory", "line", "--dt", "NaN"], "dt"),
        (
            vec![&result, "--trajectory", "line", "--offset", "1,2"],
            "offset",
        ),
        (vec![&bare, "--trajectory", "line"], "no wheel headings"),
        (
            vec![&par, "--trajectory", "line"],
            "cannot follow a 3-DoF path",
        ),
        (
            vec![&result, "--trajectory", "waypoints:/no/such.csv"],
            "such.csv",
        ),
    ];
    for (args, needle) in cases {
        let mut full = vec!["simulate"];
        full.extend(args.iter().copied());
        full.extend(["--out", &out]);
        let o = run(&full);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{full:?}\n{}", describe(&o));
        assert!(
            stderr.contains(needle),
            "{full:?}: wanted {needle:?}\n{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(o.stdout.is_empty());
    }
    assert!(!d.path("never.json").exists(), "{:?}", d.entries());
}

#[test]
fn waypoints_files_drive_the_simulation() {
    let d = Scratch::new("wp");
    let result = optimized(&d, "hexagon-cage.json", &["--energy-check", "none"]);
    let wp = d.path("path.csv");
    std::fs::write(
        &wp,
        "t,x,y,psi\n0,0,0,0\n10,0.2,0.1,0.3\n20,0.3,-0.1,-0.2\n30,0.1,0,0\n",
    )
    .unwrap();
    let spec = format!("waypoints:{}", wp.display());
    let rep = ok_json(&run(&["simulate", &result, "--trajectory", &spec]));
    assert_eq!(num(&rep, "duration"), 30.0);
    assert!(num(&rep["max_error"], "x") < 2e-3, "{rep}");
}

#[test]
fn no_configuration_beats_the_optimized_worst_case_translation_energy() {
    for name in SHIPPED {
        let o = run(&[
            "compare",
            &formation(name),
            "--trajectory",
            "figure8",
            "--duration",
            "20",
            "--json",
        ]);
        let rep = ok_json(&o);
        let configs = rep["configurations"].as_array().unwrap();
        let opt = configs
            .iter()
            .find(|c| c["configuration"] == "optimized")
            .unwrap();
        let worst = num(opt, "worst_case_translation_energy");
        // No heading vector goes below the floor n/(2R²); the optimum sits on it or (kink optima,
        // e.g. the L pentomino) just above it.
        let n = rep["n"].as_f64().unwrap();
        let floor = n / (2.0 * 0.028 * 0.028);
        assert!(
            worst >= floor * (1.0 - 1e-12) && worst <= floor * (1.0 + 1e-3),
            "{name}: {worst} vs floor {floor}"
        );
        assert!(
            configs.len() + rep["skipped"].as_array().unwrap().len() == 5,
            "{name}"
        );
        for c in configs {
            assert!(
                num(c, "worst_case_translation_energy") >= worst * (1.0 - 1e-6),
                "{name}: {} beats the optimum: {c}",
                c["configuration"]
            );
            assert_eq!(c["bound_holds"], Value::Bool(true));
            // Mean over directions is n/(2R²) for every heading vector.
            assert!((num(c, "mean_translation_energy") - floor).abs() <= 1e-9 * floor);
        }
        // Rows are sorted by energy, and the verdict names the first.
        let energies: Vec<f64> = configs.iter().map(|c| num(c, "energy")).collect();
        assert!(
            energies.windows(2).all(|w| w[0] <= w[1]),
            "{name}: {energies:?}"
        );
        assert!(rep["verdict"]
            .as_str()
            .unwrap()
            .contains("least energy on figure8"));
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(
            stderr.contains("configuration") && stderr.contains("optimized"),
            "{stderr}"
        );
    }
}

#[test]
fn a_direction_specialised_configuration_can_win_a_straight_line_and_the_table_says_so() {
    // On a line along y, wheels at 0 roll freely sideways: "parallel+rotated" drives only the
    // rotated third of its wheels, and uses less energy than the isotropic optimum.
    let o = run(&[
        "compare",
        &formation("rectangle-2x3.json"),
        "--trajectory",
        "line:direction=1.5707963267948966",
        "--duration",
        "20",
        "--json",
    ]);
    let rep = ok_json(&o);
    assert_eq!(rep["least_energy"], "parallel+rotated", "{rep}");
    let cheaper = rep["cheaper_than_optimized_on_task"].as_array().unwrap();
    assert!(cheaper.iter().any(|c| c == "parallel+rotated"));
    assert!(rep["verdict"].as_str().unwrap().contains("not every path"));
    // Table mode prints the table on stdout.
    let t = run(&[
        "compare",
        &formation("rectangle-2x3.json"),
        "--trajectory",
        "line",
        "--duration",
        "5",
    ]);
    assert_eq!(t.status.code(), Some(0), "{}", describe(&t));
    let table = String::from_utf8_lossy(&t.stdout);
    assert!(
        table.contains("worst_tr") && table.contains("tangential"),
        "{table}"
    );
}

#[test]
fn compare_takes_heading_files_and_skips_rank_deficient_ones() {
    let d = Scratch::new("cmp");
    let radial = d.path("radial.json");
    // Radial wheels on a ring cannot rotate the structure.
    let modules: Vec<String> = (0..6)
        .map(|k| {
            let a = k as f64 * std::f64::consts::PI / 3.0;
            format!(
                r#"{{"x": {}, "y": {}, "heading": {a}}}"#,
                0.1 * a.cos(),
                0.1 * a.sin()
            )
        })
        .collect();
    std::fs::write(
        &radial,
        format!(r#"{{"modules": [{}]}}"#, modules.join(",")),
    )
    .unwrap();
    let plot = d.arg("cmp.svg");
    let rep = ok_json(&run(&[
        "compare",
        &formation("hexagon-cage.json"),
        "--trajectory",
        "circle",
        "--duration",
        "10",
        "--headings",
        &radial.display().to_string(),
        "--no-alternatives",
        "--json",
        "--plot",
        &plot,
    ]));
    assert_eq!(rep["configurations"].as_array().unwrap().len(), 1);
    let skipped = rep["skipped"].as_array().unwrap();
    assert_eq!(skipped[0]["configuration"], "radial");
    assert!(skipped[0]["reason"].as_str().unwrap().contains("rank 2"));
    // One configuration left: its task energy is in the legend, not in a panel of one curve.
    let svg = std::fs::read_to_string(&plot).unwrap();
    assert!(svg.contains("task E =") && !svg.contains("cumulative energy"));
}

#[test]
fn optimize_records_an_energy_check_that_matches_simulate() {
    let d = Scratch::new("ec");
    for name in SHIPPED {
        let result = optimized(&d, name, &[]);
        let r: Value = serde_json::from_str(&std::fs::read_to_string(&result).unwrap()).unwrap();
        let ec = &r["energy_check"];
        assert_eq!(ec["bound_holds"], Value::Bool(true), "{name}: {ec}");
        assert_eq!(ec["mode"], "quick");
        for key in [
            "energy",
            "bound_min_slack",
            "worst_case_translation_energy",
            "worst_case_rotation_energy",
        ] {
            assert!(ec[key].is_number(), "{name}: {key}");
            assert!(ec["baseline"][key].is_number(), "{name}: baseline {key}");
        }
        // Replay the recorded reference and settings through `simulate`.
        let s = &ec["settings"];
        let o = run(&[
            "simulate",
            &result,
            "--trajectory",
            ec["trajectory"].as_str().unwrap(),
            "--duration",
            &s["duration"].to_string(),
            "--dt",
            &s["dt"].to_string(),
            "--delay",
            &s["delay"].to_string(),
            "--no-saturation",
        ]);
        let sim = ok_json(&o);
        for key in [
            "energy",
            "bound_min_slack",
            "worst_case_translation_energy",
            "worst_case_rotation_energy",
        ] {
            assert_eq!(sim[key], ec[key], "{name}: {key}");
        }
        assert_eq!(sim["rms_error"], ec["rms_error"], "{name}");
        // check reports the recorded bound.
        let c = run(&["check", &result]);
        assert_eq!(c.status.code(), Some(0), "{}", describe(&c));
    }
}

#[test]
fn energy_check_none_leaves_the_result_as_before_and_full_adds_delay_and_saturation() {
    let d = Scratch::new("none");
    let none = optimized(&d, "rectangle-2x3.json", &["--energy-check", "none"]);
    let a: Value = serde_json::from_str(&std::fs::read_to_string(&none).unwrap()).unwrap();
    assert!(a.get("energy_check").is_none(), "{a}");
    let o = run(&[
        "optimize",
        &formation("rectangle-2x3.json"),
        "--energy-check",
        "full",
        "--plot",
        &d.arg("r.png"),
    ]);
    let mut b = ok_json(&o);
    let ec = b.as_object_mut().unwrap().remove("energy_check").unwrap();
    assert_eq!(ec["mode"], "full");
    assert_eq!(ec["settings"]["saturation"], Value::Bool(true));
    assert_eq!(num(&ec["settings"], "delay"), 0.02);
    assert!(d.path("r-energy.png").exists() && d.path("r.png").exists());
    // Apart from timings, the rest is what --energy-check none wrote.
    let strip = |mut v: Value| {
        let o = v["optimization"].as_object_mut().unwrap();
        o.remove("elapsed_s");
        v
    };
    assert_eq!(strip(a), strip(b));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("energy check (full"), "{stderr}");
}

#[test]
fn check_fails_a_file_whose_recorded_energy_check_failed() {
    let d = Scratch::new("fail");
    let result = optimized(&d, "triangle.json", &[]);
    let text = std::fs::read_to_string(&result).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["energy_check"]["bound_holds"] = Value::Bool(false);
    let bad = d.path("bad.json");
    std::fs::write(&bad, v.to_string()).unwrap();
    let o = run(&["check", &bad.display().to_string()]);
    assert_eq!(o.status.code(), Some(1), "{}", describe(&o));
    let all = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(all.contains("energy check"), "{all}");
}

#[test]
fn a_kink_optimum_can_lose_the_worst_case_and_compare_says_why() {
    // The L pentomino's optimum sits just above the floor n/(2R²) (a kink optimum). Headings
    // θ_i = iπ/5 make the translational block isotropic: a lower worst case, a worse cond.
    let d = Scratch::new("kink");
    let iso = d.path("iso5.json");
    let modules: Vec<String> = (0..5)
        .map(|i| {
            format!(
                r#"{{"x": {}, "y": 0.0, "heading": {}}}"#,
                0.1 * i as f64,
                i as f64 * std::f64::consts::PI / 5.0
            )
        })
        .collect();
    std::fs::write(&iso, format!(r#"{{"modules": [{}]}}"#, modules.join(","))).unwrap();
    let o = run(&[
        "compare",
        &formation("l-pentomino-faces.json"),
        "--trajectory",
        "line",
        "--duration",
        "5",
        "--headings",
        &iso.display().to_string(),
        "--no-alternatives",
        "--json",
    ]);
    let rep = ok_json(&o);
    assert_eq!(
        rep["optimized_on_energy_floor"],
        Value::Bool(false),
        "{rep}"
    );
    assert_eq!(rep["beats_optimized_worst_case_translation"][0], "iso5");
    assert!(rep["verdict"].as_str().unwrap().contains("kink optimum"));
    let configs = rep["configurations"].as_array().unwrap();
    let get = |name: &str| configs.iter().find(|c| c["configuration"] == name).unwrap();
    // What the optimum buys instead: a better cond and the lower objective.
    assert!(num(get("optimized"), "cond") < num(get("iso5"), "cond"));
    let f = |c: &Value| num(c, "cond") + num(c, "sigma_max_squared");
    assert!(f(get("optimized")) < f(get("iso5")));
}

#[test]
fn offsets_may_start_negative() {
    let d = Scratch::new("neg");
    let result = optimized(&d, "triangle.json", &["--energy-check", "none"]);
    let rep = ok_json(&run(&[
        "simulate",
        &result,
        "--trajectory",
        "line",
        "--duration",
        "2",
        "--offset",
        "-0.02,0.01,-0.1",
    ]));
    assert_eq!(num(&rep["settings"]["initial_offset"], "x"), -0.02);
    // The structure starts 20 mm behind; the reference runs on at 0.04 m/s during the 20 ms delay.
    let ex = num(&rep["max_error"], "x");
    assert!((0.02..0.02 + 0.04 * 0.03).contains(&ex), "{rep}");
}
