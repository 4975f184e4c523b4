//! Report section: the tracking errors of every case run before it, one table row each, in the
//! order the cases ran.

use std::fmt::Write as _;

use serde_json::{json, Value};

use super::{Context, ReproduceError, Section};

/// Runs the section on the rows the earlier sections produced.
pub(super) fn section(ctx: &mut Context) -> Result<Section, ReproduceError> {
    let mut sec = Section::new("Tracking errors");
    sec.body.push_str(
        "| case | RMS x (mm) | RMS y (mm) | RMS heading (deg) | max x (mm) | max y (mm) | max heading (deg) | energy (rad²/s) |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for e in &ctx.errors {
        let _ = writeln!(
            sec.body,
            "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {} |",
            e.case,
            e.rms[0] * 1e3,
            e.rms[1] * 1e3,
            e.rms[2].to_degrees(),
            e.max[0] * 1e3,
            e.max[1] * 1e3,
            e.max[2].to_degrees(),
            e.energy.map_or("—".to_string(), |v| format!("{v:.2}"))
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
