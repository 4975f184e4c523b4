//! `omniform plot`: draw a formation or result file (SVG or PNG).

use std::path::PathBuf;

use anyhow::Context;

use super::{read_formation, Failure};
use omniform::{plot, Objective};

const EXAMPLES: &str = "\
Examples:
  omniform plot formations/hexagon-cage.json --out cage.svg
  omniform plot rect.result.json --out rect.png

Draws each module's 24-gon to scale with its id, the docks, the wheel headings as arrows, the
structure origin and axes, and (when every module has a heading) objective, cond, σmax and gap.
Exit status: 0 ok, 2 bad input.";

/// Draw a formation or result file.
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Formation or result file (`-` reads stdin).
    file: PathBuf,
    /// Figure to write: .svg or .png.
    #[arg(long, short)]
    out: PathBuf,
}

pub(super) fn run(args: Args) -> Result<(), Failure> {
    let f = read_formation(&args.file)?;
    let mut caption = plot::Caption::default();
    if let Some(h) = f.headings() {
        let obj = Objective::new(&f.positions(), f.wheel_radius);
        let e = obj.evaluate_svd(&h);
        caption.objective = Some(e.objective);
        caption.cond = Some(e.cond);
        caption.sigma_max = Some(e.sigma_max);
        caption.gap = Some(e.objective - obj.lower_bound());
    }
    plot::draw_formation(&f, &caption, &args.out)
        .with_context(|| format!("cannot draw {}", args.out.display()))?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
