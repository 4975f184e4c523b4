//! `omniform export` through the real binary: both formats of every shipped formation parse as
//! XML, the URDF passes `check_urdf` (urdfdom's own parser), and bad input exits 2 with nothing
//! written. Loading and driving the files in MuJoCo and PyBullet is tests/python/test_export.py.
//!
//! `check_urdf` comes from Debian's `liburdfdom-tools`; without it that test says so and checks
//! only the XML, unless `OMNIFORM_REQUIRE_CONSUMERS=1` (set by CI), which makes it fail.

mod common;

use std::process::Command;

use common::{Scratch, SHIPPED};

/// True when CI demands every consumer be installed.
fn consumers_required() -> bool {
    std::env::var("OMNIFORM_REQUIRE_CONSUMERS").is_ok_and(|v| v == "1")
}

/// Optimizes a shipped formation into `dir` and returns the result file's path.
fn result_of(s: &Scratch, name: &str) -> String {
    let out = s.arg(&name.replace(".json", ".result.json"));
    s.run(&[
        "optimize",
        &common::formation_arg(name),
        "--out",
        &out,
        "--energy-check",
        "none",
    ])
    .expect_code(0, "optimize");
    out
}

fn count(doc: &roxmltree::Document, tag: &str) -> usize {
    doc.descendants().filter(|n| n.has_tag_name(tag)).count()
}

#[test]
fn every_shipped_formation_exports_to_both_formats_and_passes_check_urdf() {
    let s = Scratch::new("export_shipped");
    let check_urdf = Command::new("check_urdf").arg("--help").output().is_ok();
    if !check_urdf {
        assert!(
            !consumers_required(),
            "check_urdf not found (apt-get install liburdfdom-tools)"
        );
        eprintln!("check_urdf not found: checking the XML only");
    }
    for name in SHIPPED {
        let result = result_of(&s, name);
        s.run(&["check", &result]).expect_code(0, "check");
        let modules = serde_json::from_str::<serde_json::Value>(
            &std::fs::read_to_string(s.path(&name.replace(".json", ".result.json"))).unwrap(),
        )
        .unwrap()["modules"]
            .as_array()
            .unwrap()
            .len();
        let mjcf = s.arg(&name.replace(".json", ".xml"));
        let urdf = s.arg(&name.replace(".json", ".urdf"));
        let r = s.run(&["export", &result, "--format", "mjcf", "--out", &mjcf]);
        r.expect_code(0, "export mjcf");
        assert!(r.stderr.contains("as MJCF to"), "{}", r.stderr);
        s.run(&["export", &result, "--out", &urdf])
            .expect_code(0, "export urdf (format from the extension)");
        let text = std::fs::read_to_string(&mjcf).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        assert_eq!(count(&doc, "velocity"), modules, "{name}");
        assert_eq!(count(&doc, "jointvel"), modules, "{name}");
        let text = std::fs::read_to_string(&urdf).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        let wheels = doc
            .descendants()
            .filter(|n| {
                n.has_tag_name("joint")
                    && n.attribute("name").is_some_and(|a| a.ends_with("_wheel"))
                    && n.attribute("type") == Some("continuous")
            })
            .count();
        assert_eq!(wheels, modules, "{name}");
        if check_urdf {
            let out = Command::new("check_urdf").arg(&urdf).output().unwrap();
            let stdout = String::from_utf8_lossy(&out.stdout);
            assert!(out.status.success(), "check_urdf {name}: {stdout}");
            assert!(
                stdout.contains("root Link: base_link"),
                "check_urdf {name}: {stdout}"
            );
        }
    }
}

#[test]
fn stdin_and_stdout_work_and_the_output_is_deterministic() {
    let s = Scratch::new("export_stdio");
    let result = result_of(&s, "triangle.json");
    let text = std::fs::read(s.path("triangle.result.json")).unwrap();
    let a = s.run_stdin(&["export", "-", "--format", "urdf"], &text);
    a.expect_code(0, "export from stdin");
    let b = s.run(&["export", &result, "--format", "urdf"]);
    b.expect_code(0, "export to stdout");
    assert_eq!(a.stdout, b.stdout);
    assert!(a.stdout.starts_with("<?xml"));
    let m = s.run(&["export", &result, "--format", "mjcf", "--actuator", "motor"]);
    m.expect_code(0, "motor actuators");
    assert!(m.stdout.contains("<motor name="), "{}", m.stdout);
}

#[test]
fn bad_input_exits_2_naming_the_file_and_writes_nothing() {
    let s = Scratch::new("export_bad");
    // A formation without headings.
    let out = s.arg("cage.xml");
    let r = s.run(&[
        "export",
        &common::formation_arg("hexagon-cage.json"),
        "--format",
        "mjcf",
        "--out",
        &out,
    ]);
    r.expect_code(2, "no headings");
    assert!(
        r.stderr.contains("hexagon-cage.json") && r.stderr.contains("modules[0].heading"),
        "{}",
        r.stderr
    );
    // An unknown format, and no format with an extension that implies none.
    let result = result_of(&s, "triangle.json");
    s.run(&["export", &result, "--format", "sdf"])
        .expect_code(2, "unknown format");
    let r = s.run(&["export", &result, "--out", &s.arg("tri.txt")]);
    r.expect_code(2, "format not implied");
    assert!(r.stderr.contains("--format"), "{}", r.stderr);
    // An unwritable path and bad physics settings.
    let r = s.run(&[
        "export",
        &result,
        "--format",
        "urdf",
        "--out",
        &s.arg("no/such/dir/tri.urdf"),
    ]);
    r.expect_code(2, "unwritable");
    assert!(r.stderr.contains("no/such/dir/tri.urdf"), "{}", r.stderr);
    let physics = s.write("physics.json", r#"{"wheel_friction": -1}"#);
    let r = s.run(&["export", &result, "--format", "mjcf", "--physics", &physics]);
    r.expect_code(2, "bad physics");
    assert!(
        r.stderr.contains("physics.json") && r.stderr.contains("wheel_friction"),
        "{}",
        r.stderr
    );
    let heavy = s.write("heavy.json", r#"{"wheel_inertia": 0.01}"#);
    let r = s.run(&["export", &result, "--format", "mjcf", "--physics", &heavy]);
    r.expect_code(2, "a wheel heavier than the module");
    assert!(r.stderr.contains("module_mass"), "{}", r.stderr);
    let mut left = s.entries();
    left.sort();
    assert_eq!(
        left,
        vec!["heavy.json", "physics.json", "triangle.result.json"],
        "nothing else written"
    );
}
