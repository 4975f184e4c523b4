//! Validation shared by every run's settings: each check names the setting as its CLI option.

use crate::params::{MAX_DT, MAX_RECORDED_STEPS, MAX_STEPS};

/// A setting that is out of range: the CLI option name and what is wrong.
pub(crate) type BadSetting = (&'static str, String);

/// `v` must be finite and > 0 (`strict`) or ≥ 0.
pub(crate) fn require(field: &'static str, v: f64, strict: bool) -> Result<(), BadSetting> {
    if v.is_finite() && (v > 0.0 || (!strict && v == 0.0)) {
        Ok(())
    } else {
        Err((
            field,
            format!(
                "{v} must be a finite number {}",
                if strict { "> 0" } else { "≥ 0" }
            ),
        ))
    }
}

/// Checks what every fixed-step run shares: duration > 0, dt in (0, [`MAX_DT`]], delay and noise
/// ≥ 0, a finite initial offset, and a step count within [`MAX_STEPS`] ([`MAX_RECORDED_STEPS`]
/// when the time series is kept).
pub(crate) fn check_run(
    duration: f64,
    dt: f64,
    delay: f64,
    noise: [(&'static str, f64); 2],
    offset: [f64; 3],
    record: bool,
) -> Result<(), BadSetting> {
    require("duration", duration, true)?;
    require("dt", dt, true)?;
    if dt > MAX_DT {
        return Err((
            "dt",
            format!("{dt} s is longer than the coarsest control period of {MAX_DT} s"),
        ));
    }
    require("delay", delay, false)?;
    for (field, v) in noise {
        require(field, v, false)?;
    }
    if offset.iter().any(|v| !v.is_finite()) {
        return Err(("offset", "the initial offset must be finite".into()));
    }
    let steps = (duration / dt).round();
    let limit = if record {
        MAX_RECORDED_STEPS
    } else {
        MAX_STEPS
    };
    if steps > limit {
        return Err((
            "dt",
            format!(
                "{steps} steps (duration / dt) is more than the limit of {limit:e}{}",
                if record {
                    " for a run whose time series is kept (memory)"
                } else {
                    ""
                }
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_run_shares_one_dt_limit_and_the_step_limits() {
        let ok = |dt: f64, record: bool| {
            check_run(60.0, dt, 0.02, [("noise", 0.0); 2], [0.0; 3], record)
        };
        assert!(ok(0.01, true).is_ok() && ok(MAX_DT, true).is_ok());
        let (field, message) = ok(0.2, true).unwrap_err();
        assert_eq!(field, "dt");
        assert!(message.contains("0.1 s"), "{message}");
        assert_eq!(ok(1e-5, true).unwrap_err().0, "dt");
        assert!(ok(1e-5, false).is_ok());
        assert_eq!(require("payload", -0.0, false), Ok(()));
        assert_eq!(
            require("dt", 0.0, true).unwrap_err().1,
            "0 must be a finite number > 0"
        );
    }
}
