//! `sph-view`: rerun recordings of SPH runs, a thin shell over [`sph_viewer::cli`].

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    match sph_viewer::cli::run(sph_viewer::cli::Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sph-view: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
