//! `h5part`: look into H5Part files and join per-rank pieces.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "h5part",
    version,
    about = "Inspect and merge H5Part particle files"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Steps, times, particle counts per phase, attributes and datasets of a file.
    Inspect { file: PathBuf },
    /// Join files holding pieces of the same steps into one file, in the order given.
    Merge {
        out: PathBuf,
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Elements copied at a time (memory is proportional to it).
        #[arg(long, default_value_t = sph_h5part::DEFAULT_READ_CHUNK)]
        chunk: usize,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect { file } => sph_h5part::inspect(&file).map(|i| print!("{i}")),
        Command::Merge { out, inputs, chunk } => sph_h5part::merge(&out, &inputs, chunk),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("h5part: error: {e}");
            ExitCode::FAILURE
        }
    }
}
