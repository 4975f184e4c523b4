//! Hostile and extreme inputs through the command line (issue 12): near-singular headings, far
//! origins, module order, physical ranges, file names in errors, CSV and JUnit round trips, and
//! result files that never overwrite each other.
//!
//! Every test runs the built binary in its own temporary directory (tests/common).

use std::collections::HashMap;

use serde_json::{json, Value};

mod common;
use common::{formation_arg, Scratch};

/// A line of four modules 0.1 m apart with the given headings (radians).
fn line_with_headings(headings: [f64; 4]) -> String {
    let modules: Vec<Value> = headings
        .iter()
        .enumerate()
        .map(|(i, h)| json!({"id": format!("m{i}"), "x": 0.1 * i as f64, "y": 0.0, "heading": h}))
        .collect();
    json!({"name": "line-4-near-singular", "modules": modules}).to_string()
}

/// A 3×4 grid (0.1 m pitch) whose structure origin is 21 m away (75 structure radii, inside the
/// accepted range), modules listed in `order`.
fn far_grid(order: &[usize]) -> String {
    let modules: Vec<Value> = order
        .iter()
        .map(|&k| json!({"id": format!("g{k}"), "x": 0.1 * (k % 4) as f64, "y": 0.1 * (k / 4) as f64}))
        .collect();
    json!({"name": "far-grid", "origin": [15.0, 15.0], "modules": modules}).to_string()
}

/// Headings by module id of a result file.
fn headings_by_id(result: &Value) -> HashMap<String, u64> {
    result["modules"]
        .as_array()
        .expect("modules")
        .iter()
        .map(|m| {
            let h = m["heading"].as_f64().expect("heading");
            (m["id"].as_str().expect("id").to_string(), h.to_bits())
        })
        .collect()
}

#[test]
fn near_singular_headings_are_refused_by_simulate_with_their_cond() {
    let s = Scratch::new("near-singular-simulate");
    let file = s.write(
        "near.json",
        &line_with_headings([0.3, 0.300000001, 0.3, 0.300000003]),
    );
    let run = s.run(&["simulate", &file, "--trajectory", "figure8"]);
    run.expect_code(2, "simulate on near-singular headings");
    assert!(
        run.stderr.contains("near.json") && run.stderr.contains("cond(M) = 1.195e9"),
        "the error names the file and cond:\n{}",
        run.describe()
    );
    // Inside the limit (cond ≈ 4e5) the run is accepted and its bound holds on every path.
    let file = s.write(
        "ill.json",
        &line_with_headings([0.3, 0.300003, 0.3, 0.300009]),
    );
    for path in ["figure8", "line", "circle"] {
        let run = s.run(&["simulate", &file, "--trajectory", path]);
        run.expect_code(0, path);
        assert_eq!(run.json(path)["bound_holds"], json!(true), "{path}");
    }
}

#[test]
fn module_order_never_changes_the_optimum_even_with_a_far_origin() {
    let s = Scratch::new("far-origin-order");
    let sorted: Vec<usize> = (0..12).collect();
    let shuffled = [7, 2, 11, 0, 5, 9, 1, 4, 10, 3, 8, 6];
    let mut results = Vec::new();
    for (name, order) in [
        ("sorted.json", &sorted[..]),
        ("shuffled.json", &shuffled[..]),
    ] {
        let file = s.write(name, &far_grid(order));
        let run = s.run(&["optimize", &file, "--starts", "2", "--threads", "1"]);
        run.expect_code(0, name);
        results.push(run.json(name));
    }
    let (a, b) = (&results[0], &results[1]);
    assert_eq!(
        a["optimization"]["objective"], b["optimization"]["objective"],
        "the objective depends on the module order"
    );
    assert_eq!(
        headings_by_id(a),
        headings_by_id(b),
        "headings by module id differ"
    );
}

/// A triangle of docked modules with the given top-level fields merged in.
fn triangle_with(fields: Value, d: f64) -> String {
    let mut f = json!({"modules": [
        {"x": 0.0, "y": 0.0}, {"x": d, "y": 0.0}, {"x": 0.5 * d, "y": 0.8660254037844386 * d}
    ]});
    for (k, v) in fields.as_object().expect("object") {
        f[k] = v.clone();
    }
    f.to_string()
}

#[test]
fn numbers_outside_the_physical_ranges_are_rejected_naming_file_and_field() {
    let s = Scratch::new("physical-ranges");
    let cases = [
        (
            "tiny-d.json",
            triangle_with(json!({"module_diameter": 1e-151}), 1e-151),
            "module_diameter",
        ),
        (
            "huge-d.json",
            triangle_with(json!({"module_diameter": 1e299}), 1e299),
            "module_diameter",
        ),
        (
            "tiny-r.json",
            triangle_with(json!({"wheel_radius": 1e-151}), 0.1),
            "wheel_radius",
        ),
        (
            "wide-r.json",
            triangle_with(json!({"wheel_radius": 0.06}), 0.1),
            "wheel_radius",
        ),
        (
            "far-origin.json",
            triangle_with(json!({"origin": [1e308, 0.0]}), 0.1),
            "origin",
        ),
        (
            "km-origin.json",
            far_grid(&[0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11])
                .replace("[15.0,15.0]", "[1000.0,1000.0]"),
            "origin",
        ),
        (
            "far-module.json",
            triangle_with(json!({}), 0.1)
                .replace("{\"x\":0.0,\"y\":0.0}", "{\"x\":1e300,\"y\":0.0}"),
            "modules[0].x",
        ),
    ];
    for (name, text, field) in &cases {
        let file = s.write(name, text);
        for (args, code) in [
            (vec!["optimize", &file], 2),
            (vec!["optimize", &file, "--energy-check", "none"], 2),
            (vec!["plot", &file, "--out", "p.svg"], 2),
            // A sweep reports a bad file, counts it as failed (exit 1) and writes no row for it.
            (vec!["sweep", &file], 1),
        ] {
            let run = s.run(&args);
            run.expect_code(code, &format!("{args:?}"));
            assert!(
                run.stderr.contains(name) && run.stderr.contains(&format!("`{field}`")),
                "{args:?}: the error names {name} and `{field}`:\n{}",
                run.describe()
            );
            assert!(
                !run.stdout.contains("null") && !run.stdout.contains("inf"),
                "{}",
                run.describe()
            );
        }
    }
}

#[test]
fn the_dynamic_energy_check_builds_its_model_at_the_files_module_size() {
    // A 0.2 m module is accepted by the file format; the dynamic energy check once built its
    // bodies at the paper's 0.1 m, found no docks and failed. It must size them from the file.
    let s = Scratch::new("energy-check-module-size");
    let file = s.write(
        "wide.json",
        &triangle_with(json!({"module_diameter": 0.2}), 0.2),
    );
    let run = s.run(&["optimize", &file, "--energy-check", "dynamic"]);
    run.expect_code(0, "dynamic energy check of a 0.2 m module");
    let check = &run.json("result")["energy_check"];
    assert_eq!(check["mode"], "dynamic", "{check}");
    assert!(
        check["electrical_energy_j"].as_f64().unwrap() > 0.0,
        "{check}"
    );
}

/// Names that break naive CSV, JSON Lines and XML writers.
const HOSTILE_NAMES: [&str; 8] = [
    "line\n",
    "say \"hi\"",
    "a,b,c",
    "\r\nquoted,\"both\"\n",
    "ünïcødé 形 🚀",
    " padded ",
    "",
    "x\n3,1,2,3,4,5,6,7,3,0.1 0.2,5,0.0\n",
];

fn hostile_rows() -> Vec<omniform::sweep::row::SweepRow> {
    HOSTILE_NAMES
        .iter()
        .enumerate()
        .map(|(k, name)| omniform::sweep::row::SweepRow {
            name: name.to_string(),
            n: 3 + k,
            objective: 1925.5 + k as f64,
            cond: 12.25,
            sigma_max: 43.7,
            sigma_min: 3.57,
            lower_bound: 1925.5,
            gap: k as f64 * 1e-3,
            rank: 3,
            headings: vec![0.5, 1.5e-300, 3.0],
            evaluations: 100 + k as u64,
            elapsed_s: 0.25,
            certificate: None,
        })
        .collect()
}

#[test]
fn sweep_rows_with_hostile_names_survive_a_cut_anywhere() {
    use omniform::sweep::row::{csv_header, Format};
    use omniform::sweep::run::read_rows;
    let s = Scratch::new("csv-cut-anywhere");
    let rows = hostile_rows();
    for format in [Format::Csv, Format::Jsonl] {
        let mut full = if format == Format::Csv {
            csv_header()
        } else {
            String::new()
        };
        for r in &rows {
            full.push_str(&r.line(format));
        }
        let path = s.path("rows.out");
        std::fs::write(&path, &full).unwrap();
        assert_eq!(
            read_rows(&path, format, false).unwrap().rows,
            rows,
            "{format:?} round trip"
        );
        // Every cut for the truncation; the resume step on every third (file writes dominate).
        for cut in 0..=full.len() {
            std::fs::write(&path, &full.as_bytes()[..cut]).unwrap();
            let got = read_rows(&path, format, true)
                .unwrap_or_else(|e| panic!("{format:?} cut at byte {cut}: {e}"))
                .rows;
            assert_eq!(
                got[..],
                rows[..got.len()],
                "{format:?} cut at {cut}: not a prefix"
            );
            // Resume: append what is missing; the file then holds every row exactly once.
            let mut text = std::fs::read_to_string(&path).unwrap();
            assert!(
                full.starts_with(&text),
                "{format:?} cut at {cut}: truncated off a boundary"
            );
            if cut % 3 != 0 {
                continue;
            }
            if format == Format::Csv && !text.starts_with("name,") {
                text = csv_header() + &text;
            }
            for r in &rows[got.len()..] {
                text.push_str(&r.line(format));
            }
            std::fs::write(&path, &text).unwrap();
            let resumed = read_rows(&path, format, false).unwrap().rows;
            assert_eq!(
                resumed, rows,
                "{format:?} cut at {cut}: resume lost or duplicated rows"
            );
        }
    }
}

#[test]
fn sweep_resumes_a_csv_whose_formation_name_holds_a_newline() {
    let s = Scratch::new("csv-newline-name");
    let file = s.write("nl.json", &triangle_with(json!({"name": "line\n"}), 0.1));
    s.run(&["sweep", &file, "--out", "nl.csv"])
        .expect_code(0, "first run");
    let first = std::fs::read_to_string(s.path("nl.csv")).unwrap();
    let run = s.run(&["sweep", &file, "--out", "nl.csv", "--resume"]);
    run.expect_code(0, "resume an undamaged output");
    assert!(
        run.stderr.contains("1 rows already there"),
        "{}",
        run.describe()
    );
    assert_eq!(std::fs::read_to_string(s.path("nl.csv")).unwrap(), first);
}

#[test]
fn sweep_results_never_overwrite_each_other() {
    let s = Scratch::new("results-distinct");
    let formations = common::crate_path("formations").display().to_string();
    let run = s.run(&[
        "sweep",
        &formations,
        "ring:n=3..12",
        "--out",
        "all.jsonl",
        "--results",
        "res",
    ]);
    run.expect_code(0, "sweep formations/ and rings");
    let rows = std::fs::read_to_string(s.path("all.jsonl"))
        .unwrap()
        .lines()
        .count();
    let files = std::fs::read_dir(s.path("res")).unwrap().count();
    assert_eq!((rows, files), (19, 19), "one result file per row");
    // Both ring-12 results are there, under distinct names.
    for name in ["ring-12.result.json", "ring-12-2.result.json"] {
        let text = std::fs::read_to_string(s.path("res").join(name)).unwrap();
        let v: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["name"], json!("ring-12"), "{name}");
    }
}

/// Parses `xml` with a strict XML 1.0 parser and returns the testcase elements' attributes.
fn junit_cases(xml: &str) -> Vec<(String, String, bool)> {
    let doc = roxmltree::Document::parse(xml)
        .unwrap_or_else(|e| panic!("not well-formed XML ({e}):\n{xml}"));
    doc.descendants()
        .filter(|n| n.has_tag_name("testcase"))
        .map(|n| {
            let near = n
                .descendants()
                .find(|p| {
                    p.has_tag_name("property") && p.attribute("name") == Some("near_singular")
                })
                .and_then(|p| p.attribute("value"))
                .expect("near_singular property");
            (
                n.attribute("name").expect("name").to_string(),
                n.attribute("file").expect("file").to_string(),
                near == "true",
            )
        })
        .collect()
}

#[test]
fn junit_is_well_formed_for_any_name() {
    let s = Scratch::new("junit-any-name");
    let names = [
        "\u{fffe}",
        "nul\u{0}byte",
        "ctl\u{1}\u{1f}",
        "<&>\"'",
        "tab\tnew\nline",
        "ünï 形",
    ];
    let mut files = Vec::new();
    for (k, name) in names.iter().enumerate() {
        let text = json!({"name": name, "modules": [
            {"x": 0.0, "y": 0.0, "heading": 0.5},
            {"x": 0.1, "y": 0.0, "heading": 2.6},
            {"x": 0.05, "y": 0.08660254037844387, "heading": 1.6}
        ]})
        .to_string();
        files.push(s.write(&format!("n{k}.json"), &text));
    }
    let mut args = vec!["check", "--format", "junit"];
    args.extend(files.iter().map(String::as_str));
    let run = s.run(&args);
    run.expect_code(0, "check --format junit");
    let cases = junit_cases(&run.stdout);
    assert_eq!(cases.len(), names.len());
    for ((name, file, _), want) in cases.iter().zip(names) {
        assert!(file.ends_with(".json"), "{file}");
        // Allowed characters survive exactly; forbidden ones become U+FFFD.
        let expect: String = want
            .chars()
            .map(|c| match c {
                '\t' | '\n' | '\r' => c,
                '\u{0}'..='\u{1f}' | '\u{fffe}' | '\u{ffff}' => '\u{fffd}',
                c => c,
            })
            .collect();
        assert_eq!(name, &expect);
    }
}

#[test]
fn near_singular_headings_are_flagged_in_text_json_and_junit() {
    let s = Scratch::new("near-singular-check");
    let headings = s.write("headings.json", "[2.618, 0.524, 4.712]");
    let tri = formation_arg("triangle.json");
    let base = ["check", tri.as_str(), "--headings", headings.as_str()];
    let text = s.run(&base);
    text.expect_code(0, "rank is still the failure rule");
    assert!(
        text.stdout
            .contains("warning: near-singular M: cond 31091.8315")
            && text.stdout.contains("the optimum's cond is 12.2474"),
        "{}",
        text.describe()
    );
    let json_run = s.run(&[&base[..], &["--format", "json"]].concat());
    json_run.expect_code(0, "json");
    let v = json_run.json("json");
    assert_eq!(v[0]["near_singular"], json!(true));
    assert!(v[0]["warning"].as_str().unwrap().contains("12.2474"));
    let junit = s.run(&[&base[..], &["--format", "junit"]].concat());
    junit.expect_code(0, "junit");
    assert!(junit_cases(&junit.stdout)[0].2, "near_singular property");
    assert!(junit.stdout.contains("<system-err>warning: near-singular"));
    // The optimum itself is not flagged.
    let opt = s.run(&[
        "optimize",
        &tri,
        "--out",
        "tri.result.json",
        "--energy-check",
        "none",
    ]);
    opt.expect_code(0, "optimize");
    let ok = s.run(&["check", &s.arg("tri.result.json"), "--format", "json"]);
    ok.expect_code(0, "check the optimum");
    assert_eq!(ok.json("optimum")[0]["near_singular"], json!(false));
}

/// A deterministic pseudo-random stream in [0, 1) (SplitMix64), so the test needs no RNG crate.
fn unit_stream(mut state: u64) -> impl FnMut() -> f64 {
    move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn grid_hash_validation_matches_the_all_pairs_reference() {
    use omniform::formation::{infer_docks, infer_docks_brute_force, Module};
    let d = 0.1;
    for seed in 0..200u64 {
        let mut u = unit_stream(seed);
        let n = 3 + (u() * 60.0) as usize;
        let side = 2.0 + u() * 8.0;
        // Lattice points jittered by up to ±1.5 % of d: docks at the tolerance edge, some overlaps.
        let jitter = if seed % 4 == 0 { 0.03 } else { 0.015 };
        let modules: Vec<Module> = (0..n)
            .map(|k| Module {
                id: format!("m{k}"),
                x: d * ((u() * side).floor() + jitter * (u() - 0.5)) - 0.3,
                y: d * ((u() * side).floor() + jitter * (u() - 0.5)) - 0.3,
                heading: None,
            })
            .collect();
        let dist =
            |i: usize, j: usize| (modules[i].x - modules[j].x).hypot(modules[i].y - modules[j].y);
        assert_eq!(
            infer_docks(&modules, d),
            infer_docks_brute_force(&modules, d),
            "seed {seed}"
        );
        // The overlap error names the first overlapping pair (i, j) in lexicographic order.
        let first = (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
            .find(|&(i, j)| dist(i, j) < d - 0.01 * d);
        let file = json!({"docks": [], "modules": modules.iter().map(|m| json!({"id": m.id, "x": m.x, "y": m.y})).collect::<Vec<_>>()});
        let got = omniform::Formation::from_json_str(&file.to_string(), "r.json", "r");
        match (first, got) {
            (Some((i, j)), Err(e)) => {
                let msg = e.to_string();
                assert!(
                    msg.contains(&format!("`modules[{j}]`"))
                        && msg.contains(&format!("overlaps \"m{i}\"")),
                    "seed {seed}: {msg}, want pair ({i}, {j})"
                );
            }
            (None, Err(e)) => assert!(!e.to_string().contains("overlaps"), "seed {seed}: {e}"),
            (Some(p), Ok(_)) => panic!("seed {seed}: overlap {p:?} not reported"),
            (None, Ok(_)) => {}
        }
    }
}
