//! `planner-host`: a thin command line over the library (see `cli`).

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = cli::Cli::parse(); // bad usage exits 2 (clap's own)
    match cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // One line naming the file, line or field at fault.
            eprintln!("planner-host: error: {}", e.to_string().replace('\n', " "));
            ExitCode::from(1)
        }
    }
}
