//! `planner-host decide`: the command the flight computer would take for one observation, computed by
//! policy-runtime from the table file (the same `decide()` that flies). A time-sliced table (format
//! version 3) needs the time (`--time` or `--time-unix-s`) and answers with `SlicedPolicy::decide_at`;
//! a static table ignores a time given (and `--json` says so).

use super::inspect::{load_any, read, unwrap};
use planner_host::report::Decision;
use policy_runtime::{AnyPolicy, Observation, Position};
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
    /// The time of the observation, RFC 3339 (`2010-06-01T05:30:00Z`; fractions of a second are
    /// dropped): required for a time-sliced table, ignored by a static one.
    #[arg(long, value_name = "RFC3339", value_parser = utc_seconds, conflicts_with = "time_unix_s")]
    time: Option<i64>,
    /// The time of the observation, UTC seconds since 1970-01-01 (as --time).
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    time_unix_s: Option<i64>,
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// An RFC 3339 time as UTC seconds since 1970-01-01 (rounded down to the second).
fn utc_seconds(text: &str) -> Result<i64, String> {
    chrono::DateTime::parse_from_rfc3339(text.trim())
        .map(|t| t.timestamp())
        .map_err(|e| format!("not an RFC 3339 time ({e}): {text:?}"))
}

/// Loads the table, decides and prints.
pub fn run(args: Args) -> Result<(), super::CliError> {
    let mut out = super::Out::lock();
    let bytes = read(&args.file)?;
    let (table, _) = unwrap(&args.file, &bytes, args.key.as_deref())?;
    let any = load_any(&args.file, table)?;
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
    let time = args.time.or(args.time_unix_s);
    let no_decision = |e| format!("{}: no decision: {e}", args.file.display());
    let (d, slice, grid) = match &any {
        AnyPolicy::Static(policy) => (Decision::new(policy, &obs).map_err(no_decision)?, None, policy.table().grid),
        AnyPolicy::Sliced(policy) => {
            let Some(t) = time else {
                return Err(format!(
                    "{}: a time-sliced table needs the time of the observation: give --time RFC3339 or --time-unix-s N",
                    args.file.display()
                )
                .into());
            };
            let (slice, d) = Decision::at(policy, t, &obs).map_err(no_decision)?;
            (d, Some(slice), policy.table().grid)
        }
        _ => return Err(format!("{}: a table kind this build cannot decide with", args.file.display()).into()),
    };
    if args.json {
        let mut json = serde_json::to_value(&d)?;
        json["file"] = serde_json::Value::String(args.file.display().to_string());
        json["time_sliced"] = slice.is_some().into();
        json["slice"] = slice.into();
        json["time_unix_s"] = time.into();
        json["time_used"] = (time.is_some() && slice.is_some()).into();
        if time.is_some() && slice.is_none() {
            json["note"] = "a static table holds one policy for all times: the time was ignored".into();
        }
        out.json(&json)?;
        return Ok(());
    }
    if let Some(slice) = slice {
        writeln!(out, "time     slice {slice} of the time-sliced table")?;
    } else if time.is_some() {
        writeln!(out, "time     ignored: a static table holds one policy for all times")?;
    }
    let alt = grid.layer_alt_m(d.layer);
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
