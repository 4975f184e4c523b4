//! Report section, Case 2 (paper Fig. 6): the optimized 2×3 rectangle translates while it turns
//! (all three DoF at once) from an initial offset, under the structure PI controller.

use std::fmt::Write as _;

use super::{
    draw_simulation, offset_text, param, step, Context, ErrorRow, Figure, ReproduceError, Section,
};
use crate::sim::{simulate, SimSettings, Structure};
use crate::trajectory::Trajectory;

/// Runs the section on the optimized rectangle.
pub(super) fn section(ctx: &mut Context) -> Result<Section, ReproduceError> {
    let mut sec =
        Section::new("Case 2: the 2×3 rectangle tracks a 3-DoF trajectory (paper Fig. 6)");
    let rect = &ctx.rectangle()?.formation;
    let headings = &ctx.rectangle()?.solution.headings;
    let structure =
        Structure::new(&rect.positions(), headings, rect.wheel_radius).map_err(step("case 2"))?;
    let spin =
        Trajectory::parse("spin-translate:speed=0.03,rate=0.1").map_err(step("trajectory"))?;
    let cfg = SimSettings {
        duration: ctx.duration(60.0),
        initial_offset: [0.03, -0.02, 0.2],
        ..ctx.base.clone()
    };
    let (rep, trace) = simulate(&structure, &spin, &cfg).map_err(step("case 2"))?;
    let figure = Figure {
        name: "case2.png",
        title: "Case 2: 2×3 rectangle, translate while turning (3-DoF)",
        step: "case 2 figure",
    };
    let d = rect.module_diameter;
    draw_simulation(&mut sec, ctx, figure, &structure, trace.as_ref(), &cfg, d)?;
    sec.errors
        .push(ErrorRow::of("Case 2: rectangle, spin-translate", &rep));
    let _ = writeln!(
        sec.body,
        "Straight line at {} m/s while the heading turns at {} rad/s, from an offset of {}; \
         structure PI controller, {:.0} ms delay. Energy {:.2} rad²/s, \
         bound Σω² ≤ σmax²‖V‖² {} at all {} steps; final error {:.2} mm, {:.2} mm, {:.3}°.\n\n![case 2](case2.png)\n",
        param(&spin, "speed"),
        param(&spin, "rate"),
        offset_text(cfg.initial_offset),
        rep.delay * 1e3,
        rep.energy,
        if rep.bound_holds { "held" } else { "FAILED" },
        rep.steps,
        rep.final_error[0] * 1e3,
        rep.final_error[1] * 1e3,
        rep.final_error[2].to_degrees()
    );
    Ok(sec)
}
