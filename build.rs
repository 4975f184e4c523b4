//! Links the `omniform` executable as a non-PIE program on Linux with glibc.
//!
//! A position-independent executable needs about 8,700 relative relocations at every start
//! (tables of pointers: clap's command tree, trait objects, formatting), which the dynamic loader
//! applies and which copy-on-write the pages they touch. Without PIE the linker resolves them
//! once: `omniform --version` took 1.27 ms instead of 1.37 ms (median of 150 runs, load 4),
//! a measurable share of a short `optimize` run. The code is still compiled position-independent,
//! so the library (and the Python extension built from it) is unchanged; only the executable's
//! own address is no longer randomized, which matters little for a program that reads local files.

fn main() {
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let env = std::env::var("CARGO_CFG_TARGET_ENV").unwrap_or_default();
    if os == "linux" && env == "gnu" {
        println!("cargo:rustc-link-arg-bins=-no-pie");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
