//! Report section, Case 1 (paper Fig. 5): one lone module, under the module controller, tracks
//! the 0.25 m circle from an offset.

use super::{mm_deg, offset_text, param, step, Context, ErrorRow, ReproduceError, Section};
use crate::math;
use crate::sim::{simulate_module, ErrorStats, ModuleSettings};
use crate::trajectory::Trajectory;

/// Runs the section.
pub(super) fn section(ctx: &mut Context) -> Result<Section, ReproduceError> {
    let mut sec = Section::new("Case 1: one module tracks a 0.25 m circle (paper Fig. 5)");
    let circle = Trajectory::parse("circle:radius=0.25").map_err(step("trajectory"))?;
    let config = ModuleSettings {
        duration: ctx.duration(circle.default_duration()),
        initial_offset: [0.05, -0.05, 0.4],
        seed: ctx.settings.seed,
        ..ModuleSettings::default()
    };
    let (rep, trace) = simulate_module(&circle, &config).map_err(step("case 1"))?;
    let fig = sec.figure(&ctx.settings.out, "case1.png");
    let trace = trace.as_ref().ok_or_else(|| ReproduceError::Step {
        step: "case 1",
        message: "the module run recorded no trace".into(),
    })?;
    crate::aggregate::plot::module_tracking_grid(
        "Case 1: one module tracks a 0.25 m circle",
        trace,
    )
    .save(&fig)
    .map_err(step("case 1 figure"))?;
    // The table's statistic for every case: the whole run from t = 0.
    let whole = ErrorStats::of_series(&trace.error, 0);
    sec.errors.push(ErrorRow {
        case: "Case 1: one module, 0.25 m circle".into(),
        rms: whole.rms,
        max: whole.max,
        energy: None,
    });
    let ([rx, ry, rh], [mx, my, mh]) = (mm_deg(rep.rms_error.into()), mm_deg(rep.max_error.into()));
    sec.body = format!(
        "A lone module (unicycle: wheel speed and steering rate, |v| ≤ 0.073 m/s) with the module \
         controller (Kanayama's tracking law, errors taken in the module's own frame) starts {} off \
         the circle (speed {} m/s, {:.0} s, {:.0} ms delay). After the first 20 % of the run: RMS \
         error x {rx:.3} mm, y {ry:.3} mm, heading {rh:.3}°; max {mx:.3} mm, {my:.3} mm, {mh:.3}°; \
         final {:.2e} m.\n\n![case 1](case1.png)\n\n",
        offset_text(config.initial_offset),
        param(&circle, "speed"),
        rep.duration,
        rep.delay * 1e3,
        math::hypot(rep.final_error.x, rep.final_error.y),
    );
    Ok(sec)
}
