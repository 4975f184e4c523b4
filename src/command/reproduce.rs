//! `reproduce`: rerun the paper's study end to end ([`crate::reproduce`] writes `report.md`, its
//! figures and `summary.json` into the study directory).

use crate::clock::Instant;

use serde::{Serialize, Serializer};

use super::{CommandError, Context, Verdict};
use crate::io::OutputSet;
pub use crate::reproduce::ReproduceSettings as ReproduceRequest;
use crate::reproduce::{self, Study};

/// The study's files and summary.
#[derive(Debug, Clone)]
pub struct ReproduceReport {
    /// The study as [`crate::reproduce::run`] returns it.
    pub study: Study,
    /// Where it went.
    pub request: ReproduceRequest,
    /// Wall-clock time of the run, s.
    pub elapsed_s: f64,
}

/// Runs the study.
pub fn run(req: &ReproduceRequest) -> Result<ReproduceReport, CommandError> {
    let start = Instant::now();
    let study = reproduce::run(req).ctx(|| format!("reproduce into {}", req.out.display()))?;
    Ok(ReproduceReport {
        study,
        request: req.clone(),
        elapsed_s: start.elapsed().as_secs_f64(),
    })
}

impl Serialize for ReproduceReport {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.study.summary.serialize(s)
    }
}

impl ReproduceReport {
    /// Stages the summary for stdout (the study's own files are already in its directory).
    pub fn stage(&self) -> Result<OutputSet, CommandError> {
        let mut set = OutputSet::new();
        set.text(None, &super::pretty(self))?;
        Ok(set)
    }

    /// The human summary (stderr).
    pub fn summary(&self) -> String {
        format!(
            "reproduce: wrote {} files into {} in {:.1} s; start with {}\n",
            self.study.files.len(),
            self.request.out.display(),
            self.elapsed_s,
            self.study
                .files
                .first()
                .map_or_else(String::new, |p| p.display().to_string())
        )
    }

    /// The study has no check that fails the command.
    pub fn verdict(&self) -> Verdict {
        Verdict::Passed
    }
}
