//! The place stage: settles everything the later stages take as given, at t = 0 and without
//! moving anything. The wheel headings are the formation's own, or the optimizer's when it has
//! none; the object, at the structure origin, must fit inside and be unable to escape (the caging
//! check); the formation's origin goes on the trajectory's initial position with its axes at the
//! initial heading ψ(0), so the structure starts on its reference; the starts must not overlap
//! each other or the object, and there must be a module for every slot.

use super::world::World;
use super::{check_cage, slot_positions, validate_start, AggregateError, CageReport};

/// What the place stage fixes.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// Wheel headings, rad, structure frame (as given or optimized; the reorient stage may turn
    /// some by π).
    pub headings: Vec<f64>,
    /// Where the headings come from: "file" or "optimized".
    pub source: &'static str,
    /// The caging check (it passed).
    pub cage: CageReport,
    /// Pose of the structure origin, and of the object, at the start (x m, y m, ψ rad).
    pub origin: [f64; 3],
    /// Every slot's centre in the world once assembled at `origin`, m.
    pub slots: Vec<[f64; 2]>,
    /// Every slot's id (the formation's module ids).
    pub slot_ids: Vec<String>,
}

/// Runs the place stage on the world at t = 0.
pub fn place(world: &World) -> Result<Placement, AggregateError> {
    let formation = world.formation;
    let headings = match formation.headings() {
        Some(h) => (h, "file"),
        None => {
            let objective = crate::Objective::new(&formation.positions(), formation.wheel_radius);
            let optimizer = &world.settings.optimizer;
            let h = crate::optimize::optimize(&objective, optimizer).headings;
            (h, "optimized")
        }
    };
    let cage = check_cage(formation, world.object);
    if let Some(reason) = &cage.reason {
        return Err(AggregateError::NotCaged {
            formation: formation.name.clone(),
            object: world.object.spec(),
            reason: reason.clone(),
        });
    }
    let origin = world.object_pose;
    validate_start(
        world.starts,
        world.diameter(),
        world.object,
        origin,
        "start",
    )?;
    if world.starts.len() < formation.len() {
        return Err(AggregateError::TooFewModules {
            modules: world.starts.len(),
            slots: formation.len(),
        });
    }
    Ok(Placement {
        headings: headings.0,
        source: headings.1,
        cage,
        origin,
        slots: slot_positions(formation, origin),
        slot_ids: formation.modules.iter().map(|m| m.id.clone()).collect(),
    })
}
