//! The sphbench command line (all of it lives in `sphbench::cli`).

fn main() {
    std::process::exit(sphbench::cli::main(std::env::args_os()));
}
