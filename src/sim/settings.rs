//! Validation shared by every run's settings: each check names the setting as its CLI option.

use super::engine::RunPlan;
use super::signals::NoiseSettings;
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

/// The settings every fixed-step run has, whatever it drives: checked once here and turned into
/// the engine's schedule once here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RunFields {
    /// Simulated time, s.
    pub duration: f64,
    /// Control period, s.
    pub dt: f64,
    /// Command delay, s.
    pub delay: f64,
    /// Measurement noise (m, rad) and its seed.
    pub noise: NoiseSettings,
    /// The CLI option of the heading noise ("noise-psi", "noise-theta").
    pub heading_noise_option: &'static str,
    /// Initial pose minus the reference's (m, m, rad).
    pub offset: [f64; 3],
    /// Whether the time series is kept.
    pub record: bool,
}

/// The [`RunFields`] of a settings value whose fields carry the common names (`duration`, `dt`,
/// `delay`, `noise_position`, `noise_heading`, `seed`, `initial_offset`, `record`).
macro_rules! run_fields {
    ($settings:expr, $heading_noise_option:literal) => {
        $crate::sim::settings::RunFields {
            duration: $settings.duration,
            dt: $settings.dt,
            delay: $settings.delay,
            noise: $crate::sim::signals::NoiseSettings {
                position: $settings.noise_position,
                heading: $settings.noise_heading,
                seed: $settings.seed,
            },
            heading_noise_option: $heading_noise_option,
            offset: $settings.initial_offset,
            record: $settings.record,
        }
    };
}
pub(crate) use run_fields;

impl RunFields {
    /// Checks what every run shares: duration > 0, dt in (0, [`MAX_DT`]], delay and noise ≥ 0, a
    /// finite initial offset, and a step count within [`MAX_STEPS`] ([`MAX_RECORDED_STEPS`] when
    /// the time series is kept).
    pub fn check(&self) -> Result<(), BadSetting> {
        let (duration, dt) = (self.duration, self.dt);
        require("duration", duration, true)?;
        require("dt", dt, true)?;
        if dt > MAX_DT {
            return Err((
                "dt",
                format!("{dt} s is longer than the coarsest control period of {MAX_DT} s"),
            ));
        }
        require("delay", self.delay, false)?;
        require("noise", self.noise.position, false)?;
        require(self.heading_noise_option, self.noise.heading, false)?;
        if self.offset.iter().any(|v| !v.is_finite()) {
            return Err(("offset", "the initial offset must be finite".into()));
        }
        let steps = (duration / dt).round();
        let limit = if self.record {
            MAX_RECORDED_STEPS
        } else {
            MAX_STEPS
        };
        if steps > limit {
            return Err((
                "dt",
                format!(
                    "{steps} steps (duration / dt) is more than the limit of {limit:e}{}",
                    if self.record {
                        " for a run whose time series is kept (memory)"
                    } else {
                        ""
                    }
                ),
            ));
        }
        Ok(())
    }

    /// The engine's schedule: N = round(duration / dt) steps, d = round(delay / dt), the noise,
    /// statistics over the whole run.
    pub fn plan(&self) -> RunPlan {
        RunPlan {
            noise: self.noise,
            ..RunPlan::new(self.duration, self.dt, self.delay)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_run_shares_one_dt_limit_and_the_step_limits() {
        let fields = |dt: f64, record: bool| RunFields {
            duration: 60.0,
            dt,
            delay: 0.02,
            noise: NoiseSettings::default(),
            heading_noise_option: "noise-psi",
            offset: [0.0; 3],
            record,
        };
        assert!(fields(0.01, true).check().is_ok() && fields(MAX_DT, true).check().is_ok());
        let (field, message) = fields(0.2, true).check().unwrap_err();
        assert_eq!(field, "dt");
        assert!(message.contains("0.1 s"), "{message}");
        assert_eq!(fields(1e-5, true).check().unwrap_err().0, "dt");
        assert!(fields(1e-5, false).check().is_ok());
        let mut noisy = fields(0.01, true);
        noisy.noise.heading = -1.0;
        assert_eq!(noisy.check().unwrap_err().0, "noise-psi");
        let plan = fields(0.01, true).plan();
        assert_eq!(
            (plan.steps, plan.delay_steps, plan.window_start),
            (6000, 2, 0)
        );
        assert_eq!(require("payload", -0.0, false), Ok(()));
        assert_eq!(
            require("dt", 0.0, true).unwrap_err().1,
            "0 must be a finite number > 0"
        );
    }
}
