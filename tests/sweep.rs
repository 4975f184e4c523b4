//! `omniform sweep` end to end, running the real binary.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_omniform"))
}

fn temp_dir(tag: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "omniform-sweep-{tag}-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn sweep(args: &[&str]) -> Output {
    bin().arg("sweep").args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Data lines of a CSV output (header checked and dropped).
fn rows(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.ends_with('\n'), "output must end in a newline");
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "name,n,objective,cond,sigma_max,sigma_min,lower_bound,gap,rank,headings,evaluations,elapsed_s"
    );
    lines.map(str::to_string).collect()
}

/// A row without its last column (elapsed_s, which is measured).
fn without_elapsed(row: &str) -> String {
    row.rsplit_once(',').unwrap().0.to_string()
}

fn names(rows: &[String]) -> Vec<String> {
    rows.iter()
        .map(|r| r.split(',').next().unwrap().to_string())
        .collect()
}

#[test]
fn polyhex_counts_and_names() {
    let dir = temp_dir("polyhex");
    let out = dir.join("ph.csv");
    let o = sweep(&[
        "polyhex:n=3..5",
        "--starts",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = rows(&out);
    assert_eq!(r.len(), 3 + 7 + 22);
    let n = names(&r);
    assert_eq!(n[0], "polyhex-3-0001");
    assert_eq!(n[31], "polyhex-5-0022");
    assert_eq!(n.iter().collect::<HashSet<_>>().len(), n.len());
    assert!(stderr(&o).contains("32 formations optimized, 0 failed"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn rings_are_certified_and_jsonl_summary_results() {
    let dir = temp_dir("ring");
    let out = dir.join("ring.jsonl");
    let summary = dir.join("summary.json");
    let results = dir.join("results");
    let o = sweep(&[
        "ring:n=3..6",
        "--starts",
        "4",
        "--out",
        out.to_str().unwrap(),
        "--summary",
        summary.to_str().unwrap(),
        "--results",
        results.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4);
    for (i, v) in lines.iter().enumerate() {
        assert_eq!(v["name"], format!("ring-{}", i + 3));
        assert_eq!(v["n"], i + 3);
        assert!(v["gap"].as_f64().unwrap() < 1e-9, "{v}");
        assert_eq!(v["headings"].as_array().unwrap().len(), i + 3);
        assert_eq!(v["rank"], 3);
        assert!(results.join(format!("ring-{}.result.json", i + 3)).exists());
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert_eq!(s["formations"], 4);
    assert_eq!(s["failed"], 0);
    assert_eq!(s["per_n"].as_array().unwrap().len(), 4);
    assert_eq!(s["per_n"][0]["best"]["name"], "ring-3");
    // A result file is a formation file `check` accepts.
    let c = bin()
        .arg("check")
        .arg(results.join("ring-6.result.json"))
        .output()
        .unwrap();
    assert!(c.status.success(), "{}", stderr(&c));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn same_rows_for_any_thread_count() {
    let dir = temp_dir("threads");
    let mut all = Vec::new();
    for t in ["1", "2"] {
        let out = dir.join(format!("t{t}.csv"));
        let o = sweep(&[
            "polyomino:n=3..5",
            "grid:2x3",
            "--starts",
            "2",
            "--threads",
            t,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        all.push(
            rows(&out)
                .iter()
                .map(|r| without_elapsed(r))
                .collect::<Vec<_>>(),
        );
    }
    assert_eq!(all[0].len(), 2 + 5 + 12 + 1);
    assert_eq!(all[0], all[1]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn resume_after_a_partial_line_loses_and_duplicates_nothing() {
    let dir = temp_dir("resume");
    let full = dir.join("full.csv");
    let part = dir.join("part.csv");
    let args = ["polyhex:n=3..5", "--starts", "2"];
    let o = sweep(&[&args[..], &["--out", full.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let full_rows = rows(&full);
    // Keep the header, 10 rows and half of the 11th: a run killed mid-write.
    let text = std::fs::read_to_string(&full).unwrap();
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let mut cut: String = lines[..11].concat();
    cut.push_str(&lines[11][..lines[11].len() / 2]);
    std::fs::write(&part, &cut).unwrap();
    let o = sweep(&[&args[..], &["--out", part.to_str().unwrap(), "--resume"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let resumed = rows(&part);
    let got: Vec<String> = names(&resumed);
    assert_eq!(got.len(), full_rows.len(), "no duplicates, nothing lost");
    assert_eq!(
        got.iter().collect::<HashSet<_>>(),
        names(&full_rows).iter().collect::<HashSet<_>>()
    );
    let a: Vec<String> = resumed.iter().map(|r| without_elapsed(r)).collect();
    let b: Vec<String> = full_rows.iter().map(|r| without_elapsed(r)).collect();
    assert_eq!(a, b, "resumed rows equal the full run's, in order");
    // Resuming a complete file adds nothing.
    let o = sweep(&[&args[..], &["--out", part.to_str().unwrap(), "--resume"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(rows(&part).len(), full_rows.len());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn shards_cover_the_sweep_and_merge_back() {
    let dir = temp_dir("shard");
    let spec = ["polyhex:n=3..5", "ring:n=3..4", "--starts", "2"];
    let full = dir.join("full.csv");
    let o = sweep(&[&spec[..], &["--out", full.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let mut union = Vec::new();
    let mut shard_files = Vec::new();
    for k in ["1/2", "2/2"] {
        let out = dir.join(format!("shard{}.csv", &k[..1]));
        let o = sweep(&[&spec[..], &["--shard", k, "--out", out.to_str().unwrap()]].concat());
        assert!(o.status.success(), "{}", stderr(&o));
        let r = rows(&out);
        assert!(!r.is_empty());
        union.extend(names(&r));
        shard_files.push(out);
    }
    let full_rows = rows(&full);
    let mut sorted = union.clone();
    sorted.sort();
    let mut want = names(&full_rows);
    want.sort();
    assert_eq!(sorted, want, "the shards partition the full sweep");
    // --merge puts the rows back in input order.
    let merged = dir.join("merged.csv");
    let mut a: Vec<&str> = spec.to_vec();
    a.push("--merge");
    for f in &shard_files {
        a.push(f.to_str().unwrap());
    }
    a.extend(["--out", merged.to_str().unwrap()]);
    let o = sweep(&a);
    assert!(o.status.success(), "{}", stderr(&o));
    let m: Vec<String> = rows(&merged).iter().map(|r| without_elapsed(r)).collect();
    let f: Vec<String> = full_rows.iter().map(|r| without_elapsed(r)).collect();
    assert_eq!(m, f);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn usage_errors_exit_2() {
    for args in [
        &["ring:n=2..5"][..],
        &["wheel:n=3"],
        &["polyhex:n=abc"],
        &["grid:1x2"],
        &["ring:n=3", "--shard", "0/2"],
        &["ring:n=3", "--shard", "3/2"],
        &["ring:n=3", "--shard", "x"],
        &["ring:n=3", "--out", "x.txt"],
        &["ring:n=3", "--resume"],
        &["/no/such/file.json"],
    ] {
        let o = sweep(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("error"), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn a_bad_file_in_a_directory_does_not_stop_the_sweep() {
    let dir = temp_dir("baddir");
    let input = dir.join("in");
    std::fs::create_dir_all(input.join("sub")).unwrap();
    let tri = r#"{"name": "tri", "modules": [{"x": 0, "y": 0}, {"x": 0.1, "y": 0}, {"x": 0.05, "y": 0.08660254037844387}]}"#;
    let row3 = r#"{"name": "row3", "modules": [{"x": 0, "y": 0}, {"x": 0.1, "y": 0}, {"x": 0.2, "y": 0}]}"#;
    std::fs::write(input.join("a-tri.json"), tri).unwrap();
    std::fs::write(input.join("b-bad.json"), r#"{"modules": [{"x": 0}]}"#).unwrap();
    std::fs::write(input.join("sub").join("c-row.json"), row3).unwrap();
    std::fs::write(input.join("notes.txt"), "not a formation").unwrap();
    let out = dir.join("out.csv");
    let summary = dir.join("s.json");
    let o = sweep(&[
        input.to_str().unwrap(),
        "--starts",
        "2",
        "--out",
        out.to_str().unwrap(),
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("b-bad.json"), "{err}");
    assert!(err.contains("1 failed"), "{err}");
    assert_eq!(names(&rows(&out)), ["tri", "row3"]);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert_eq!(s["failed"], 1);
    assert!(s["failures"][0]["file"]
        .as_str()
        .unwrap()
        .ends_with("b-bad.json"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn plot_is_written() {
    let dir = temp_dir("plot");
    let svg = dir.join("sweep.svg");
    let o = sweep(&[
        "polyhex:n=3..4",
        "--starts",
        "2",
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("<svg") && text.contains("best per n"));
    let best = std::fs::read_to_string(dir.join("sweep-best.svg")).unwrap();
    assert!(best.contains("polyhex-4-"), "one panel per n");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// (name, objective) of every row of `tests/data/sweep-reference.csv`.
fn reference_objectives() -> Vec<(String, f64)> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/sweep-reference.csv");
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && *l != "name,objective")
        .map(|l| {
            let (name, f) = l.split_once(',').unwrap();
            (name.to_string(), f.parse().unwrap())
        })
        .collect()
}

#[test]
fn the_default_search_is_never_worse_than_the_reference_search_and_threads_agree() {
    // The reference: each shape's optimum under the search before its plan changed (4 Nelder-Mead
    // starts, a swarm, 8 floor and 4 kink starts, six kink-polished candidates). The sample:
    // every polyhex and polyomino of 3–7 modules, every 150th 10-module and every 1,500th
    // 11-module polyhex.
    let dir = temp_dir("reference");
    let runs: [(&str, &[&str]); 3] = [
        ("small", &["polyhex:n=3..7", "polyomino:n=3..7"]),
        ("n10", &["polyhex:n=10", "--shard", "1/150"]),
        ("n11", &["polyhex:n=11", "--shard", "1/1500"]),
    ];
    let mut found = std::collections::HashMap::new();
    for (tag, args) in runs {
        let mut outputs = Vec::new();
        // The 10-module run on one thread and on two: the same rows and summary.
        let threads: &[&str] = if tag == "n10" { &["1", "2"] } else { &["2"] };
        for t in threads {
            let out = dir.join(format!("{tag}-{t}.csv"));
            let summary = dir.join(format!("{tag}-{t}.json"));
            let o = sweep(
                &[
                    args,
                    &[
                        "--threads",
                        t,
                        "--out",
                        out.to_str().unwrap(),
                        "--summary",
                        summary.to_str().unwrap(),
                    ],
                ]
                .concat(),
            );
            assert!(o.status.success(), "{}", stderr(&o));
            let rows: Vec<String> = rows(&out).iter().map(|r| without_elapsed(r)).collect();
            outputs.push((rows, std::fs::read_to_string(&summary).unwrap()));
        }
        if let [one, two] = &outputs[..] {
            assert_eq!(one.0, two.0, "{tag}: rows differ between 1 and 2 threads");
            assert_eq!(
                one.1, two.1,
                "{tag}: summaries differ between 1 and 2 threads"
            );
        }
        for row in &outputs[0].0 {
            let fields: Vec<&str> = row.split(',').collect();
            found.insert(fields[0].to_string(), fields[2].parse::<f64>().unwrap());
        }
    }
    let reference = reference_objectives();
    assert_eq!(reference.len(), 909);
    let mut worse = Vec::new();
    for (name, want) in &reference {
        let got = found[name];
        if got > want * (1.0 + 1e-12) {
            worse.push(format!("{name}: {got} > {want}"));
        }
    }
    assert!(worse.is_empty(), "worse than the reference: {worse:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}
