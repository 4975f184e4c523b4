//! Heading optimization.
