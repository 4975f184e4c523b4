//! End-to-end tests of `omniform track-module` (paper Case 1) and `omniform aggregate` (Cases 3
//! and 4): reports, output files, determinism, payload, and clear errors (exit 2) on bad input.
//!
//! Every test runs the built binary in its own temporary directory, removed when the test ends.

use serde_json::Value;

mod common;
use common::{formation, formation_arg, Scratch};

fn hexagon() -> String {
    formation_arg("hexagon-cage.json")
}

fn num(v: &Value, path: &[&str]) -> f64 {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("{path:?} is not a number in {v}"))
}

#[test]
fn track_module_case_1_converges_and_draws_the_figure() {
    let s = Scratch::new("case1");
    let r = s.run(&[
        "track-module",
        "--trajectory",
        "circle",
        "--radius",
        "0.25",
        "--plot",
        "case1.png",
    ]);
    r.expect_code(0, "track-module");
    let j = r.json("report");
    assert!(j["trajectory"].as_str().unwrap().contains("radius=0.25"));
    // From a 5 cm / 0.4 rad offset (the default) the error after the first 20 % is the tail of
    // the transient (slowest linearized pole ≈ 0.64 /s at 7.9 s: e^-5 × 7 cm ≈ 0.5 mm) and the
    // steady state on a circle is exact even with the delay: bound the RMS by 0.5 mm, 0.01 rad.
    for k in ["x", "y"] {
        let rms = num(&j, &["rms_error", k]);
        assert!(rms > 0.0 && rms < 5e-4, "rms {k} = {rms}");
        assert!(num(&j, &["max_error", k]) < 1e-3);
        assert!(num(&j, &["final_error", k]) < 1e-6);
    }
    assert!(num(&j, &["rms_error", "heading"]) < 0.01);
    assert!((num(&j, &["initial_error", "x"]) - 0.05).abs() < 1e-12);
    assert!(num(&j, &["max_speed"]) <= 0.073 + 1e-12);
    assert!(num(&j, &["max_steering_rate"]) <= 1.5 + 1e-12);
    let png = std::fs::read(s.path("case1.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(r.stderr.contains("RMS error"), "{}", r.stderr);
    // The same run as an explicit spec, bit for bit.
    let again = s.run(&["track-module", "--trajectory", "circle:radius=0.25"]);
    assert_eq!(
        again.expect_code(0, "spec").json("report")["rms_error"],
        j["rms_error"]
    );
}

#[test]
fn track_module_rejects_bad_options_with_exit_2() {
    let s = Scratch::new("tmbad");
    for (args, needle) in [
        (vec!["--trajectory", "line", "--radius", "0.3"], "--radius"),
        (
            vec!["--trajectory", "circle", "--offset", "1,2"],
            "--offset",
        ),
        (vec!["--trajectory", "circle", "--dt", "0"], "dt"),
        (vec!["--trajectory", "spiral"], "unknown trajectory"),
        (vec!["--trajectory", "circle", "--delay=-1"], "delay"),
    ] {
        let mut a = vec!["track-module"];
        a.extend(args.iter());
        let r = s.run(&a);
        r.expect_code(2, &format!("{args:?}"));
        assert!(r.stderr.contains(needle), "{args:?}: {}", r.stderr);
    }
    let help = s.run(&["track-module", "--help"]);
    assert!(help.expect_code(0, "help").stdout.contains("Examples:"));
}

#[test]
fn aggregate_hexagon_writes_report_timeline_figures_and_animation() {
    let s = Scratch::new("hex");
    let r = s.run(&[
        "aggregate",
        &hexagon(),
        "--object",
        "cylinder:radius=0.04",
        "--start",
        "random:seed=5,n=7",
        "--trajectory",
        "circle",
        "--duration",
        "10",
        "--animation-frames",
        "20",
        "--out",
        "no/such/run",
    ]);
    r.expect_code(0, "aggregate");
    let j = r.json("report");
    assert_eq!(j["caged"], true);
    assert_eq!(j["overlap_free"], true);
    assert_eq!(j["modules"], 7);
    assert!(num(&j, &["min_clearance"]) >= -1e-4);
    assert!(num(&j, &["min_clearance_undocked", "clearance"]) > 0.0);
    let stages: Vec<&str> = j["stages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(stages, ["approach", "reorient", "transport"]);
    assert!(
        (num(&j["stages"][2], &["end"]) - num(&j["stages"][2], &["start"]) - 10.0).abs() < 1e-6
    );
    for k in ["x", "y", "heading"] {
        assert!(j["transport"]["rms_error"][k].as_f64().unwrap() < 5e-3);
        for e in ["max_error", "final_error"] {
            assert!(j["transport"][e][k].is_f64(), "{}", j["transport"]);
        }
    }
    assert_eq!(j["docking"].as_array().unwrap().len(), 6);
    // The files, in a directory created with its parents (a directory option's rule).
    let dir = s.path("no/such/run");
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["assignment"], j["assignment"]);
    let tl: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("timeline.json")).unwrap()).unwrap();
    let frames = tl["frames"].as_array().unwrap();
    assert!(frames.len() > 100);
    let mut last = -1.0;
    for f in frames {
        let t = f["t"].as_f64().unwrap();
        assert!(t > last);
        last = t;
        assert_eq!(f["poses"].as_array().unwrap().len(), 7);
    }
    assert!((last - num(&j["stages"][2], &["end"])).abs() < 0.02);
    // Frame stages: approach and dock legs per module, then reorient, then transport.
    let mut kinds: Vec<&str> = frames
        .iter()
        .map(|f| f["stage"].as_str().unwrap())
        .collect();
    kinds.dedup();
    assert_eq!(kinds[0], "approach");
    assert_eq!(kinds[kinds.len() - 2..], ["reorient", "transport"]);
    assert!(kinds[..kinds.len() - 2]
        .iter()
        .all(|k| *k == "approach" || *k == "dock"));
    assert_eq!(kinds.iter().filter(|k| **k == "dock").count(), 6);
    let png = std::fs::read(dir.join("paths.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let svg = std::fs::read_to_string(dir.join("paths.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("final approach"));
    let gif = std::fs::read(dir.join("aggregation.gif")).unwrap();
    assert_eq!(&gif[..6], b"GIF89a");
    assert!(dir.join("assembled.png").exists());
    // Nothing else (no temporary files left behind).
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "aggregation.gif",
            "assembled.png",
            "paths.png",
            "paths.svg",
            "report.json",
            "states.png",
            "timeline.json"
        ]
    );
}

#[test]
fn aggregate_is_deterministic_and_payload_degrades_transport() {
    let s = Scratch::new("payload");
    let go = |kg: &str| {
        let r = s.run(&[
            "aggregate",
            &hexagon(),
            "--object",
            "cylinder:radius=0.05",
            "--start",
            "random:seed=11",
            "--trajectory",
            "s-curve",
            "--payload",
            kg,
        ]);
        r.expect_code(0, kg);
        r.json("report")
    };
    let (light, heavy, again) = (go("0.3"), go("1.2"), go("0.3"));
    let strip = |mut v: Value| {
        v.as_object_mut().unwrap().remove("elapsed_s");
        v
    };
    assert_eq!(
        strip(light.clone()),
        strip(again),
        "same input, same report"
    );
    let worst = |v: &Value| {
        let e = &v["transport"]["rms_error"];
        e["x"].as_f64().unwrap().hypot(e["y"].as_f64().unwrap())
    };
    assert!(
        worst(&heavy) > worst(&light),
        "{} vs {}",
        worst(&heavy),
        worst(&light)
    );
    assert_eq!(heavy["transport"]["payload_mass"], 1.2);
}

#[test]
fn aggregate_rejects_bad_input_with_exit_2() {
    let s = Scratch::new("bad");
    let overlapping = s.write(
        "overlap.json",
        r#"{"modules": [{"id": "a", "x": 0.6, "y": 0}, {"id": "b", "x": 0.65, "y": 0},
            {"x": 0.6, "y": 0.4}, {"x": -0.6, "y": 0}, {"x": 0, "y": -0.6}, {"x": 0, "y": 0.8}]}"#,
    );
    let malformed = s.write("malformed.json", r#"{"modules": [{"x": 0.6, "y": 0}"#);
    let unknown = s.write(
        "unknown.json",
        r#"{"modules": [{"x": 0.6, "y": 0, "heading": 1}]}"#,
    );
    let missing = s.write("missing.json", r#"{"modules": [{"x": 0.6}]}"#);
    let on_object = s.write(
        "on-object.json",
        r#"{"modules": [{"x": 0.02, "y": 0}, {"x": 0.6, "y": 0.4}, {"x": -0.6, "y": 0},
            {"x": 0, "y": -0.6}, {"x": 0, "y": 0.8}, {"x": 0.8, "y": -0.8}]}"#,
    );
    let hex = hexagon();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--object", "cylinder:radius=0.06"], "does not fit"),
        (vec!["--object", "cylinder:radius=-1"], "radius"),
        (vec!["--object", "sphere:radius=0.1"], "unknown object"),
        (
            vec![
                "--object",
                "cylinder:radius=0.04",
                "--start",
                "random:seed=1,n=4",
            ],
            "4 modules cannot fill the 6 slots",
        ),
        (
            vec!["--object", "cylinder:radius=0.04", "--start", &overlapping],
            "\"a\" and \"b\" overlap",
        ),
        (
            vec!["--object", "cylinder:radius=0.04", "--start", &on_object],
            "and the object overlap",
        ),
        (
            vec!["--object", "cylinder:radius=0.04", "--start", &malformed],
            "malformed.json",
        ),
        (
            vec!["--object", "cylinder:radius=0.04", "--start", &unknown],
            "heading",
        ),
        (
            vec!["--object", "cylinder:radius=0.04", "--start", &missing],
            "missing.json",
        ),
        (
            vec!["--object", "cylinder:radius=0.04", "--start", "absent.json"],
            "absent.json",
        ),
        (
            vec![
                "--object",
                "cylinder:radius=0.04",
                "--start",
                "random:seed=x",
            ],
            "seed",
        ),
        (
            vec!["--object", "cylinder:radius=0.04", "--payload=-1"],
            "payload",
        ),
    ];
    for (extra, needle) in cases {
        let mut a = vec!["aggregate", hex.as_str(), "--trajectory", "line"];
        a.extend(extra.iter());
        let r = s.run(&a);
        r.expect_code(2, &format!("{extra:?}"));
        assert!(
            r.stderr.contains(needle),
            "{extra:?}: want {needle:?} in\n{}",
            r.stderr
        );
        assert!(r.stdout.is_empty(), "{extra:?}: printed a report");
    }
    // A formation that surrounds nothing cannot cage anything.
    let line = formation("line-4.json");
    let r = s.run(&[
        "aggregate",
        &line.display().to_string(),
        "--object",
        "cylinder:radius=0.01",
        "--trajectory",
        "line",
    ]);
    r.expect_code(2, "line-4");
    assert!(r.stderr.contains("does not cage"), "{}", r.stderr);
    let help = s.run(&["aggregate", "--help"]);
    assert!(help.expect_code(0, "help").stdout.contains("Examples:"));
}

/// `aggregate` of the hexagon cage around `object` on the line under the dynamic model, with
/// `extra` options; the report and the timeline (every control step).
fn dynamic_line(s: &Scratch, object: &str, extra: &[&str]) -> (Value, Value) {
    let mut args = vec![
        "aggregate".to_string(),
        hexagon(),
        "--object".into(),
        object.into(),
        "--start".into(),
        "random:seed=1".into(),
        "--trajectory".into(),
        "line".into(),
        "--duration".into(),
        "30".into(),
        "--model".into(),
        "dynamic".into(),
        "--frame-interval".into(),
        "0.01".into(),
        "--no-animation".into(),
        "--out".into(),
        "run".into(),
    ];
    args.extend(extra.iter().map(|a| a.to_string()));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let r = s.run(&refs);
    r.expect_code(0, "aggregate --model dynamic");
    let tl = std::fs::read_to_string(s.path("run").join("timeline.json")).unwrap();
    (r.json("report"), serde_json::from_str(&tl).unwrap())
}

#[test]
fn dynamic_transport_keeps_the_cylinder_inside_the_hexagon_cage() {
    let s = Scratch::new("dyn-cage");
    let (j, tl) = dynamic_line(&s, "cylinder:radius=0.045", &[]);
    let t = &j["transport"];
    assert_eq!(t["model"], "dynamic");
    assert_eq!(t["object_escaped"], false);
    assert_eq!(j["overlap_free"], true);
    for k in ["electrical_energy", "copper_loss", "object_max_offset"] {
        assert!(num(t, &[k]) > 0.0, "{k}: {t}");
    }
    assert!(num(t, &["copper_loss"]) < num(t, &["electrical_energy"]));
    assert!((0.0..=1.0).contains(&num(t, &["slip_fraction"])));
    // The hole's free radius is 0.05 − 0.045 = 5 mm; resting contacts add a fraction of a mm.
    let room = 0.005 + 0.0005;
    let frames = tl["frames"].as_array().unwrap();
    let transport: Vec<&Value> = frames
        .iter()
        .filter(|f| f["stage"] == "transport")
        .collect();
    assert!(transport.len() > 2900, "{} frames", transport.len());
    let xy = |v: &Value| [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()];
    for f in &transport {
        // The hexagon's origin is the centroid of its six module centres.
        let poses = f["poses"].as_array().unwrap();
        let mut c = [0.0, 0.0];
        for p in poses {
            let p = xy(p);
            c = [c[0] + p[0] / 6.0, c[1] + p[1] / 6.0];
        }
        let o = xy(&f["object"]);
        let off = (o[0] - c[0]).hypot(o[1] - c[1]);
        assert!(
            off < room,
            "t = {}: the object is {off} m off the centre",
            f["t"]
        );
    }
    // It travelled with the structure: 0.04 m/s for 30 s.
    let (a, b) = (
        xy(&transport[0]["object"]),
        xy(&transport.last().unwrap()["object"]),
    );
    assert!((b[0] - a[0] - 1.2).abs() < 0.02, "{a:?} → {b:?}");
}

#[test]
fn dynamic_transport_breaks_docks_when_the_object_is_heavy() {
    // The magnets hold 1.29 N and 8.39 N·mm; pushing a 0.05 kg cylinder (0.2 N of ground friction
    // at μ = 0.4) never overloads them, the paper's 0.3 kg (1.2 N) does: the physics reports it.
    let s = Scratch::new("dyn-docks");
    let (light, _) = dynamic_line(&s, "cylinder:radius=0.045", &["--payload", "0.05"]);
    let (heavy, _) = dynamic_line(&s, "cylinder:radius=0.045", &["--payload", "0.3"]);
    assert_eq!(light["transport"]["dock_failures"], 0);
    assert!(
        num(&heavy["transport"], &["dock_failures"]) > 0.0,
        "{}",
        heavy["transport"]
    );
    assert_eq!(heavy["transport"]["object_escaped"], false);
    // A slippery floor under the same heavy object: the wheels slide.
    let physics = s.path("slippery.json");
    std::fs::write(&physics, r#"{"wheel_friction": 0.05}"#).unwrap();
    let (slid, _) = dynamic_line(
        &s,
        "cylinder:radius=0.045",
        &["--payload", "1.2", "--physics", physics.to_str().unwrap()],
    );
    assert!(
        num(&slid["transport"], &["slip_fraction"]) > num(&heavy["transport"], &["slip_fraction"]),
        "{}",
        slid["transport"]
    );
}

#[test]
fn dynamic_options_are_checked() {
    let s = Scratch::new("dyn-bad");
    let base = [
        "aggregate",
        &hexagon(),
        "--object",
        "cylinder:radius=0.045",
        "--trajectory",
        "line",
    ];
    let mut a = base.to_vec();
    a.extend(["--physics", "nowhere.json"]);
    let r = s.run(&a);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    let mut a = base.to_vec();
    a.extend(["--model", "dynamic", "--payload", "0"]);
    let r = s.run(&a);
    assert!(
        r.code == Some(2) && r.stderr.contains("payload"),
        "{}",
        r.stderr
    );
}
