//! `nbar`: the command-line tool of the nbar planar-linkage solver (see [`nbar::cli`]).

fn main() -> std::process::ExitCode {
    nbar::cli::main()
}
