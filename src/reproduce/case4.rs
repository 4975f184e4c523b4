//! Report section, Case 4 (paper Fig. 8): the optimized hexagon cage on the s-curve carrying no
//! payload and each of the paper's payloads; tracking degrades with the load.

use crate::math;
use std::fmt::Write as _;

use serde_json::{json, Value};

use super::{draw_simulation, step, Context, ErrorRow, Figure, ReproduceError, Section, PAYLOADS};
use crate::sim::{simulate, SimSettings, Structure};
use crate::trajectory::Trajectory;

/// Runs the section on the optimized hexagon cage.
pub(super) fn section(ctx: &mut Context) -> Result<Section, ReproduceError> {
    let mut sec = Section::new("Case 4: transport with a payload (paper Fig. 8)");
    let hex = &ctx.hexagon()?.formation;
    let headings = &ctx.hexagon()?.solution.headings;
    let structure =
        Structure::new(&hex.positions(), headings, hex.wheel_radius).map_err(step("case 4"))?;
    let scurve = Trajectory::parse("s-curve").map_err(step("trajectory"))?;
    let masses = PAYLOADS.map(|m| format!("{m} kg")).join(" and ");
    let _ = writeln!(
        sec.body,
        "The hexagon cage on the s-curve (tight turns, heading along the tangent) carrying \
         nothing, {masses} (payload model in README: lag and speed loss growing with \
         load).\n\n| payload (kg) | RMS x (mm) | RMS y (mm) | RMS ψ (deg) | max xy (mm) | energy |\n|---|---|---|---|---|---|"
    );
    let mut payload_rows = Vec::new();
    let mut payload_figures = String::new();
    for mass in std::iter::once(0.0).chain(PAYLOADS) {
        let cfg = SimSettings {
            duration: ctx.duration(scurve.default_duration()),
            payload_mass: mass,
            ..ctx.base.clone()
        };
        let (rep, trace) = simulate(&structure, &scurve, &cfg).map_err(step("case 4"))?;
        let _ = writeln!(
            sec.body,
            "| {mass} | {:.3} | {:.3} | {:.3} | {:.3} | {:.2} |",
            rep.rms_error[0] * 1e3,
            rep.rms_error[1] * 1e3,
            rep.rms_error[2].to_degrees(),
            math::hypot(rep.max_error[0], rep.max_error[1]) * 1e3,
            rep.energy
        );
        if mass > 0.0 {
            let name = format!("case4-{}kg.png", mass);
            let _ = writeln!(payload_figures, "![{mass} kg]({name})");
            let figure = Figure {
                name: &name,
                title: &format!("Case 4: hexagon cage on the s-curve carrying {mass} kg"),
                step: "case 4 figure",
            };
            let d = hex.module_diameter;
            draw_simulation(&mut sec, ctx, figure, &structure, trace.as_ref(), &cfg, d)?;
            sec.errors.push(ErrorRow::of(
                &format!("Case 4: hexagon, s-curve, {mass} kg"),
                &rep,
            ));
        }
        payload_rows
            .push(json!({"payload_kg": mass, "rms_error": rep.rms_error, "energy": rep.energy}));
    }
    let _ = writeln!(
        sec.body,
        "\n{payload_figures}\nAs in the paper, tracking degrades with the heavier payload; the \
         magnitudes follow from our payload model, not from measurement.\n"
    );
    sec.summary
        .push(("payload".into(), Value::Array(payload_rows)));
    Ok(sec)
}
