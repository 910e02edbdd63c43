//! `planner-host decide`: the command the flight computer would take for one observation, computed by
//! policy-runtime from the table file (the same `decide()` that flies).

use super::inspect::{load, read, unwrap};
use planner_host::report::Decision;
use policy_runtime::{Observation, Position};
use std::path::PathBuf;

/// Flags. The position is either local metres (`--east-m` and `--north-m`) or a GNSS fix (`--lat-deg` and
/// `--lon-deg`).
#[derive(clap::Args, Debug)]
#[command(group(
    clap::ArgGroup::new("position").required(true).multiple(true).args(["east_m", "north_m", "lat_deg", "lon_deg"])
))]
pub struct Args {
    /// The table image, raw or a signed envelope (its table is used; the signature is checked only
    /// with --key).
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// Verify the envelope's signature with this public key first (as `inspect --key`).
    #[arg(long, value_name = "PUB")]
    key: Option<PathBuf>,
    /// Metres east of the grid centre.
    #[arg(long, value_name = "E", allow_hyphen_values = true, value_parser = super::common::f32_value, requires = "north_m", conflicts_with_all = ["lat_deg", "lon_deg"])]
    east_m: Option<f32>,
    /// Metres north of the grid centre.
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = super::common::f32_value, requires = "east_m", conflicts_with_all = ["lat_deg", "lon_deg"])]
    north_m: Option<f32>,
    /// Latitude, degrees north.
    #[arg(long, value_name = "LAT", allow_hyphen_values = true, requires = "lon_deg")]
    lat_deg: Option<f64>,
    /// Longitude, degrees east (west negative).
    #[arg(long, value_name = "LON", allow_hyphen_values = true, requires = "lat_deg")]
    lon_deg: Option<f64>,
    /// Altitude, metres above sea level.
    #[arg(long, value_name = "Z", allow_hyphen_values = true, value_parser = super::common::f32_value)]
    alt_m: f32,
    /// Measured wind toward east, m/s (the way the air moves).
    #[arg(long, value_name = "U", allow_hyphen_values = true, value_parser = super::common::f32_value)]
    wind_east_mps: f32,
    /// Measured wind toward north, m/s.
    #[arg(long, value_name = "V", allow_hyphen_values = true, value_parser = super::common::f32_value)]
    wind_north_mps: f32,
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// Loads the table, decides and prints.
pub fn run(args: Args) -> Result<(), super::CliError> {
    let mut out = super::Out::lock();
    let bytes = read(&args.file)?;
    let (table, _) = unwrap(&args.file, &bytes, args.key.as_deref())?;
    let policy = load(&args.file, table)?;
    let position = match (args.east_m, args.north_m, args.lat_deg, args.lon_deg) {
        (Some(east_m), Some(north_m), _, _) => Position::Local { east_m, north_m },
        (_, _, Some(lat_deg), Some(lon_deg)) => Position::LatLon { lat_deg, lon_deg },
        // clap's group and `requires` make every other combination a usage error (exit 2).
        _ => return Err("give --east-m and --north-m, or --lat-deg and --lon-deg".into()),
    };
    let obs = Observation {
        position,
        alt_m: args.alt_m,
        wind_east_mps: args.wind_east_mps,
        wind_north_mps: args.wind_north_mps,
    };
    let d = Decision::new(&policy, &obs).map_err(|e| format!("{}: no decision: {e}", args.file.display()))?;
    if args.json {
        let mut json = serde_json::to_value(&d)?;
        json["file"] = serde_json::Value::String(args.file.display().to_string());
        out.json(&json)?;
        return Ok(());
    }
    let alt = policy.table().grid.layer_alt_m(d.layer);
    let goal = if d.goal { ", the goal" } else { "" };
    writeln!(
        out,
        "state    cell ({}, {}){goal}, layer {} ({alt} m), {}; state {}",
        d.cell[0],
        d.cell[1],
        d.layer,
        if usize::from(d.observation) == usize::from(policy_runtime::CALM) {
            format!("calm wind (observation {})", d.observation)
        } else {
            format!("wind sector {} (toward {})", d.observation, d.wind_toward)
        },
        d.state
    )?;
    writeln!(out, "command  {} [alphabet entry {}]", d.command, d.entry)?;
    Ok(())
}
