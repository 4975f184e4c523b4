//! The dynamic plant through the binary: `--model dynamic`, `--physics FILE` and
//! `optimize --energy-check dynamic`.

use serde_json::Value;

mod common;
use common::{formation_arg as formation, Run, Scratch};

/// Physics that make the dynamic plant follow its setpoints: grippy tyres, a fast, stiff speed
/// loop with voltage to spare, magnets that never let go and no load transfer (the stiff loop's
/// start accelerates hard enough to unload wheels until they slide).
const STIFF: &str = r#"{
  "wheel_friction": 20.0, "traction_stiffness": 20000.0, "supply_voltage": 100.0,
  "speed_kp": 20.0, "speed_ki": 2000.0,
  "dock_tensile_limit": 1000.0, "dock_shear_torque_limit": 1000.0, "com_height": 0.0
}"#;

/// The 2×3 rectangle optimized into `dir/rect.json`.
fn rectangle(dir: &Scratch) -> String {
    let out = dir.arg("rect.json");
    dir.run(&["optimize", &formation("rectangle-2x3.json"), "--out", &out])
        .expect_code(0, "optimize");
    out
}

fn simulate(dir: &Scratch, file: &str, extra: &[&str]) -> Value {
    let mut args = vec!["simulate", file, "--trajectory", "figure8"];
    args.extend_from_slice(extra);
    dir.run(&args).expect_code(0, "simulate").json("simulate")
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
}

/// The columns x, y, psi of each row of a trace CSV.
fn poses(csv: &str) -> Vec<[f64; 3]> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (x, y, psi) = (col("x"), col("y"), col("psi"));
    lines
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            [f[x], f[y], f[psi]]
        })
        .collect()
}

#[test]
fn zero_slip_limit_matches_the_kinematic_run_at_every_step() {
    let dir = Scratch::new("zero-slip");
    let rect = rectangle(&dir);
    let physics = dir.write("stiff.json", STIFF);
    let (kc, dc) = (dir.arg("k.csv"), dir.arg("d.csv"));
    let k = simulate(&dir, &rect, &["--csv", &kc]);
    let d = simulate(
        &dir,
        &rect,
        &["--model", "dynamic", "--physics", &physics, "--csv", &dc],
    );
    assert!(k.get("electrical_energy_j").is_none() && num(&d, "slip_fraction") == 0.0);
    let kt = std::fs::read_to_string(&kc).unwrap();
    let dt = std::fs::read_to_string(&dc).unwrap();
    assert!(!kt.lines().next().unwrap().contains(",i0"));
    assert!(dt.lines().next().unwrap().ends_with(concat!(
        ",i0,i1,i2,i3,i4,i5,slip0,slip1,slip2,slip3,slip4,slip5,electrical_energy_j,",
        "copper_loss_j,drivetrain_loss_j,rim_work_j,slip_loss_j,rolling_loss_j"
    )));
    let (kp, dp) = (poses(&kt), poses(&dt));
    assert_eq!((kp.len(), dp.len()), (6000, 6000));
    let (mut worst_xy, mut worst_psi) = (0.0f64, 0.0f64);
    for (a, b) in kp.iter().zip(&dp) {
        worst_xy = worst_xy.max((a[0] - b[0]).hypot(a[1] - b[1]));
        worst_psi = worst_psi.max((a[2] - b[2]).abs());
    }
    assert!(
        worst_xy < 1e-3 && worst_psi < 0.5f64.to_radians(),
        "{worst_xy} m, {worst_psi} rad"
    );
    // The default physics is not in that limit: the motors lag, so the runs differ measurably.
    let plain = dir.arg("p.csv");
    simulate(&dir, &rect, &["--model", "dynamic", "--csv", &plain]);
    let pp = poses(&std::fs::read_to_string(&plain).unwrap());
    let diff = kp
        .iter()
        .zip(&pp)
        .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
        .fold(0.0, f64::max);
    assert!(diff > 2.0 * worst_xy, "{diff} vs {worst_xy}");
}

#[test]
fn lower_friction_slips_more_and_tracks_worse_monotonically() {
    let dir = Scratch::new("slip");
    let rect = rectangle(&dir);
    let mut last: Option<(f64, f64)> = None;
    for mu in [0.8, 0.05, 0.03, 0.02] {
        let p = dir.write(
            &format!("mu{mu}.json"),
            &format!(r#"{{"wheel_friction": {mu}}}"#),
        );
        let d = simulate(&dir, &rect, &["--model", "dynamic", "--physics", &p]);
        let slip = num(&d, "slip_fraction");
        let rms = d["rms_error"]["x"]
            .as_f64()
            .unwrap()
            .hypot(d["rms_error"]["y"].as_f64().unwrap());
        if let Some((s0, r0)) = last {
            assert!(
                slip > s0 && rms > r0,
                "μ = {mu}: slip {slip} vs {s0}, rms {rms} vs {r0}"
            );
        } else {
            assert_eq!(slip, 0.0);
        }
        assert_eq!(
            d["settings"]["physics"]["wheel_friction"],
            serde_json::json!(mu)
        );
        last = Some((slip, rms));
    }
}

fn with_threads(dir: &Scratch, threads: &str, args: &[&str]) -> Run {
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_omniform"))
        .args(args)
        .current_dir(&dir.0)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .unwrap();
    Run {
        code: run.status.code(),
        stdout: String::from_utf8_lossy(&run.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&run.stderr).into_owned(),
        raw_stdout: run.stdout,
    }
}

#[test]
fn the_same_seed_gives_the_same_json_on_one_or_two_threads() {
    let dir = Scratch::new("determinism");
    let rect = rectangle(&dir);
    let sim = [
        "simulate",
        &rect,
        "--trajectory",
        "figure8",
        "--model",
        "dynamic",
        "--noise",
        "0.001",
        "--seed",
        "4",
    ];
    let cmp = [
        "compare",
        &rect,
        "--trajectory",
        "figure8",
        "--model",
        "dynamic",
        "--json",
        "--duration",
        "20",
    ];
    for args in [&sim[..], &cmp[..]] {
        let one = with_threads(&dir, "1", args);
        let two = with_threads(&dir, "2", args);
        one.expect_code(0, "one thread");
        assert!(
            !one.stdout.is_empty() && one.raw_stdout == two.raw_stdout,
            "{args:?}"
        );
    }
    let f = formation("rectangle-2x3.json");
    // The energy check under --threads 1 and 2; `elapsed_s` is the only field allowed to differ.
    let opt = |t: &str| {
        let o = with_threads(
            &dir,
            t,
            &["optimize", &f, "--energy-check", "dynamic", "--threads", t],
        );
        o.expect_code(0, "optimize");
        let kept: Vec<&str> = o
            .stdout
            .lines()
            .filter(|l| !l.trim_start().starts_with("\"elapsed_s\""))
            .collect();
        kept.join("\n")
    };
    let single = opt("1");
    assert!(single.contains("electrical_energy_j"));
    assert_eq!(single, opt("2"));
    // A different noise seed changes the run.
    let mut reseeded = sim.to_vec();
    reseeded[8] = "5";
    assert_ne!(
        with_threads(&dir, "1", &reseeded).raw_stdout,
        with_threads(&dir, "1", &sim).raw_stdout
    );
}

/// Runs `cmd FILE --trajectory TRAJECTORY --model dynamic EXTRA...` in `dir`.
fn dynamic(dir: &Scratch, cmd: &str, file: &str, trajectory: &str, extra: &[&str]) -> Run {
    let mut args = vec![cmd, file, "--trajectory", trajectory, "--model", "dynamic"];
    args.extend_from_slice(extra);
    dir.run(&args)
}

/// Exit 2 with every one of `words` in the error.
fn refused(r: &Run, what: &str, words: &[&str]) {
    r.expect_code(2, what);
    for w in words {
        assert!(r.stderr.contains(w), "{what}: no {w:?}\n{}", r.describe());
    }
}

#[test]
fn a_physics_file_with_an_unknown_field_is_bad_input_naming_file_and_field() {
    let dir = Scratch::new("physics-file");
    let rect = rectangle(&dir);
    let bad = dir.write("bad.json", r#"{"wheel_frition": 0.5}"#);
    for cmd in ["simulate", "compare"] {
        let r = dynamic(&dir, cmd, &rect, "figure8", &["--physics", &bad]);
        refused(&r, cmd, &["bad.json", "wheel_frition"]);
    }
    let range = dir.write("range.json", r#"{"gear_ratio": -1}"#);
    let r = dynamic(&dir, "simulate", &rect, "line", &["--physics", &range]);
    refused(&r, "out of range", &["range.json", "gear_ratio"]);
    // --physics without --model dynamic would be silently ignored: refuse it.
    let good = dir.write("good.json", "{}");
    let r = dir.run(&[
        "simulate",
        &rect,
        "--trajectory",
        "line",
        "--physics",
        &good,
    ]);
    refused(&r, "kinematic with --physics", &["--physics"]);
    let r = dir.run(&[
        "simulate",
        &rect,
        "--trajectory",
        "line",
        "--model",
        "rigid",
    ]);
    refused(&r, "unknown model", &["rigid"]);
}

#[test]
fn the_dynamic_energy_check_writes_its_keys_and_no_dock_fails() {
    let dir = Scratch::new("energy-check");
    let out = dir.arg("rect.json");
    dir.run(&[
        "optimize",
        &formation("rectangle-2x3.json"),
        "--energy-check",
        "dynamic",
        "--out",
        &out,
    ])
    .expect_code(0, "optimize");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let c = &v["energy_check"];
    assert_eq!(c["mode"], "dynamic");
    assert_eq!(c["settings"]["model"], "dynamic");
    for key in [
        "electrical_energy_j",
        "copper_loss_j",
        "max_current_a",
        "max_slip_speed",
        "slip_fraction",
    ] {
        assert!(
            num(c, key) >= 0.0 && num(&c["baseline"], key) >= 0.0,
            "{key}"
        );
    }
    assert!(num(c, "electrical_energy_j") > num(c, "copper_loss_j"));
    assert_eq!(c["dock_failures"], 0);
    assert!(c["electrical_saving_vs_baseline"].is_number());
    // The quick check stays kinematic and carries none of them.
    let quick = dir
        .run(&["optimize", &formation("rectangle-2x3.json")])
        .json("quick");
    assert!(quick["energy_check"].get("electrical_energy_j").is_none());
    assert!(quick["energy_check"]["settings"].get("model").is_none());
}

#[test]
fn compare_under_the_dynamic_model_adds_its_columns_and_keys() {
    let dir = Scratch::new("compare");
    let rect = rectangle(&dir);
    let r = dynamic(&dir, "compare", &rect, "figure8", &["--duration", "20"]);
    r.expect_code(0, "compare");
    let header = r.stdout.lines().next().unwrap();
    assert!(
        header.contains("elec_J") && header.contains("slip_%"),
        "{}",
        r.describe()
    );
    let j = dynamic(
        &dir,
        "compare",
        &rect,
        "figure8",
        &["--duration", "20", "--json"],
    )
    .json("compare");
    for row in j["configurations"].as_array().unwrap() {
        assert!(
            num(row, "electrical_energy_j") > 0.0 && row["model"] == "dynamic",
            "{row}"
        );
    }
    let k = dir.run(&[
        "compare",
        &rect,
        "--trajectory",
        "figure8",
        "--duration",
        "20",
    ]);
    assert!(!k.stdout.contains("elec_J"));
}

#[test]
fn a_formation_of_larger_modules_runs_on_the_dynamic_model_with_its_own_diameter() {
    // The hexagon cage scaled to 0.12 m modules: the dynamic bodies and the docks inferred for
    // them must use the file's diameter (with the default 0.1 m no module would touch another).
    let dir = Scratch::new("dyn-diameter");
    let text = std::fs::read_to_string(common::formation("hexagon-cage.json")).unwrap();
    let mut f: Value = serde_json::from_str(&text).unwrap();
    f["module_diameter"] = 0.12.into();
    for m in f["modules"].as_array_mut().unwrap() {
        for k in ["x", "y"] {
            m[k] = (m[k].as_f64().unwrap() * 1.2).into();
        }
    }
    let file = dir.write("cage-12cm.json", &f.to_string());
    let result = dir.arg("cage.result.json");
    let args = [
        "optimize",
        &file,
        "--energy-check",
        "dynamic",
        "--out",
        &result,
    ];
    dir.run(&args)
        .expect_code(0, "optimize --energy-check dynamic");
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&result).unwrap()).unwrap();
    assert_eq!(
        r["energy_check"]["dock_failures"], 0,
        "{}",
        r["energy_check"]
    );
    let s = simulate(&dir, &result, &["--model", "dynamic"]);
    assert!(num(&s, "electrical_energy_j") > 0.0);
    dynamic(&dir, "compare", &file, "figure8", &[]).expect_code(0, "compare --model dynamic");
}
