//! Batch sweeps over formations.

pub mod enumerate;
