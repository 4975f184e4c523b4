//! omniform in the browser: wasm-bindgen functions over the library's command layer.
//!
//! Every function takes JSON text (a formation or result file in the file schema, and an options
//! object whose fields mirror the command line's options) and returns JSON text; a failure is
//! thrown to JavaScript as a string, the library's own message (it names the file and field).
//! Like the CLI and the Python package, each function builds the request of `omniform::command`,
//! runs it and serializes its report: the result file is byte for byte the CLI's `--out` file
//! for the same inputs and seed, apart from the measured `elapsed_s`.
//!
//! The same functions are plain Rust (see [`api`]), so they are tested natively with `cargo test`.

pub mod api;
pub mod options;

use wasm_bindgen::prelude::*;

/// The library's version.
#[wasm_bindgen]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_string()
}

/// Validates a formation file's text (`source` names it in errors); the formation's drawing data.
#[wasm_bindgen]
pub fn validate(formation: &str, source: &str) -> Result<String, String> {
    api::validate(formation, source)
}

/// `optimize` on a formation file's text with `options` (JSON); the result file and its figures.
#[wasm_bindgen]
pub fn optimize(formation: &str, source: &str, options: &str) -> Result<String, String> {
    api::optimize(formation, source, options)
}

/// `simulate` on a result file's text with `options` (JSON); the report and a thinned time series.
#[wasm_bindgen]
pub fn simulate(result: &str, source: &str, options: &str) -> Result<String, String> {
    api::simulate(result, source, options)
}

/// `compare` on a formation or result file's text with `options` (JSON); the CLI's JSON report.
#[wasm_bindgen]
pub fn compare(formation: &str, source: &str, options: &str) -> Result<String, String> {
    api::compare(formation, source, options)
}

/// `export` of a result file's text with `options` (JSON: `format`, `actuator`, `physics`): MJCF or
/// URDF (`export` is a JavaScript keyword, hence the name).
#[wasm_bindgen]
pub fn export_model(result: &str, source: &str, options: &str) -> Result<String, String> {
    api::export(result, source, options)
}

/// Σω² per unit speed (rad²/s per (m/s)²) against translation direction for the file's headings.
#[wasm_bindgen]
pub fn directions(result: &str, source: &str, count: usize) -> Result<String, String> {
    api::directions(result, source, count)
}

/// The module centers (m) of generated sweep shapes by name (a JSON array of names).
#[wasm_bindgen]
pub fn shapes(names: &str) -> Result<String, String> {
    api::shapes(names)
}
