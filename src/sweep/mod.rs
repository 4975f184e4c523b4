//! Batch sweeps over formations: shape enumeration, family specs, output rows and the summary,
//! and the sweep figure. `omniform sweep` (src/cli/sweep.rs) drives them.

pub mod enumerate;
pub mod plot;
pub mod row;
pub mod spec;
