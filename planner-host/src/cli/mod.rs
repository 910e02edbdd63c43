//! The command line: one file per subcommand, each turning its flags into library settings and printing
//! the library's results. No planning logic lives here.

pub mod common;
pub mod compile;
pub mod compile_timed;
pub mod decide;
pub mod evaluate;
pub mod evaluate_timed;
pub mod export_mdp;
pub mod flash_image;
pub mod inspect;
pub mod inspect_sliced;
pub mod keygen;
pub mod paths;
pub mod plan;
pub mod plan_timed;
pub mod plot;
pub mod reach;
pub mod scenario;
pub mod sources;
pub mod wind;

use clap::{Parser, Subcommand};

/// Plans stratospheric aerostat flights through uncertain winds and compiles the flight policy.
#[derive(Parser, Debug)]
#[command(name = "planner-host", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Print the embedded default scenario (TOML) to edit and pass back with --scenario.
    Scenario(scenario::Args),
    /// Print what a wind file holds: forecast times, members, levels, variables and grid (GRIB2), or stations (CSV).
    Sources(sources::Args),
    /// Print the gridded mean wind and its sector masses that the plan uses.
    Wind(wind::Args),
    /// Build the MDP, solve it and print the most likely path from every start point.
    Plan(plan::Args),
    /// Write the MDP and our solution as a numpy .npz for independent checking.
    ExportMdp(export_mdp::Args),
    /// Solve, encode the policy table for the flight computer and write it (atomically).
    Compile(compile::Args),
    /// Check a policy table with the flight runtime and print its header and alphabet (and, with
    /// --key, verify its signature).
    Inspect(inspect::Args),
    /// Write a table or signed envelope as an Intel HEX image of one flash slot (image and committed record).
    FlashImage(flash_image::Args),
    /// Create an Ed25519 key pair for signing tables: KEY (private, mode 0600) and KEY.pub.
    Keygen(keygen::Args),
    /// Print the command the flight runtime takes from a table for one observation.
    Decide(decide::Args),
    /// Fly every method from every start point in a simulator and print AFT, σ and success rate (Table 5).
    Evaluate(evaluate::Args),
    /// Regional reachability: cells reaching the goal within the deadline, for several u_max (Table 2).
    Reach(reach::Args),
    /// Optimal paths from every start point in 2D and 3D, and the launch-point ranking (Tables 3–4).
    Paths(paths::Args),
    /// Write the SVG figures: heat maps with policy and wind, optimal paths, reachability versus u_max.
    Plot(plot::Args),
}

/// An error for the user: one line (the error and its `source()` chain), exit code 1.
pub type CliError = Box<dyn std::error::Error>;

/// The program's standard output, locked. Every report goes through it with `write!`/`writeln!`
/// (its inherent `write_fmt` is what those macros call), so a failed write is a [`StdoutError`] in
/// the command's `Result`, never a panic as with `println!`: `main` can then tell a reader that went
/// away (a broken pipe, a normal end) from a real failure such as a full disk.
pub struct Out {
    inner: std::io::StdoutLock<'static>,
}

impl Out {
    /// Locks standard output for one command.
    pub fn lock() -> Out {
        Out { inner: std::io::stdout().lock() }
    }

    /// Writes formatted text (the target of `write!(out, ...)`).
    pub fn write_fmt(&mut self, args: std::fmt::Arguments<'_>) -> Result<(), StdoutError> {
        std::io::Write::write_fmt(&mut self.inner, args).map_err(StdoutError)
    }

    /// Writes `value` as pretty-printed JSON and a newline (the `--json` output of every command).
    pub fn json(&mut self, value: &serde_json::Value) -> Result<(), CliError> {
        let text = serde_json::to_string_pretty(value)?;
        Ok(writeln!(self, "{text}")?)
    }

    /// Writes out anything still buffered.
    pub fn flush(&mut self) -> Result<(), StdoutError> {
        std::io::Write::flush(&mut self.inner).map_err(StdoutError)
    }
}

/// Standard output could not be written; the `io::Error` is the source (its kind tells a closed pipe
/// from a full disk).
#[derive(Debug, thiserror::Error)]
#[error("cannot write to standard output")]
pub struct StdoutError(#[source] pub std::io::Error);

/// Runs the parsed command, then flushes standard output so that a late write error is reported too.
pub fn run(cli: Cli) -> Result<(), CliError> {
    dispatch(cli)?;
    Ok(Out::lock().flush()?)
}

fn dispatch(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Scenario(a) => scenario::run(a),
        Command::Sources(a) => sources::run(a),
        Command::Wind(a) => wind::run(a),
        Command::Plan(a) => plan::run(a),
        Command::ExportMdp(a) => export_mdp::run(a),
        Command::Compile(a) => compile::run(a),
        Command::Inspect(a) => inspect::run(a),
        Command::Keygen(a) => keygen::run(a),
        Command::FlashImage(a) => flash_image::run(a),
        Command::Decide(a) => decide::run(a),
        Command::Evaluate(a) => evaluate::run(a),
        Command::Reach(a) => reach::run(a),
        Command::Paths(a) => paths::run(a),
        Command::Plot(a) => plot::run(a),
    }
}
