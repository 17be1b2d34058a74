//! `sph-analysis`: droplets, statistics and tracking from H5Part output, a thin shell over
//! [`sph_analysis::cli`].

use clap::Parser;

fn main() -> std::process::ExitCode {
    match sph_analysis::cli::run(sph_analysis::cli::Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sph-analysis: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
