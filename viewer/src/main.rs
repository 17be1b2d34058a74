//! `sph-view`: rerun recordings of SPH runs, a thin shell over [`sph_viewer::cli`].

fn main() -> std::process::ExitCode {
    sph_cli::main("sph-view", sph_viewer::cli::run)
}
