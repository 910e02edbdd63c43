//! `planner-host scenario`: prints the embedded default scenario.

/// No flags.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Prints the default scenario TOML, comments included.
pub fn run(_: Args) -> Result<(), super::CliError> {
    let mut out = super::Out::lock();
    write!(out, "{}", planner_host::scenario::DEFAULT_TOML)?;
    Ok(())
}
