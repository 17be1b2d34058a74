//! `sph-bench`: the command-line shell over [`sph_bench::cli`].

fn main() -> std::process::ExitCode {
    sph_cli::main("sph-bench", sph_bench::cli::run)
}
