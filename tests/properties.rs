use omniform::optimize::{optimize, Options};
use omniform::{formation::families, Objective};
#[test]
fn timing() {
    for f in [
        families::grid(2, 3).unwrap(),
        families::grid(3, 4).unwrap(),
        families::hexdisc(1).unwrap(),
        families::line(12).unwrap(),
        families::grid(2, 6).unwrap(),
    ] {
        let obj = Objective::new(&f.positions(), f.wheel_radius);
        let t = std::time::Instant::now();
        let s = optimize(&obj, &Options::default());
        eprintln!(
            "{} n={} {:.3}s f={} gap={} evals={}",
            f.name,
            f.len(),
            t.elapsed().as_secs_f64(),
            s.objective,
            s.gap,
            s.evaluations
        );
    }
}
