//! `planner-host`: a thin command line over the library (see `cli`).

mod cli;

use clap::Parser;
use std::error::Error;
use std::process::ExitCode;

fn main() -> ExitCode {
    if let Err(e) = planner_host::atomic::remove_temporaries_on_signal() {
        eprintln!("planner-host: error: cannot install the signal handler: {e}");
        return ExitCode::from(1);
    }
    let cli = cli::Cli::parse(); // bad usage exits 2 (clap's own)
    match cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // `planner-host wind | head` closes our stdout early. Like ripgrep, that is a normal end: the
        // reader has what it wanted, so exit 0 without a message.
        Err(e) if is_broken_pipe(e.as_ref()) => ExitCode::SUCCESS,
        Err(e) => {
            // One line naming the file, line or field at fault, then each cause.
            eprintln!("planner-host: error: {}", report(e.as_ref()));
            ExitCode::from(1)
        }
    }
}

/// The error and its `source()` chain, joined by `: `, on one line.
fn report(e: &dyn Error) -> String {
    let mut line = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        line.push_str(": ");
        line.push_str(&c.to_string());
        cause = c.source();
    }
    line.replace('\n', " ")
}

/// Whether an `io::Error` of kind `BrokenPipe` is anywhere in the chain (it is the source of
/// `cli::StdoutError`, but a command may also return it directly).
fn is_broken_pipe(e: &(dyn Error + 'static)) -> bool {
    let mut cause = Some(e);
    while let Some(c) = cause {
        if c.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe) {
            return true;
        }
        cause = c.source();
    }
    false
}
