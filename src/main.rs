//! The `omniform` command line: a thin shell over the library (see `omniform --help`).

/// mimalloc instead of the system allocator: argmin's solvers allocate a parameter vector per
/// step, and a sweep spends about a tenth of its time in glibc's malloc/free otherwise.
#[cfg(not(target_arch = "wasm32"))]
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
