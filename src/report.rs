//! Result files and checks.
