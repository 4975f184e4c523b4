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
    let physics = SectionKind::PhysicsEnergy
        .number()
        .map_or("\"Energy under physics\"".to_string(), |n| format!("§{n}"));
    sec.body = format!(
        "- Two models. Cases 1–4 and the configuration comparison run the kinematic model: the \
         wheels produce V = M⁺Ω exactly, no slip, no motor dynamics (Case 4's payload acts through \
         a lag-and-speed-loss model); there the tracking error does not depend on the headings \
         (M⁺M = I), only the energy does. {physics} and the second half of Case 3 run the dynamic \
         model: a rapier2d rigid body whose wheel loads come from the centre of mass (equal \
         vertical springs, acceleration load transfer), a tyre traction law with a fixed \
         small-slip stiffness capped at μN, DC gear motors under 500 Hz speed loops, docks whose \
         loads come from an elastic split and fail at the paper's magnet limits.\n\
         - Payload: Case 4's degradation with payload comes from the kinematic payload model; \
         {physics} carries the payload as mass on the dynamic model and says what it does to the \
         tracking there, and why.\n\
         - Energy: see {energy}: the optimized headings minimize the worst case, and need not be the \
         cheapest on a given path.\n\
         - Rates: control at 100 Hz with the paper's 20 ms delay; the paper's motors run at 500 Hz.\n\n"
    );
    Ok(sec)
}
