//! `sph-surface`: the command-line shell over the `sph_surface` library
//! ([`sph_surface::cli`]).

fn main() -> std::process::ExitCode {
    sph_cli::main("sph-surface", sph_surface::cli::run)
}
