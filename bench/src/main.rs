//! `sph-bench`: the command-line shell over [`sph_bench::cli`].

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    match sph_bench::cli::run(sph_bench::cli::Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sph-bench: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
