//! `sph-surface`: the command-line shell over the `sph_surface` library
//! ([`sph_surface::cli`]).

use clap::Parser;

fn main() {
    if let Err(e) = sph_surface::cli::run(sph_surface::cli::Cli::parse()) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
