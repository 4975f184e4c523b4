//! The output rules every subcommand shares: all-or-nothing output sets, special files written in
//! place, one figure-name rule (.svg, .png, or a prefix for both; anything else exit 2) and one
//! thread-count rule (0 = every core).

mod common;

use common::{formation, Scratch};

fn rect() -> String {
    formation("rectangle-2x3.json").display().to_string()
}

/// A result file with headings in `dir` (for the commands that need one).
fn result(dir: &Scratch) -> String {
    let r = dir.arg("rect.result.json");
    dir.run(&["optimize", &rect(), "--out", &r, "--starts", "1"])
        .expect_code(0, "optimize");
    r
}

#[test]
fn a_failed_output_leaves_no_other_output() {
    let dir = Scratch::new("outputs-all-or-nothing");
    let run = dir.run(&[
        "optimize",
        &rect(),
        "--out",
        &dir.arg("missing-dir/r.json"),
        "--plot",
        &dir.arg("p.svg"),
        "--ros-params",
        &dir.arg("w.yaml"),
    ]);
    run.expect_code(2, "optimize into a missing directory");
    assert!(run.stderr.contains("missing-dir"), "{}", run.describe());
    assert!(dir.entries().is_empty(), "left behind: {:?}", dir.entries());

    // The same for a time-series run: the CSV is not written when the report cannot be.
    let r = result(&dir);
    let before = dir.entries();
    let run = dir.run(&[
        "simulate",
        &r,
        "--trajectory",
        "line",
        "--duration",
        "2",
        "--csv",
        &dir.arg("s.csv"),
        "--out",
        &dir.arg("nope/s.json"),
    ]);
    run.expect_code(2, "simulate into a missing directory");
    assert_eq!(dir.entries(), before);
}

#[test]
fn a_directory_as_the_result_leaves_no_figures() {
    let dir = Scratch::new("outputs-dir-target");
    let out = dir.path("out");
    std::fs::create_dir(&out).unwrap();
    let out = out.display().to_string();
    for target in [out.clone(), format!("{out}/")] {
        let run = dir.run(&[
            "optimize",
            &rect(),
            "--starts",
            "1",
            "--energy-check",
            "quick",
            "--out",
            &target,
            "--plot",
            &format!("{out}/opt.svg"),
        ]);
        run.expect_code(2, "optimize --out DIR");
        assert!(
            run.stderr.contains("cannot write") && run.stderr.contains("directory"),
            "{}",
            run.describe()
        );
        assert_eq!(dir.entries(), vec!["out".to_string()], "{}", run.describe());
        assert_eq!(std::fs::read_dir(&out).unwrap().count(), 0);
    }
}

#[test]
fn directory_options_create_their_parents_and_file_options_do_not() {
    let dir = Scratch::new("outputs-directory-rule");
    let results = dir.path("a/b/results");
    let run = dir.run(&[
        "sweep",
        "ring:n=3..3",
        "--starts",
        "1",
        "--out",
        &dir.arg("rows.csv"),
        "--results",
        &results.display().to_string(),
    ]);
    run.expect_code(0, "sweep --results a/b/results");
    assert!(
        results.join("ring-3.result.json").is_file(),
        "{}",
        run.describe()
    );
    let run = dir.run(&[
        "optimize",
        &rect(),
        "--starts",
        "1",
        "--out",
        &dir.arg("c/r.json"),
    ]);
    run.expect_code(2, "optimize --out c/r.json");
    assert!(!dir.path("c").exists());
}

#[test]
fn a_figure_in_a_missing_directory_says_cannot_write() {
    let dir = Scratch::new("outputs-figure-missing-dir");
    let fig = dir.arg("nodir/fig.png");
    let run = dir.run(&["optimize", &rect(), "--starts", "1", "--plot", &fig]);
    run.expect_code(2, "optimize --plot nodir/fig.png");
    assert!(
        run.stderr
            .contains(&format!("cannot write {fig}: No such file or directory")),
        "{}",
        run.describe()
    );
    assert!(!run.stderr.contains("backend"), "{}", run.describe());
    assert!(dir.entries().is_empty(), "{:?}", dir.entries());
}

#[cfg(unix)]
#[test]
fn special_files_are_written_into_not_replaced() {
    let dir = Scratch::new("outputs-special");
    let run = dir.run(&["optimize", &rect(), "--starts", "1", "--out", "/dev/null"]);
    run.expect_code(0, "optimize --out /dev/null");
    let meta = std::fs::metadata("/dev/null").unwrap();
    assert!(!meta.is_file(), "/dev/null became a regular file");
    assert!(run.stdout.is_empty(), "{}", run.describe());
}

#[test]
fn every_figure_option_rejects_jpg_and_writes_both_for_a_prefix() {
    let dir = Scratch::new("outputs-figures");
    let r = result(&dir);
    let jpg = dir.arg("s.jpg");
    let line = ["--trajectory", "line", "--duration", "2"];
    let cases: Vec<Vec<&str>> = vec![
        vec!["optimize", &r, "--starts", "1", "--plot", &jpg],
        [&["simulate", r.as_str()][..], &line, &["--plot", &jpg]].concat(),
        [&["compare", r.as_str()][..], &line, &["--plot", &jpg]].concat(),
        vec!["track-module", "--duration", "2", "--plot", &jpg],
        vec!["sweep", "ring:n=3..4", "--starts", "1", "--plot", &jpg],
        vec!["plot", &r, "--out", &jpg],
    ];
    let before = dir.entries();
    for args in &cases {
        let run = dir.run(args);
        run.expect_code(2, &args.join(" "));
        assert!(
            run.stderr.contains("s.jpg") && run.stderr.contains(".svg or .png"),
            "{}",
            run.describe()
        );
        assert_eq!(dir.entries(), before, "{} wrote something", args.join(" "));
    }
    let prefix = dir.arg("fig");
    let run = dir.run(&[&["simulate", r.as_str()][..], &line, &["--plot", &prefix]].concat());
    run.expect_code(0, "simulate --plot PREFIX");
    let run = dir.run(&["plot", &r, "--out", &dir.arg("drawn")]);
    run.expect_code(0, "plot --out PREFIX");
    for f in ["fig.png", "fig.svg", "drawn.png", "drawn.svg"] {
        assert!(dir.path(f).is_file(), "{f} missing: {:?}", dir.entries());
    }
}

#[test]
fn zero_threads_means_every_core_in_optimize_and_sweep() {
    let dir = Scratch::new("outputs-threads");
    let one = dir.run(&["optimize", &rect(), "--starts", "2", "--threads", "1"]);
    let all = dir.run(&["optimize", &rect(), "--starts", "2", "--threads", "0"]);
    one.expect_code(0, "optimize --threads 1");
    all.expect_code(0, "optimize --threads 0");
    let strip = |s: &str| -> serde_json::Value {
        let mut v: serde_json::Value = serde_json::from_str(s).unwrap();
        v["optimization"]
            .as_object_mut()
            .unwrap()
            .remove("elapsed_s");
        v
    };
    assert_eq!(strip(&one.stdout), strip(&all.stdout));
    let sweep = dir.run(&["sweep", "ring:n=3..4", "--starts", "1", "--threads", "0"]);
    sweep.expect_code(0, "sweep --threads 0");
    assert_eq!(sweep.stdout.lines().count(), 3, "{}", sweep.describe());
    let rc = rect();
    for cmd in [
        vec!["optimize", rc.as_str(), "--threads", "5000"],
        vec!["sweep", "ring:n=3", "--threads", "5000"],
    ] {
        dir.run(&cmd).expect_code(2, &cmd.join(" "));
    }
}
