//! `sph-solve`: the command-line shell over the `sph_solver` library ([`sph_solver::cli`]).

use clap::Parser;
use mpi::traits::*;

fn main() {
    let cli = sph_solver::cli::Cli::parse();
    // MPI is initialized for every command (a singleton without mpirun). A failing rank of a
    // parallel job prints its error and aborts the job, so no other rank waits forever.
    let Some(universe) = mpi::initialize() else {
        eprintln!("sph-solve: error: MPI could not be initialized");
        std::process::exit(1);
    };
    let world = universe.world();
    if let Err(e) = sph_solver::cli::run(cli, &world) {
        if world.size() > 1 {
            eprintln!("sph-solve: error (rank {}): {e:#}", world.rank());
            world.abort(1);
        }
        eprintln!("sph-solve: error: {e:#}");
        drop(universe);
        std::process::exit(1);
    }
}
