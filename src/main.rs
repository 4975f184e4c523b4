//! The `omniform` command line: a thin shell over the library (see `omniform --help`).

/// mimalloc for a sweep, the system allocator otherwise (chosen from the subcommand before
/// `main`; see the module).
#[cfg(not(target_arch = "wasm32"))]
#[global_allocator]
static GLOBAL: allocator::Chosen = allocator::Chosen;

#[cfg(not(target_arch = "wasm32"))]
mod allocator;
mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
