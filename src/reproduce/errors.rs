//! Report section: the tracking errors of every case run before it, one table row each, in the
//! order the cases ran.

use std::fmt::Write as _;

use serde_json::{json, Value};

use super::{mm_deg, Context, ReproduceError, Section};

/// Runs the section on the rows the earlier sections produced.
pub(super) fn section(ctx: &mut Context) -> Result<Section, ReproduceError> {
    let mut sec = Section::new("Tracking errors");
    sec.body.push_str(
        "One statistic for every row: the RMS and the maximum of the tracking error over the whole \
         run, from t = 0 to its end, start offsets and transients included (Cases 1 and 2 start off \
         the reference; Case 1's text above also gives the figures after its first 20 %).\n\n",
    );
    sec.body.push_str(
        "| case | RMS x (mm) | RMS y (mm) | RMS heading (deg) | max x (mm) | max y (mm) | max heading (deg) | energy (rad²/s) |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for e in &ctx.errors {
        let ([rx, ry, rh], [mx, my, mh]) = (mm_deg(e.rms.into()), mm_deg(e.max.into()));
        let energy = e.energy.map_or("—".to_string(), |v| format!("{v:.2}"));
        let _ = writeln!(
            sec.body,
            "| {} | {rx:.3} | {ry:.3} | {rh:.3} | {mx:.3} | {my:.3} | {mh:.3} | {energy} |",
            e.case
        );
    }
    sec.body.push('\n');
    let rows = ctx
        .errors
        .iter()
        .map(
            |e| json!({"case": e.case, "rms_error": e.rms, "max_error": e.max, "energy": e.energy}),
        )
        .collect();
    sec.summary
        .push(("tracking_errors".into(), Value::Array(rows)));
    Ok(sec)
}
