//! `h5part`: look into H5Part files and join per-rank pieces, a thin shell over
//! [`sph_h5part::cli`].

fn main() -> std::process::ExitCode {
    sph_cli::main("h5part", sph_h5part::cli::run)
}
