//! Report section: where this study differs from the paper (model, energy claim, rates).

use super::{Context, ReproduceError, Section, SectionKind};

/// Runs the section; it refers to the configuration comparison by that section's number.
pub(super) fn section(_ctx: &mut Context) -> Result<Section, ReproduceError> {
    let mut sec = Section::new("Where we differ from the paper");
    let energy = SectionKind::Configurations
        .number()
        .map_or("the configuration comparison".to_string(), |n| {
            format!("§{n}")
        });
    sec.body = format!(
        "- Kinematic simulation only: no wheel slip (except the payload model), no motor dynamics; \
         with ideal kinematics the structure's tracking error does not depend on the headings \
         (M⁺M = I), only the energy does.\n\
         - Energy: see {energy}: the optimized headings minimize the worst case, and need not be the \
         cheapest on a given path.\n\
         - Rates: control at 100 Hz with the paper's 20 ms delay; the paper's motors run at 500 Hz.\n\n"
    );
    Ok(sec)
}
