//! The `bodygen` command line; see `bodygen --help`.

fn main() -> std::process::ExitCode {
    bodygen::cli::main()
}
