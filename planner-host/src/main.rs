//! `planner-host`: a thin command line over the library (see `cli`).

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    quiet_on_broken_pipe();
    if let Err(e) = planner_host::atomic::remove_temporaries_on_signal() {
        eprintln!("planner-host: error: cannot install the signal handler: {e}");
        return ExitCode::from(1);
    }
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

/// `planner-host wind | head` closes our stdout early: `println!` then panics with a broken pipe. Like
/// ripgrep, treat that as a normal end (exit 0, no message) rather than a crash; every other panic keeps
/// the default report.
fn quiet_on_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.contains("Broken pipe") {
            std::process::exit(0);
        }
        default(info);
    }));
}
