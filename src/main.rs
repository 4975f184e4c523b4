//! The `omniform` command line: a thin shell over the library (see `omniform --help`).

fn main() -> std::process::ExitCode {
    omniform::cli::main()
}
