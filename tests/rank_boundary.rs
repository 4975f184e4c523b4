//! The rank rule of `omniform check` at its boundary, through every output format.
//!
//! Each case is a column of n docked modules on the y axis (centred on the origin) with headings
//! δ·q_i, q_i = 3(2i − n + 1)² − (n² − 1). For tiny δ the columns of M, (1/R)[1, δq, −y], are
//! exactly orthogonal, so σ_min/σ_max = δ‖q‖ / max(√n, ‖y‖) is whatever δ makes it: the tests put
//! it at cond 1e7 and 1e12, at twice and at half the tolerance max(n, 3)·ε, and at 0 (parallel
//! wheels), and read the verdict from the text, JSON and JUnit reports.

mod common;

use common::Scratch;
use serde_json::{json, Value};

/// Module counts covered.
const COUNTS: [usize; 3] = [3, 5, 12];

/// One case: a file stem, σ_min/σ_max, and whether `check` must pass it.
struct Case {
    stem: String,
    ratio: f64,
    full_rank: bool,
}

fn cases(n: usize) -> Vec<Case> {
    let tol = n.max(3) as f64 * f64::EPSILON;
    [
        ("cond-1e7", 1e-7, true),
        ("cond-1e12", 1e-12, true),
        ("twice-tol", 2.0 * tol, true),
        ("half-tol", 0.5 * tol, false),
        ("parallel", 0.0, false),
    ]
    .into_iter()
    .map(|(what, ratio, full_rank)| Case {
        stem: format!("n{n}-{what}"),
        ratio,
        full_rank,
    })
    .collect()
}

/// The formation JSON of the column of `n` modules with σ_min/σ_max = `ratio`.
fn column_formation(name: &str, n: usize, ratio: f64) -> Value {
    let offsets: Vec<f64> = (0..n).map(|i| (2 * i) as f64 - (n - 1) as f64).collect();
    let q: Vec<f64> = offsets
        .iter()
        .map(|k| 3.0 * k * k - (n * n - 1) as f64)
        .collect();
    let norm_q = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    let norm_y = offsets.iter().map(|k| (0.05 * k) * (0.05 * k)).sum::<f64>();
    let delta = ratio * (n as f64).sqrt().max(norm_y.sqrt()) / norm_q;
    let modules: Vec<Value> = offsets
        .iter()
        .zip(&q)
        .enumerate()
        .map(|(i, (k, q))| json!({"id": format!("m{i}"), "x": 0.0, "y": 0.05 * k, "heading": delta * q}))
        .collect();
    json!({"name": name, "origin": [0.0, 0.0], "modules": modules})
}

/// Writes every case for every n; returns (path, case) pairs in order.
fn write_cases(dir: &Scratch) -> Vec<(String, Case)> {
    let mut out = Vec::new();
    for n in COUNTS {
        for case in cases(n) {
            let text = column_formation(&case.stem, n, case.ratio).to_string();
            out.push((dir.write(&format!("{}.json", case.stem), &text), case));
        }
    }
    out
}

fn check(dir: &Scratch, files: &[(String, Case)], format: &str) -> common::Run {
    let mut args = vec!["check", "--format", format];
    args.extend(files.iter().map(|(p, _)| p.as_str()));
    let run = dir.run(&args);
    run.expect_code(1, &format!("check --format {format}"));
    run
}

#[test]
fn json_reports_rank_three_above_the_tolerance_and_two_below() {
    let dir = Scratch::new("rank-json");
    let files = write_cases(&dir);
    let rows = check(&dir, &files, "json").json("check --format json");
    let rows = rows.as_array().expect("an array of rows");
    assert_eq!(rows.len(), files.len());
    for (row, (_, case)) in rows.iter().zip(&files) {
        let what = &case.stem;
        assert_eq!(row["name"], json!(what));
        let (rank, verdict) = if case.full_rank {
            (3, "pass")
        } else {
            (2, "fail")
        };
        assert_eq!(row["rank"], json!(rank), "{what}: {row}");
        assert_eq!(row["verdict"], json!(verdict), "{what}: {row}");
        let (smin, smax) = (row["sigma_min"].as_f64(), row["sigma_max"].as_f64());
        let (smin, smax) = (smin.unwrap(), smax.unwrap());
        assert!(
            (smin - case.ratio * smax).abs() <= 0.25 * f64::EPSILON * smax,
            "{what}: σ_min {smin:e}, σ_max {smax}"
        );
        if case.full_rank {
            let cond = row["cond"].as_f64().expect("finite cond");
            // The σ_min bound above, relative: within 0.25·ε/ratio (+ rounding) of 1/ratio.
            let slack = 0.3 * f64::EPSILON / case.ratio + 1e-12;
            assert!(
                (cond * case.ratio - 1.0).abs() < slack,
                "{what}: cond {cond:e}"
            );
            assert!(
                (cond - smax / smin).abs() <= 1e-12 * cond,
                "{what}: cond {cond:e}"
            );
            assert!(row["objective"].as_f64().is_some() && row["reason"].is_null());
        } else {
            assert!(
                row["cond"].is_null() && row["objective"].is_null(),
                "{what}"
            );
            let reason = row["reason"].as_str().expect("a reason");
            assert!(reason.contains("rank 2 < 3"), "{what}: {reason}");
        }
    }
}

#[test]
fn text_and_junit_give_the_same_verdicts() {
    let dir = Scratch::new("rank-text");
    let files = write_cases(&dir);
    let text = check(&dir, &files, "text").stdout;
    // Full-rank rows here are all near-singular, so each is followed by its warning line.
    let (warnings, lines): (Vec<&str>, Vec<&str>) = text
        .lines()
        .partition(|l| l.contains(": warning: near-singular M"));
    assert_eq!(lines.len(), files.len(), "{text}");
    let full_rank = files.iter().filter(|(_, case)| case.full_rank).count();
    assert_eq!(warnings.len(), full_rank, "{text}");
    for (line, (path, case)) in lines.iter().zip(&files) {
        let want = if case.full_rank {
            format!("{path}: PASS (n = ")
        } else {
            format!("{path}: FAIL (n = ")
        };
        assert!(line.starts_with(&want), "{}: {line}", case.stem);
        let rank = if case.full_rank { "rank 3," } else { "rank 2," };
        assert!(line.contains(rank), "{}: {line}", case.stem);
    }
    let xml = check(&dir, &files, "junit").stdout;
    let failing = files.iter().filter(|(_, c)| !c.full_rank).count();
    assert!(xml.contains(&format!("tests=\"{}\" failures=\"{failing}\"", files.len())));
    let cases: Vec<&str> = xml.split("<testcase ").skip(1).collect();
    assert_eq!(cases.len(), files.len());
    for (xml_case, (_, case)) in cases.iter().zip(&files) {
        assert!(xml_case.contains(&format!("name=\"{}\"", case.stem)));
        let rank = if case.full_rank { "rank=3 " } else { "rank=2 " };
        assert!(xml_case.contains(rank), "{}: {xml_case}", case.stem);
        assert_eq!(
            xml_case.contains("<failure"),
            !case.full_rank,
            "{}",
            case.stem
        );
    }
}

#[test]
fn only_full_rank_files_exit_zero() {
    let dir = Scratch::new("rank-pass");
    let files: Vec<(String, Case)> = write_cases(&dir)
        .into_iter()
        .filter(|(_, c)| c.full_rank)
        .collect();
    let mut args = vec!["check", "--format", "json"];
    args.extend(files.iter().map(|(p, _)| p.as_str()));
    let run = dir.run(&args);
    run.expect_code(0, "check of the full-rank cases");
    let rows = run.json("check --format json");
    assert_eq!(rows.as_array().map(Vec::len), Some(files.len()));
}
