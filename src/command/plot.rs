//! `plot`: draw a formation or result file (its caption from the headings, when every module has
//! one).

use std::path::{Path, PathBuf};

use super::{read_formation, CommandError, Verdict};
use crate::formation::Formation;
use crate::io::{FigureName, OutputSet};
use crate::{plot, Objective};

/// The file to draw and the figure name (see [`FigureName`]).
#[derive(Debug, Clone, Default)]
pub struct PlotRequest {
    /// Formation or result file (`-` reads stdin).
    pub file: PathBuf,
    /// Figure to write.
    pub out: PathBuf,
}

/// The formation and its caption.
#[derive(Debug, Clone)]
pub struct PlotReport {
    /// The formation drawn.
    pub formation: Formation,
    /// Objective, cond, σmax and gap when every module has a heading.
    pub caption: plot::Caption,
    name: FigureName,
}

/// Reads the file and works out the caption.
pub fn run(req: &PlotRequest) -> Result<PlotReport, CommandError> {
    let name = FigureName::parse(&req.out)?;
    let formation = read_formation(&req.file)?;
    let mut caption = plot::Caption::default();
    if let Some(h) = formation.headings() {
        let obj = Objective::new(&formation.positions(), formation.wheel_radius);
        let e = obj.evaluate_svd(&h);
        caption.objective = Some(e.objective);
        caption.cond = Some(e.cond);
        caption.sigma_max = Some(e.sigma_max);
        caption.gap = Some(e.objective - obj.lower_bound());
    }
    Ok(PlotReport {
        formation,
        caption,
        name,
    })
}

impl PlotReport {
    /// Stages the figure(s).
    pub fn stage(&self) -> Result<OutputSet, CommandError> {
        let mut set = OutputSet::new();
        self.name.stage(&mut set, |p: &Path| {
            plot::draw_formation(&self.formation, &self.caption, p)
        })?;
        Ok(set)
    }

    /// The files written (stderr).
    pub fn summary(&self) -> String {
        self.name
            .targets()
            .iter()
            .map(|p| format!("wrote {}\n", p.display()))
            .collect()
    }

    /// Drawing has no check that can fail.
    pub fn verdict(&self) -> Verdict {
        Verdict::Passed
    }
}
