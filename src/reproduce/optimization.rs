//! Report section: heading optimization of the shipped formations (the hexagon cage and the 2×3
//! rectangle), one table row and figure each, and whether each optimum is certified. The later
//! sections use these optimized formations.

use std::fmt::Write as _;

use serde_json::json;

use super::{shipped, step, Context, ReproduceError, Section, Solved, SHIPPED};
use crate::optimize::{self, Solution};
use crate::plot::{self, Caption};
use crate::Objective;

/// Headings (rad) as a comma-separated list of degrees.
fn deg_list(h: &[f64]) -> String {
    h.iter()
        .map(|t| format!("{:.1}", t.to_degrees()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// What the certificate of `sol` says, as one sentence.
fn certificate(sol: &Solution) -> String {
    if sol.gap <= 1e-9 {
        "gap 0: certified global optimum.".to_string()
    } else if sol.dual_certified {
        format!(
            "σmax² on the energy floor n/(2R²) with the floor's dual certificate; the gap {:.2e} is \
             the cond part above the bound's (conservative) cond term.",
            sol.gap
        )
    } else {
        format!("gap {:.2e} (not certified).", sol.gap)
    }
}

/// Optimizes the shipped formation `name`, draws it and adds its table row and summary entry.
fn optimize_one(ctx: &Context, sec: &mut Section, name: &str) -> Result<Solved, ReproduceError> {
    let f = shipped(name)?;
    let obj = Objective::new(&f.positions(), f.wheel_radius);
    let sol = optimize::optimize(&obj, &ctx.optimizer);
    let result = crate::report::result_formation(&f, &sol, &ctx.optimizer);
    let fig = sec.figure(&ctx.settings.out, &format!("{name}.png"));
    let e = &sol.evaluation;
    plot::draw_formation(
        &result,
        &Caption {
            objective: Some(sol.objective),
            cond: Some(e.cond),
            sigma_max: Some(e.sigma_max),
            gap: Some(sol.gap),
            extra: vec![],
        },
        &fig,
    )
    .map_err(step("formation figure"))?;
    let _ = writeln!(
        sec.body,
        "| {name} | {} | {} | {:.4} | {:.1} | {:.4} | {:.4} | {:.2e} | ![{name}]({name}.png) |",
        f.len(),
        deg_list(&sol.headings),
        e.cond,
        e.sigma_max * e.sigma_max,
        sol.objective,
        sol.lower_bound,
        sol.gap
    );
    sec.summary.push((
        name.to_string(),
        json!({"headings": sol.headings, "cond": e.cond, "sigma_max_squared": e.sigma_max * e.sigma_max,
               "objective": sol.objective, "lower_bound": sol.lower_bound, "gap": sol.gap}),
    ));
    Ok(Solved {
        formation: result,
        solution: sol,
    })
}

/// Runs the section and keeps the optimized formations in `ctx`.
pub(super) fn section(ctx: &mut Context) -> Result<Section, ReproduceError> {
    let mut sec = Section::new("Heading optimization");
    sec.body.push_str(
        "minimize f(θ) = cond(M) + σmax(M)²; LB is the certified lower bound \
         max(1, √(n / (2 Σ|r_i|²))) + n/(2R²), gap = f − LB.\n\n\
         | formation | n | θ (deg) | cond | σmax² (1/m²) | f | LB | gap | figure |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    let mut solved = Vec::with_capacity(SHIPPED.len());
    for name in SHIPPED {
        solved.push(optimize_one(ctx, &mut sec, name)?);
    }
    sec.body.push('\n');
    for s in &solved {
        let _ = writeln!(
            sec.body,
            "- {}: {}",
            s.formation.name,
            certificate(&s.solution)
        );
    }
    sec.body.push('\n');
    ctx.solved = solved;
    Ok(sec)
}
