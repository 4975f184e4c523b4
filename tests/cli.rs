//! End-to-end tests of the `omniform` command line: exit codes, error messages, result files,
//! determinism, stdin, plots and ROS parameter export.
//!
//! Every test runs the built binary (`CARGO_BIN_EXE_omniform`) in its own temporary directory
//! (tests/common: `$TMPDIR/omniform-test-<pid>-<test>-<k>`), removed when the test ends.

use std::f64::consts::PI;
use std::path::Path;

use serde_json::Value;

mod common;
use common::{crate_path, formation, Run, Scratch, SHIPPED};

/// Default omni-wheel radius (paper Table I, docs/design.md#the-module), metres.
const R: f64 = 0.028;

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{} is not JSON: {e}", path.display()))
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number in {v}"))
}

/// Module centers (metres, file frame) and headings (radians) of a result JSON.
fn modules_of(result: &Value) -> (Vec<[f64; 2]>, Vec<f64>) {
    let mods = result["modules"].as_array().expect("modules array");
    let centers = mods.iter().map(|m| [num(m, "x"), num(m, "y")]).collect();
    let headings = mods.iter().map(|m| num(m, "heading")).collect();
    (centers, headings)
}

fn centered(centers: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let n = centers.len() as f64;
    let cx = centers.iter().map(|c| c[0]).sum::<f64>() / n;
    let cy = centers.iter().map(|c| c[1]).sum::<f64>() / n;
    centers.iter().map(|c| [c[0] - cx, c[1] - cy]).collect()
}

/// Eigenvalues of a symmetric 3×3 matrix (cyclic Jacobi), ascending.
fn eig3(mut a: [[f64; 3]; 3]) -> [f64; 3] {
    for _ in 0..100 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        if off < 1e-30 * (a[0][0].powi(2) + a[1][1].powi(2) + a[2][2].powi(2)) {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // a ← Jᵀ a J with the rotation J in the (p, q) plane.
            for row in a.iter_mut() {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (rp, rq) = (a[p], a[q]);
            a[p] = std::array::from_fn(|k| c * rp[k] - s * rq[k]);
            a[q] = std::array::from_fn(|k| s * rp[k] + c * rq[k]);
        }
    }
    let mut e = [a[0][0], a[1][1], a[2][2]];
    e.sort_by(|x, y| x.partial_cmp(y).unwrap());
    e
}

/// Independent f(θ) = cond(M) + σ_max(M)², from the eigenvalues of MᵀM (docs/design.md#the-objective).
fn objective(positions: &[[f64; 2]], headings: &[f64], r: f64) -> (f64, f64, f64) {
    let mut g = [[0.0; 3]; 3];
    for (p, &t) in positions.iter().zip(headings) {
        let row = [
            t.cos() / r,
            t.sin() / r,
            (p[0] * t.sin() - p[1] * t.cos()) / r,
        ];
        for i in 0..3 {
            for j in 0..3 {
                g[i][j] += row[i] * row[j];
            }
        }
    }
    let e = eig3(g);
    let smax = e[2].sqrt();
    let smin = e[0].max(0.0).sqrt();
    (smax / smin + smax * smax, smax, smin)
}

/// Certified lower bound LB = max(1, sqrt(n / (2 Σ|r_i|²))) + n / (2R²) (docs/design.md#the-lower-bound).
fn lower_bound(positions: &[[f64; 2]], r: f64) -> f64 {
    let n = positions.len() as f64;
    let s: f64 = positions.iter().map(|p| p[0] * p[0] + p[1] * p[1]).sum();
    (n / (2.0 * s)).sqrt().max(1.0) + n / (2.0 * r * r)
}

/// A result file with the `elapsed_s` line removed (the only field allowed to differ between runs).
fn without_elapsed(text: &str) -> String {
    text.lines()
        .filter(|l| !l.trim_start().starts_with("\"elapsed_s\""))
        .collect::<Vec<_>>()
        .join("\n")
}

// ---------------------------------------------------------------------------------------------
// 1. Bad inputs
// ---------------------------------------------------------------------------------------------

/// What the error message of a bad file must say.
#[derive(Debug, Clone, Copy)]
enum Expect {
    /// `malformed JSON at line L, column C: ...` containing the given text.
    Syntax(&'static str),
    /// ``field `<path>`: ...`` whose message contains the given text.
    Field(&'static str, &'static str),
}

/// tests/data/bad/<file>: the error every subcommand must report for it.
const BAD: &[(&str, Expect)] = &[
    ("malformed.json", Expect::Syntax("EOF while parsing")),
    ("empty.json", Expect::Syntax("EOF while parsing")),
    (
        "trailing-garbage.json",
        Expect::Syntax("trailing characters"),
    ),
    ("huge-number.json", Expect::Syntax("number out of range")),
    (
        "unknown-top-field.json",
        Expect::Field("wheel_radus", "unknown field `wheel_radus`"),
    ),
    (
        "unknown-module-field.json",
        Expect::Field("modules[2].colour", "unknown field `colour`"),
    ),
    (
        "missing-modules.json",
        Expect::Field("(top level)", "missing field `modules`"),
    ),
    (
        "modules-not-array.json",
        Expect::Field("modules", "expected a sequence"),
    ),
    ("missing-x.json", Expect::Field("modules[1].x", "missing")),
    ("missing-y.json", Expect::Field("modules[2].y", "missing")),
    (
        "x-string.json",
        Expect::Field("modules[1].x", "invalid type: string"),
    ),
    (
        "heading-string.json",
        Expect::Field("modules[0].heading", "invalid type: string"),
    ),
    (
        "name-number.json",
        Expect::Field("name", "invalid type: integer"),
    ),
    (
        "origin-string.json",
        Expect::Field("origin[0]", "invalid type: string"),
    ),
    (
        "too-few-modules.json",
        Expect::Field("modules", "at least 3 modules, found 2"),
    ),
    (
        "duplicate-id.json",
        Expect::Field("modules[1].id", "duplicate id \"a\""),
    ),
    (
        "empty-id.json",
        Expect::Field("modules[0].id", "must not be empty"),
    ),
    (
        "dock-unknown-id.json",
        Expect::Field("docks[0][1]", "\"z\" is not a module id"),
    ),
    (
        "dock-not-one-diameter.json",
        Expect::Field("docks[1]", "0.2000 m apart"),
    ),
    ("dock-self.json", Expect::Field("docks[0]", "to itself")),
    (
        "dock-twice.json",
        Expect::Field("docks[2]", "declared twice"),
    ),
    ("overlap.json", Expect::Field("modules[1]", "overlaps")),
    (
        "disconnected-inferred.json",
        Expect::Field("docks", "(inferred from contact distance) is not connected"),
    ),
    (
        "disconnected-declared.json",
        Expect::Field("docks", "(declared) is not connected: \"c\""),
    ),
    (
        "wheel-radius-zero.json",
        Expect::Field("wheel_radius", "must be a positive number"),
    ),
    (
        "wheel-radius-negative.json",
        Expect::Field("wheel_radius", "must be a positive number"),
    ),
    (
        "module-diameter-zero.json",
        Expect::Field("module_diameter", "must be a positive number"),
    ),
    (
        "module-diameter-negative.json",
        Expect::Field("module_diameter", "must be a positive number"),
    ),
    (
        "attach-unknown.json",
        Expect::Field("modules[1].attach.to", "not the id of an earlier module"),
    ),
    (
        "attach-later.json",
        Expect::Field("modules[1].attach.to", "not the id of an earlier module"),
    ),
    (
        "attach-face-24.json",
        Expect::Field("modules[1].attach.face", "face 24 is out of range"),
    ),
    (
        "attach-face-negative.json",
        Expect::Field("modules[2].attach.face", "face -1 is out of range"),
    ),
    (
        "attach-missing-face.json",
        Expect::Field("modules[1].attach", "missing field `face`"),
    ),
    (
        "xy-and-attach.json",
        Expect::Field("modules[1]", "not both"),
    ),
    (
        "schema-version-2.json",
        Expect::Field("schema_version", "version 2 is not supported"),
    ),
];

/// Bad files the CLI does not yet report correctly (see the report of this test's author); the
/// expectations are what a correct CLI must print. Kept apart so the main table stays green.
const BAD_SHAPE: &[(&str, Expect)] = &[
    // serde would deserialize a positional array as the struct; the reader requires objects.
    (
        "top-level-array.json",
        Expect::Field("(top level)", "object"),
    ),
    (
        "top-level-positional.json",
        Expect::Field("(top level)", "object"),
    ),
    (
        "module-as-array.json",
        Expect::Field("modules[0]", "object"),
    ),
    // Valid JSON of the wrong length: a data error naming the field, not a syntax error.
    ("docks-not-pairs.json", Expect::Field("docks[1]", "")),
    ("origin-length-3.json", Expect::Field("origin", "")),
];

/// Checks one run against the expectation; returns a description of the mismatch, if any.
fn bad_mismatch(what: &str, file: &str, expect: Expect, run: &Run) -> Option<String> {
    let mut problems = Vec::new();
    if run.code != Some(2) {
        problems.push(format!("exit {:?}, want 2", run.code));
    }
    if run.stderr.contains("panicked") {
        problems.push("panicked".to_string());
    }
    let prefix = format!("error: {file}: ");
    if !run.stderr.contains(&prefix) {
        problems.push(format!("stderr lacks `{prefix}`"));
    }
    match expect {
        Expect::Syntax(msg) => {
            if !run.stderr.contains("malformed JSON at line ") || !run.stderr.contains(", column ")
            {
                problems.push("no `malformed JSON at line L, column C`".to_string());
            }
            if !run.stderr.contains(msg) {
                problems.push(format!("message lacks `{msg}`"));
            }
        }
        Expect::Field(field, msg) => {
            let f = format!("field `{field}`: ");
            if !run.stderr.contains(&f) {
                problems.push(format!("stderr lacks `{f}`"));
            }
            if run.stderr.contains("malformed JSON") {
                problems.push("valid JSON reported as malformed".to_string());
            }
            if !run.stderr.contains(msg) {
                problems.push(format!("message lacks `{msg}`"));
            }
        }
    }
    // The formation error must come first, not the missing-heading complaint of `check`.
    if run.stderr.contains("not every module has a `heading`") {
        problems.push("missing-heading error instead of the formation error".to_string());
    }
    if run
        .stderr
        .lines()
        .filter(|l| l.starts_with("error: "))
        .count()
        != 1
    {
        problems.push("not exactly one `error:` line".to_string());
    }
    if problems.is_empty() {
        None
    } else {
        Some(format!(
            "{what} {file}: {}\n  stderr: {}",
            problems.join("; "),
            run.stderr.trim_end()
        ))
    }
}

/// Runs optimize, check (with and without --headings) and plot on each bad file.
fn check_bad_table(test: &str, table: &[(&str, Expect)]) {
    let dir = Scratch::new(test);
    let headings = dir.write("h3.json", "[0.5, 1.6, 2.7]\n");
    let svg = dir.arg("never.svg");
    let json_out = dir.arg("never.json");
    let mut failures = Vec::new();
    for &(name, expect) in table {
        let path = crate_path("tests/data/bad").join(name);
        assert!(path.is_file(), "missing test file {}", path.display());
        let file = path.display().to_string();
        let runs: [(&str, Vec<&str>); 4] = [
            ("optimize", vec!["optimize", &file, "--out", &json_out]),
            ("check", vec!["check", &file]),
            (
                "check --headings",
                vec!["check", &file, "--headings", &headings],
            ),
            ("plot", vec!["plot", &file, "--out", &svg]),
        ];
        for (what, args) in runs {
            let run = dir.run(&args);
            if let Some(m) = bad_mismatch(what, &file, expect, &run) {
                failures.push(m);
            }
        }
    }
    // Nothing may be written for a bad input.
    let entries = dir.entries();
    if entries != ["h3.json"] {
        failures.push(format!("files written for bad inputs: {entries:?}"));
    }
    assert!(
        failures.is_empty(),
        "{} bad-input mismatch(es):\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn bad_formations_are_rejected_with_file_and_field() {
    assert!(BAD.len() >= 18);
    check_bad_table("bad", BAD);
}

#[test]
fn bad_formation_shapes_are_rejected() {
    check_bad_table("bad-shape", BAD_SHAPE);
}

#[test]
fn every_bad_file_is_in_a_table() {
    let mut listed: Vec<&str> = BAD.iter().chain(BAD_SHAPE).map(|b| b.0).collect();
    listed.sort();
    let mut on_disk: Vec<String> = std::fs::read_dir(crate_path("tests/data/bad"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    on_disk.sort();
    assert_eq!(listed, on_disk);
}

#[test]
fn unreadable_file_is_bad_input() {
    let dir = Scratch::new("unreadable");
    let missing = dir.arg("does-not-exist.json");
    for args in [
        vec!["optimize", missing.as_str()],
        vec!["check", missing.as_str()],
        vec!["plot", missing.as_str(), "--out", "x.svg"],
    ] {
        let run = dir.run(&args);
        run.expect_code(2, &args.join(" "));
        assert!(
            run.stderr
                .contains(&format!("error: {missing}: cannot read")),
            "{}",
            run.describe()
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 2. Good paths
// ---------------------------------------------------------------------------------------------

#[test]
fn optimize_every_shipped_formation() {
    let dir = Scratch::new("shipped");
    for name in SHIPPED {
        let path = formation(name).display().to_string();
        let run = dir.run(&["optimize", &path]);
        run.expect_code(0, name);
        let v = run.json(name);
        let opt = &v["optimization"];
        let (centers, headings) = modules_of(&v);
        for (i, &h) in headings.iter().enumerate() {
            assert!(
                (0.0..PI).contains(&h),
                "{name}: modules[{i}].heading = {h} not in [0, π)"
            );
        }
        let deg: Vec<f64> = opt["headings_deg"]
            .as_array()
            .expect("headings_deg")
            .iter()
            .map(|d| d.as_f64().unwrap())
            .collect();
        assert_eq!(deg.len(), headings.len(), "{name}: headings_deg length");
        for (d, h) in deg.iter().zip(&headings) {
            assert!(
                (d - h.to_degrees()).abs() < 1e-9,
                "{name}: headings_deg {d} vs {h} rad"
            );
        }
        let (f, lb, gap) = (
            num(opt, "objective"),
            num(opt, "lower_bound"),
            num(opt, "gap"),
        );
        assert!(
            f >= lb - 1e-9,
            "{name}: objective {f} below lower bound {lb}"
        );
        assert!(
            (gap - (f - lb)).abs() < 1e-9,
            "{name}: gap {gap} ≠ {f} − {lb}"
        );
        assert_eq!(opt["rank"].as_u64(), Some(3), "{name}: rank");
        for key in [
            "cond",
            "sigma_max",
            "sigma_min",
            "evaluations",
            "elapsed_s",
            "seed",
            "starts",
        ] {
            assert!(opt[key].is_number(), "{name}: optimization.{key} missing");
        }
        assert_eq!(opt["solver"].as_str(), Some("polish"), "{name}: solver");
        // Independent recomputation from the result's own modules.
        let r = num(&v, "wheel_radius");
        assert_eq!(r, R, "{name}: wheel_radius");
        let pos = centered(&centers);
        let (f2, smax, smin) = objective(&pos, &headings, r);
        assert!(
            (f2 - f).abs() < 1e-6,
            "{name}: reported f {f}, recomputed {f2}"
        );
        assert!(
            (smax - num(opt, "sigma_max")).abs() < 1e-6,
            "{name}: sigma_max"
        );
        assert!(
            (smin - num(opt, "sigma_min")).abs() < 1e-6,
            "{name}: sigma_min"
        );
        let lb2 = lower_bound(&pos, r);
        assert!(
            (lb2 - lb).abs() < 1e-9,
            "{name}: reported LB {lb}, recomputed {lb2}"
        );
        // Closed-form optima and the rectangle's known gap.
        match name {
            "hexagon-cage.json" | "ring-12.json" | "triangle.json" => {
                assert!(
                    gap < 1e-9,
                    "{name}: gap {gap} should be 0 (closed-form optimum)"
                )
            }
            "rectangle-2x3.json" => {
                assert!(
                    (gap - 0.0121).abs() < 5e-4,
                    "{name}: gap {gap}, want ≈ 0.0121"
                )
            }
            _ => {}
        }
        assert!(
            run.stderr.contains("objective f = ") && run.stderr.contains("lower bound"),
            "{name}: summary on stderr\n{}",
            run.describe()
        );
    }
}

#[test]
fn each_solver_reaches_the_closed_form_optimum() {
    let dir = Scratch::new("solvers");
    let path = formation("hexagon-cage.json").display().to_string();
    for solver in ["polish", "nelder-mead", "pso", "both"] {
        let run = dir.run(&["optimize", &path, "--solver", solver, "--starts", "3"]);
        run.expect_code(0, solver);
        let opt = run.json(solver)["optimization"].clone();
        assert_eq!(opt["solver"].as_str(), Some(solver));
        assert_eq!(opt["starts"].as_u64(), Some(3));
        assert!(num(&opt, "gap") < 1e-9, "{solver}: gap {}", opt["gap"]);
    }
}

// ---------------------------------------------------------------------------------------------
// 3. Result files round-trip through `check`
// ---------------------------------------------------------------------------------------------

#[test]
fn result_file_round_trips_through_check() {
    let dir = Scratch::new("roundtrip");
    let rect = formation("rectangle-2x3.json").display().to_string();
    let tri = formation("triangle.json").display().to_string();
    let r = dir.arg("r.json");
    let t = dir.arg("t.json");
    dir.run(&["optimize", &rect, "--out", &r])
        .expect_code(0, "optimize rect");
    let run = dir.run(&["optimize", &tri, "-o", &t]);
    run.expect_code(0, "optimize tri");
    assert!(
        run.stdout.is_empty(),
        "--out: nothing on stdout\n{}",
        run.describe()
    );

    // The result is itself a formation file: same modules, headings filled in.
    let result = read_json(Path::new(&r));
    let input = read_json(Path::new(&rect));
    assert_eq!(result["name"], input["name"]);
    let (rc, _) = modules_of(&result);
    let ic: Vec<[f64; 2]> = input["modules"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| [num(m, "x"), num(m, "y")])
        .collect();
    assert_eq!(rc, ic, "module centers survive");

    let run = dir.run(&["check", &r]);
    run.expect_code(0, "check r.json");
    assert!(run.stdout.contains("PASS"), "{}", run.describe());
    assert!(run.stdout.contains("rank 3"), "{}", run.describe());

    // The result can be optimized again (it is a valid formation file).
    dir.run(&["optimize", &r])
        .expect_code(0, "optimize a result file");

    // JSON report.
    let run = dir.run(&["check", &r, &t, "--format", "json"]);
    run.expect_code(0, "check --format json");
    let rows = run.json("check --format json");
    let rows = rows.as_array().expect("array of rows");
    assert_eq!(rows.len(), 2);
    for (row, file) in rows.iter().zip([&r, &t]) {
        assert_eq!(row["file"].as_str(), Some(file.as_str()));
        assert_eq!(row["verdict"].as_str(), Some("pass"));
        assert_eq!(row["rank"].as_u64(), Some(3));
        assert!(row["reason"].is_null());
    }

    // JUnit report: one test case per file, no failures.
    let run = dir.run(&["check", &r, &t, &r, "--format", "junit"]);
    run.expect_code(0, "check --format junit");
    assert!(run.stdout.starts_with("<?xml"), "{}", run.describe());
    assert_eq!(run.stdout.matches("<testcase").count(), 3, "{}", run.stdout);
    assert!(!run.stdout.contains("<failure"), "{}", run.stdout);

    // --out writes the report to a file.
    let report = dir.arg("report.txt");
    let run = dir.run(&["check", &r, "--out", &report]);
    run.expect_code(0, "check --out");
    let text = std::fs::read_to_string(&report).unwrap();
    assert!(
        text.contains("PASS") && run.stdout.is_empty(),
        "{text}\n{}",
        run.describe()
    );

    // --max-cond below the rectangle's cond (≈ 7.4) fails the check; above it passes.
    let run = dir.run(&["check", &r, "--max-cond", "1.5"]);
    run.expect_code(1, "check --max-cond 1.5");
    assert!(
        run.stdout.contains("FAIL") && run.stdout.contains("max-cond"),
        "{}",
        run.describe()
    );
    dir.run(&["check", &r, "--max-cond", "10"])
        .expect_code(0, "check --max-cond 10");
    let run = dir.run(&["check", &r, "--max-cond", "0.5"]);
    run.expect_code(2, "check --max-cond 0.5 (below 1)");
    assert!(run.stderr.contains("--max-cond"), "{}", run.describe());

    // Headings from a result file applied to the plain formation.
    dir.run(&["check", &rect, "--headings", &r])
        .expect_code(0, "check rect --headings r.json");
}

#[test]
fn parallel_wheels_fail_the_check() {
    let dir = Scratch::new("parallel");
    let f = dir.write(
        "parallel.json",
        r#"{"modules": [
            {"x": 0.0, "y": 0.0, "heading": 0.0},
            {"x": 0.1, "y": 0.0, "heading": 0.0},
            {"x": 0.05, "y": 0.08660254037844387, "heading": 0.0}]}"#,
    );
    let run = dir.run(&["check", &f]);
    run.expect_code(1, "check parallel wheels");
    assert!(run.stdout.contains("FAIL"), "{}", run.describe());
    assert!(run.stdout.contains("rank 2"), "{}", run.describe());

    let run = dir.run(&["check", &f, "--format", "json"]);
    run.expect_code(1, "check parallel wheels --format json");
    let rows = run.json("check json");
    assert_eq!(rows[0]["verdict"].as_str(), Some("fail"));
    assert_eq!(rows[0]["rank"].as_u64(), Some(2));
    assert!(rows[0]["reason"].as_str().unwrap_or("").contains("rank"));

    // One failing file among passing ones: exit 1, a <failure> only for it.
    let good = dir.arg("good.json");
    dir.run(&[
        "optimize",
        &formation("triangle.json").display().to_string(),
        "--out",
        &good,
    ])
    .expect_code(0, "optimize triangle");
    let run = dir.run(&["check", &good, &f, "--format", "junit"]);
    run.expect_code(1, "check good + parallel --format junit");
    assert_eq!(run.stdout.matches("<testcase").count(), 2);
    assert_eq!(run.stdout.matches("<failure").count(), 1);
}

#[test]
fn check_with_headings_array() {
    let dir = Scratch::new("headings");
    let tri_path = formation("triangle.json");
    let tri = tri_path.display().to_string();

    // Without headings: bad input, saying what is missing.
    let run = dir.run(&["check", &tri]);
    run.expect_code(2, "check triangle without headings");
    assert!(
        run.stderr
            .contains(&format!("error: {tri}: field `modules`"))
            && run.stderr.contains("heading"),
        "{}",
        run.describe()
    );

    // Tangential headings θ_i = atan2(r_iy, r_ix) + π/2 are full rank (the triangle's optimum).
    let v = read_json(&tri_path);
    let centers: Vec<[f64; 2]> = v["modules"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| [num(m, "x"), num(m, "y")])
        .collect();
    let tangential: Vec<f64> = centered(&centers)
        .iter()
        .map(|p| p[1].atan2(p[0]) + PI / 2.0)
        .collect();
    let (f, _, smin) = objective(&centered(&centers), &tangential, R);
    assert!(
        smin > 1.0 && f.is_finite(),
        "test set-up: tangential must be full rank"
    );
    let list: Vec<String> = tangential.iter().map(|t| format!("{t}")).collect();
    let h = dir.write("h.json", &format!("[{}]\n", list.join(", ")));
    let run = dir.run(&["check", &tri, "--headings", &h]);
    run.expect_code(0, "check triangle --headings tangential");
    assert!(
        run.stdout.contains("PASS") && run.stdout.contains("rank 3"),
        "{}",
        run.describe()
    );

    // All-parallel headings given as an array: rank 2, exit 1.
    let zero = dir.write("zero.json", "[0.0, 0.0, 0.0]\n");
    let run = dir.run(&["check", &tri, "--headings", &zero]);
    run.expect_code(1, "check triangle --headings zeros");
    assert!(run.stdout.contains("FAIL"), "{}", run.describe());

    // Wrong length: bad input naming both counts.
    let short = dir.write("short.json", "[2.0944, 1.0472]\n");
    let run = dir.run(&["check", &tri, "--headings", &short]);
    run.expect_code(2, "check --headings with 2 of 3");
    assert!(
        run.stderr.contains("3 modules") && run.stderr.contains("2 headings"),
        "{}",
        run.describe()
    );
    let long = dir.write("long.json", "[1, 2, 3, 4]\n");
    dir.run(&["check", &tri, "--headings", &long])
        .expect_code(2, "check --headings with 4 of 3");

    // A non-number in the array names its index.
    let bad = dir.write("bad.json", "[1.0, \"x\", 2.0]\n");
    let run = dir.run(&["check", &tri, "--headings", &bad]);
    run.expect_code(2, "check --headings with a string");
    assert!(
        run.stderr.contains(&format!("error: {bad}: field `[1]`")),
        "{}",
        run.describe()
    );
    // A headings file that is not JSON.
    let garbage = dir.write("garbage.json", "[1.0, \n");
    let run = dir.run(&["check", &tri, "--headings", &garbage]);
    run.expect_code(2, "check --headings malformed");
    assert!(
        run.stderr.contains(&garbage) && run.stderr.contains("malformed JSON"),
        "{}",
        run.describe()
    );
}

// ---------------------------------------------------------------------------------------------
// 4. Determinism
// ---------------------------------------------------------------------------------------------

#[test]
fn same_seed_same_result_for_any_thread_count() {
    let dir = Scratch::new("determinism");
    let rect = formation("rectangle-2x3.json").display().to_string();
    let a = dir.arg("a.json");
    let b = dir.arg("b.json");
    let c = dir.arg("c.json");
    dir.run(&[
        "optimize",
        &rect,
        "--seed",
        "5",
        "--threads",
        "1",
        "--out",
        &a,
    ])
    .expect_code(0, "threads 1");
    dir.run(&[
        "optimize",
        &rect,
        "--seed",
        "5",
        "--threads",
        "2",
        "--out",
        &b,
    ])
    .expect_code(0, "threads 2");
    let ta = std::fs::read_to_string(&a).unwrap();
    let tb = std::fs::read_to_string(&b).unwrap();
    assert!(ta.contains("\"elapsed_s\""));
    assert_eq!(
        without_elapsed(&ta),
        without_elapsed(&tb),
        "byte-identical but for elapsed_s"
    );
    let mut va = read_json(Path::new(&a));
    let mut vb = read_json(Path::new(&b));
    for v in [&mut va, &mut vb] {
        let opt = v["optimization"].as_object_mut().unwrap();
        assert!(opt.remove("elapsed_s").is_some());
    }
    assert_eq!(va, vb);
    assert_eq!(va["optimization"]["seed"].as_u64(), Some(5));

    // Another seed: possibly other headings, but the same optimum.
    dir.run(&["optimize", &rect, "--seed", "987654321", "--out", &c])
        .expect_code(0, "seed 987654321");
    let vc = read_json(Path::new(&c));
    let (fa, fc) = (
        num(&va["optimization"], "objective"),
        num(&vc["optimization"], "objective"),
    );
    assert!((fa - fc).abs() < 1e-6, "seed 5: {fa}, seed 987654321: {fc}");
}

// ---------------------------------------------------------------------------------------------
// 5. stdin
// ---------------------------------------------------------------------------------------------

#[test]
fn optimize_reads_stdin() {
    let dir = Scratch::new("stdin");
    let text = std::fs::read(formation("triangle.json")).unwrap();
    let run = dir.run_stdin(&["optimize", "-"], &text);
    run.expect_code(0, "cat triangle.json | omniform optimize -");
    let v = run.json("optimize -");
    assert_eq!(v["name"].as_str(), Some("triangle"));
    assert!(num(&v["optimization"], "gap") < 1e-9);

    // Without a name the default is "stdin"; check reads stdin too.
    let unnamed = br#"{"modules": [{"x": 0.0, "y": 0.0, "heading": 2.0944},
        {"x": 0.1, "y": 0.0, "heading": 1.0472}, {"x": 0.05, "y": 0.08660254037844387, "heading": 0.0}]}"#;
    let run = dir.run_stdin(&["optimize", "-"], unnamed);
    run.expect_code(0, "optimize - (unnamed)");
    assert_eq!(run.json("optimize -")["name"].as_str(), Some("stdin"));
    let run = dir.run_stdin(&["check", "-"], unnamed);
    run.expect_code(0, "check -");
    assert!(run.stdout.contains("PASS"), "{}", run.describe());

    // Errors on stdin name `-` as the file.
    let run = dir.run_stdin(&["optimize", "-"], br#"{"modules": []}"#);
    run.expect_code(2, "optimize - (bad)");
    assert!(
        run.stderr.contains("error: -: field `modules`"),
        "{}",
        run.describe()
    );
}

// ---------------------------------------------------------------------------------------------
// 6. Plots
// ---------------------------------------------------------------------------------------------

#[test]
fn plots_are_written_whole_or_not_at_all() {
    let dir = Scratch::new("plot");
    let rect = formation("rectangle-2x3.json").display().to_string();
    let (svg, png, r) = (dir.arg("x.svg"), dir.arg("x.png"), dir.arg("r.json"));
    dir.run(&["optimize", &rect, "--plot", &svg, "--out", &r])
        .expect_code(0, "optimize --plot x.svg");
    let text = std::fs::read_to_string(&svg).expect("x.svg written");
    assert!(text.contains("<svg"), "not an SVG");
    dir.run(&["optimize", &rect, "--plot", &png])
        .expect_code(0, "optimize --plot x.png");
    let bytes = std::fs::read(&png).expect("x.png written");
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "PNG magic");

    // `plot` on a result and on a plain formation.
    let (svg2, png2) = (dir.arg("y.svg"), dir.arg("y.png"));
    dir.run(&["plot", &r, "--out", &svg2])
        .expect_code(0, "plot result svg");
    assert!(std::fs::read_to_string(&svg2).unwrap().contains("<svg"));
    dir.run(&["plot", &rect, "-o", &png2])
        .expect_code(0, "plot formation png");
    assert!(std::fs::read(&png2).unwrap().starts_with(b"\x89PNG"));
    let before = dir.entries();
    // `optimize --plot` also draws the energy check beside the figure (on the rectangle the two
    // cumulative-energy curves coincide within 1 %, so their energies go into the legend).
    let energy = std::fs::read_to_string(dir.path("x-energy.svg")).unwrap();
    assert!(energy.contains("energy rate at unit speed") && energy.contains("task E ="));
    assert!(std::fs::read(dir.path("x-energy.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
    assert_eq!(
        before,
        [
            "r.json",
            "x-energy.png",
            "x-energy.svg",
            "x.png",
            "x.svg",
            "y.png",
            "y.svg"
        ]
    );

    // Unsupported format: exit 2, the message says so, nothing written.
    let pdf = dir.arg("x.pdf");
    let run = dir.run(&["plot", &rect, "--out", &pdf]);
    run.expect_code(2, "plot --out x.pdf");
    assert!(run.stderr.contains(".svg or .png"), "{}", run.describe());
    assert_eq!(dir.entries(), before, "plot x.pdf wrote something");

    // optimize with a bad --plot fails before writing its result file.
    let r2 = dir.arg("r2.json");
    let run = dir.run(&["optimize", &rect, "--out", &r2, "--plot", &pdf]);
    run.expect_code(2, "optimize --plot x.pdf");
    assert_eq!(
        dir.entries(),
        before,
        "optimize --plot x.pdf wrote something"
    );

    // The target is a directory: the write fails, and no temporary file is left behind.
    let sub = Scratch::new("plot-blocked");
    std::fs::create_dir(sub.path("z.png")).unwrap();
    std::fs::create_dir(sub.path("z.svg")).unwrap();
    for target in ["z.png", "z.svg"] {
        let run = sub.run(&["plot", &rect, "--out", &sub.arg(target)]);
        run.expect_code(2, &format!("plot onto the directory {target}"));
        assert!(run.stderr.contains("cannot"), "{}", run.describe());
        assert_eq!(
            sub.entries(),
            ["z.png", "z.svg"],
            "temporary files left behind"
        );
        let inner = std::fs::read_dir(sub.path(target)).unwrap().count();
        assert_eq!(inner, 0, "wrote into the directory {target}");
    }
    // Missing output directory.
    let run = sub.run(&["plot", &rect, "--out", &sub.arg("no/such/dir/z.png")]);
    run.expect_code(2, "plot into a missing directory");
    assert_eq!(sub.entries(), ["z.png", "z.svg"]);
}

// ---------------------------------------------------------------------------------------------
// 7. ROS 2 parameters
// ---------------------------------------------------------------------------------------------

#[test]
fn ros_params_yaml() {
    let dir = Scratch::new("ros");
    let rect = formation("rectangle-2x3.json").display().to_string();
    let (w, r) = (dir.arg("w.yaml"), dir.arg("r.json"));
    dir.run(&["optimize", &rect, "--ros-params", &w, "--out", &r])
        .expect_code(0, "optimize --ros-params");
    let yaml = std::fs::read_to_string(&w).expect("w.yaml written");
    assert!(yaml.starts_with("omniform_structure:\n"), "{yaml}");
    for needle in [
        "ros__parameters:",
        "wheel_headings: [",
        "wheel_radius: 0.028",
    ] {
        assert!(yaml.contains(needle), "YAML lacks `{needle}`:\n{yaml}");
    }
    assert!(
        yaml.contains(r#"module_ids: ["m0", "m1", "m2", "m3", "m4", "m5"]"#),
        "{yaml}"
    );
    // The YAML headings are the result's headings.
    let line = yaml
        .lines()
        .find(|l| l.trim_start().starts_with("wheel_headings: ["))
        .unwrap();
    let inner = line
        .trim()
        .trim_start_matches("wheel_headings: [")
        .trim_end_matches(']');
    let yaml_h: Vec<f64> = inner
        .split(',')
        .map(|s| s.trim().parse().unwrap())
        .collect();
    let (_, result_h) = modules_of(&read_json(Path::new(&r)));
    assert_eq!(yaml_h, result_h);

    let w2 = dir.arg("w2.yaml");
    dir.run(&[
        "optimize",
        &rect,
        "--ros-params",
        &w2,
        "--ros-node",
        "omni_base",
    ])
    .expect_code(0, "optimize --ros-node");
    let yaml = std::fs::read_to_string(&w2).unwrap();
    assert!(
        yaml.starts_with("omni_base:\n  ros__parameters:\n"),
        "{yaml}"
    );
}

#[test]
fn one_canonical_value_per_heading_in_result_yaml_sweep_and_summary() {
    let dir = Scratch::new("canonical-headings");
    for name in ["chevron-faces.json", "rectangle-2x3.json"] {
        let f = formation(name).display().to_string();
        let (w, r, rows) = (dir.arg("w.yaml"), dir.arg("r.json"), dir.arg("rows.jsonl"));
        let run = dir.run(&["optimize", &f, "--ros-params", &w, "--out", &r]);
        run.expect_code(0, "optimize");
        let (_, result_h) = modules_of(&read_json(Path::new(&r)));
        for &h in &result_h {
            let near_0_or_pi = (h > 0.0 && h <= 1e-12) || (PI - h).abs() <= 1e-12;
            assert!(
                !near_0_or_pi && h.to_bits() != (-0.0f64).to_bits(),
                "{name}: {h:e}"
            );
        }
        let yaml = std::fs::read_to_string(&w).unwrap();
        let texts: Vec<String> = result_h.iter().map(|h| format!("{h:?}")).collect();
        assert!(
            yaml.contains(&format!("[{}]", texts.join(", "))),
            "{name}: {yaml}"
        );
        dir.run(&["sweep", &f, "--starts", "8", "--out", &rows])
            .expect_code(0, "sweep");
        let row: Value =
            serde_json::from_str(std::fs::read_to_string(&rows).unwrap().trim()).unwrap();
        let swept: Vec<f64> = row["headings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(swept, result_h, "{name}: sweep and optimize headings");
        let degs: Vec<String> = result_h
            .iter()
            .map(|h| format!("{:.2}", h.to_degrees()))
            .collect();
        assert!(
            run.stderr
                .contains(&format!("headings_deg [{}]", degs.join(", "))),
            "{}",
            run.describe()
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 8. Help, version, usage errors
// ---------------------------------------------------------------------------------------------

#[test]
fn help_version_and_usage_errors() {
    let dir = Scratch::new("usage");
    for args in [
        vec!["--help"],
        vec!["optimize", "--help"],
        vec!["check", "--help"],
        vec!["plot", "--help"],
        vec!["help", "optimize"],
    ] {
        let run = dir.run(&args);
        run.expect_code(0, &args.join(" "));
        assert!(
            run.stdout.contains("Examples"),
            "{}: {}",
            args.join(" "),
            run.describe()
        );
        assert!(
            run.stdout.contains("Exit status"),
            "{}: {}",
            args.join(" "),
            run.describe()
        );
    }
    let run = dir.run(&["--version"]);
    run.expect_code(0, "--version");
    assert!(run.stdout.starts_with("omniform "), "{}", run.describe());

    let tri = formation("triangle.json").display().to_string();
    for args in [
        vec![],
        vec!["frobnicate"],
        vec!["--frobnicate"],
        vec!["optimize", &tri, "--bogus"],
        vec!["optimize"],
        vec!["check"],
        vec!["plot", &tri],
        vec!["optimize", &tri, "--solver", "simplex"],
        vec!["optimize", &tri, "--seed", "-1"],
        vec!["optimize", &tri, "--starts", "0"],
        vec!["optimize", &tri, "--threads", "many"],
        vec!["check", &tri, "--format", "xml"],
    ] {
        let run = dir.run(&args);
        run.expect_code(2, &format!("omniform {}", args.join(" ")));
        assert!(
            run.stderr.contains("error") || run.stderr.contains("Usage"),
            "{}",
            run.describe()
        );
    }
    assert!(
        dir.entries().is_empty(),
        "usage errors wrote files: {:?}",
        dir.entries()
    );
}
