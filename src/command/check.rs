//! `check`: the full-rank check of M for formations with headings (text, JSON or JUnit XML).

use std::path::{Path, PathBuf};

use serde::{Serialize, Serializer};

use super::{bad, read_formation, CommandError, Context, Verdict};
use crate::io::OutputSet;
use crate::report::{self, CheckRow};

/// The report's format.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum CheckFormat {
    /// One line per file (default).
    #[default]
    Text,
    /// A JSON array of rows.
    Json,
    /// JUnit XML (one test case per file).
    Junit,
}

/// The files to check and how.
#[derive(Debug, Clone, Default)]
pub struct CheckRequest {
    /// Formation or result files whose modules carry `heading` (`-` reads stdin).
    pub files: Vec<PathBuf>,
    /// Take the headings from this result file or plain JSON array of radians.
    pub headings: Option<PathBuf>,
    /// Also fail when cond(M) exceeds this (≥ 1).
    pub max_cond: Option<f64>,
    /// Output format.
    pub format: CheckFormat,
    /// Report file (None or `-`: stdout).
    pub out: Option<PathBuf>,
}

/// One row per checked file.
#[derive(Debug, Clone)]
pub struct CheckReport {
    /// The rows, in the order of the files.
    pub rows: Vec<CheckRow>,
    format: CheckFormat,
}

impl Serialize for CheckReport {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let v: Vec<serde_json::Value> = self.rows.iter().map(report::check_row_json).collect();
        v.serialize(s)
    }
}

/// Reads headings from a plain JSON array of radians or a formation/result file.
fn read_headings(path: &Path) -> Result<Vec<f64>, CommandError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).ctx(|| format!("{file}: cannot read"))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).ctx(|| format!("{file}: malformed JSON"))?;
    if let serde_json::Value::Array(items) = &value {
        return items
            .iter()
            .enumerate()
            .map(|(i, v)| match v.as_f64() {
                Some(x) if x.is_finite() => Ok(x),
                _ => Err(bad(format!(
                    "{file}: field `[{i}]`: must be a finite number of radians"
                ))),
            })
            .collect();
    }
    let f = crate::Formation::from_json_str(&text, &file, "headings")?;
    f.headings().ok_or_else(|| {
        bad(format!(
            "{file}: field `modules`: not every module has a `heading`"
        ))
    })
}

/// Runs `check` over every file.
pub fn run(req: &CheckRequest) -> Result<CheckReport, CommandError> {
    if let Some(c) = req.max_cond {
        if !(c.is_finite() && c >= 1.0) {
            return Err(bad(format!("--max-cond must be a number ≥ 1, got {c}")));
        }
    }
    let given = req.headings.as_deref().map(read_headings).transpose()?;
    let mut rows = Vec::new();
    for path in &req.files {
        let file = path.display().to_string();
        let f = read_formation(path)?;
        let headings = match &given {
            Some(h) if h.len() != f.len() => {
                return Err(bad(format!(
                    "{file}: has {} modules but --headings gives {} headings",
                    f.len(),
                    h.len()
                )))
            }
            Some(h) => h.clone(),
            None => f.headings().ok_or_else(|| {
                bad(format!("{file}: field `modules`: not every module has a `heading` (give --headings FILE)"))
            })?,
        };
        rows.push(report::check(&file, &f, &headings, req.max_cond));
    }
    Ok(CheckReport {
        rows,
        format: req.format,
    })
}

impl CheckReport {
    /// The report in its format.
    pub fn text(&self) -> String {
        match self.format {
            CheckFormat::Text => report::check_text(&self.rows),
            CheckFormat::Json => super::pretty(self),
            CheckFormat::Junit => report::junit_xml(&self.rows),
        }
    }

    /// Stages the report (`req.out`, or stdout).
    pub fn stage(&self, req: &CheckRequest) -> Result<OutputSet, CommandError> {
        let mut set = OutputSet::new();
        set.text(req.out.as_deref(), &self.text())?;
        Ok(set)
    }

    /// Number of files that failed.
    pub fn failed(&self) -> usize {
        self.rows.iter().filter(|r| r.failure.is_some()).count()
    }

    /// The one-line count (stderr), after the near-singular warnings when the report itself is
    /// JSON or JUnit (the text report carries them inline).
    pub fn summary(&self) -> String {
        let failed = self.failed();
        let mut s = String::new();
        if self.format != CheckFormat::Text {
            for r in &self.rows {
                if let Some(w) = &r.warning {
                    s += &format!("{}: warning: {w}\n", r.file);
                }
            }
        }
        let near = self.rows.iter().filter(|r| r.near_singular).count();
        s += &format!(
            "checked {} formation(s): {} passed, {} failed, {near} near-singular\n",
            self.rows.len(),
            self.rows.len() - failed,
            failed
        );
        s
    }

    /// Failed when any file failed.
    pub fn verdict(&self) -> Verdict {
        if self.failed() > 0 {
            Verdict::Failed(String::new())
        } else {
            Verdict::Passed
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headings_from_an_array_decide_the_verdict() {
        let dir = std::env::temp_dir().join(format!("omniform-check-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (good, bad_h) = (dir.join("good.json"), dir.join("bad.json"));
        std::fs::write(&good, "[0.5, 1.6, 2.7]").unwrap();
        std::fs::write(&bad_h, "[0.0, 0.0, 0.0]").unwrap();
        let tri = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("formations/triangle.json");
        let mut req = CheckRequest {
            files: vec![tri],
            headings: Some(good),
            format: CheckFormat::Json,
            ..CheckRequest::default()
        };
        let rep = run(&req).unwrap();
        assert_eq!(rep.verdict(), Verdict::Passed);
        assert!(rep.text().contains("\"verdict\": \"pass\""));
        req.headings = Some(bad_h);
        req.format = CheckFormat::Text;
        let rep = run(&req).unwrap();
        assert_eq!(rep.failed(), 1);
        assert!(rep.text().contains("FAIL") && rep.summary().contains("1 failed"));
        req.max_cond = Some(0.5);
        assert!(run(&req).unwrap_err().to_string().contains("--max-cond"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
