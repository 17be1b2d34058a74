//! `sph-analysis`: droplets, statistics and tracking from H5Part output, a thin shell over
//! [`sph_analysis::cli`].

fn main() -> std::process::ExitCode {
    sph_cli::main("sph-analysis", sph_analysis::cli::run)
}
