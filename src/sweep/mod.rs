//! Batch sweeps over formations.
