//! Large formations through the binary: compact hexagonal discs of 1,000 and 10,000 modules and a
//! 300-module line reach the lower bound to 1e-9·f (so `--certify` proves them with no box), the
//! Nelder-Mead starts and the swarm run on the large-formation budget and are reported, and the
//! result is the same for 1 and 2 threads.

mod common;

use common::Scratch;
use omniform::formation::families;
use omniform::optimize::budget::{LARGE_FORMATION, LARGE_NELDER_MEAD_BLOCK, LARGE_SWARM_PARTICLES};
use omniform::Formation;
use serde_json::Value;

/// Writes `f` into the scratch directory; its path.
fn write(dir: &Scratch, f: &Formation) -> String {
    dir.write(&format!("{}.json", f.name), &f.to_json_string())
}

/// `optimize FILE --threads T` with the given extra arguments; the result file.
fn optimize(dir: &Scratch, file: &str, threads: &str, extra: &[&str]) -> (Value, String) {
    let mut args = vec!["optimize", file, "--threads", threads];
    args.extend_from_slice(extra);
    let run = dir.run(&args);
    run.expect_code(0, "optimize a large formation");
    (run.json("result"), run.stderr.clone())
}

/// The result without its wall-clock times.
fn without_times(mut v: Value) -> Value {
    let o = v["optimization"].as_object_mut().unwrap();
    o.remove("elapsed_s");
    if let Some(c) = o.get_mut("certificate").and_then(Value::as_object_mut) {
        c.remove("elapsed_s");
    }
    v
}

/// (f, LB, gap) of a result.
fn figures(r: &Value) -> (f64, f64, f64) {
    let o = &r["optimization"];
    let get = |k: &str| o[k].as_f64().unwrap();
    (get("objective"), get("lower_bound"), get("gap"))
}

/// Checks that a large result of the default search (8 starts) reached the bound and reports that
/// no derivative-free search ran.
fn assert_large_result(r: &Value, n: usize) {
    let (f, lb, gap) = figures(r);
    assert_eq!(r["modules"].as_array().unwrap().len(), n);
    assert!(gap >= 0.0 && gap <= 1e-9 * f, "n = {n}: gap {gap}, f {f}");
    assert!((f - lb - gap).abs() <= 1e-12 * f, "gap is f − LB");
    let s = &r["optimization"]["search"];
    assert_eq!(s["budget"], "large-formation");
    assert_eq!(r["optimization"]["solver"], "polish");
    for (solver, count) in [("nelder_mead", "starts"), ("particle_swarm", "swarms")] {
        assert_eq!(s[solver][count], 0, "{s}");
        assert_eq!(s[solver]["evaluations"], 0, "{s}");
        assert!(s[solver]["best_raw_objective"].is_null(), "{s}");
    }
}

/// Checks the `search` report of a large result with `--solver both` and 8 starts.
fn assert_search_report(r: &Value) {
    let lb = figures(r).1;
    let s = &r["optimization"]["search"];
    assert_eq!(s["budget"], "large-formation");
    let nm = &s["nelder_mead"];
    assert_eq!(nm["starts"], 8);
    assert_eq!(nm["headings_per_start"], LARGE_NELDER_MEAD_BLOCK);
    assert!(nm["evaluations"].as_u64().unwrap() > 8, "{nm}");
    // A raw search end point is a real heading vector, so its f is at least the bound.
    assert!(nm["best_raw_objective"].as_f64().unwrap() >= lb);
    let ps = &s["particle_swarm"];
    assert_eq!(
        (&ps["swarms"], &ps["particles"]),
        (&1.into(), &LARGE_SWARM_PARTICLES.into())
    );
    assert!(ps["evaluations"].as_u64().unwrap() >= LARGE_SWARM_PARTICLES as u64);
    assert!(ps["best_raw_objective"].as_f64().unwrap() >= lb);
}

#[test]
fn a_disc_of_1000_modules_reaches_the_bound_the_same_for_any_thread_count() {
    let dir = Scratch::new("scale-1000");
    let file = write(&dir, &families::compact_disc(1000).unwrap());
    let (one, text) = optimize(&dir, &file, "1", &["--energy-check", "none"]);
    let (two, _) = optimize(&dir, &file, "2", &["--energy-check", "none"]);
    assert_large_result(&one, 1000);
    assert_eq!(without_times(one), without_times(two));
    // The summary lists the first headings, not a thousand of them.
    assert!(text.contains("… 1000 in all, in the result"), "{text}");
    assert!(text.contains("(certified global optimum)"), "{text}");
}

#[test]
fn a_disc_of_10000_modules_is_optimized_and_proven_without_a_box() {
    let dir = Scratch::new("scale-10000");
    let file = write(&dir, &families::compact_disc(10_000).unwrap());
    let (r, _) = optimize(&dir, &file, "2", &["--energy-check", "none", "--certify"]);
    assert_large_result(&r, 10_000);
    let c = &r["optimization"]["certificate"];
    assert_eq!((&c["status"], &c["nodes"]), (&"proven".into(), &0.into()));
}

#[test]
fn a_long_line_above_the_full_budget_gets_the_kink_polish_on_its_best_candidate() {
    // 300 modules in a row: beyond the full budget, within the kink polish's size limit. A line
    // is not wide (no heading makes its MᵀM isotropic), so its optimum sits above the bound.
    let n = LARGE_FORMATION + 44;
    let centers: Vec<[f64; 2]> = (0..n).map(|i| [0.1 * i as f64, 0.0]).collect();
    let dir = Scratch::new("scale-line");
    let line = Formation::from_centers("line-300", &centers).unwrap();
    let file = write(&dir, &line);
    let (r, _) = optimize(&dir, &file, "2", &["--solver", "both"]);
    assert_search_report(&r);
    let (f, _, gap) = figures(&r);
    let s = &r["optimization"]["search"];
    assert!(gap > 1e-9 * f, "a line's gap stays open: {gap}");
    assert_eq!(s["kink_polishes"], 1, "only the best candidate: {s}");
    for solver in ["nelder_mead", "particle_swarm"] {
        assert!(f <= s[solver]["best_raw_objective"].as_f64().unwrap());
    }
    assert_eq!(r["energy_check"]["bound_holds"], true);
}

#[test]
fn small_formations_carry_no_search_report() {
    let dir = Scratch::new("scale-small");
    let file = write(&dir, &families::compact_disc(37).unwrap());
    let (r, _) = optimize(&dir, &file, "2", &["--energy-check", "none"]);
    assert!(r["optimization"].get("search").is_none());
}
