//! `planner-host sources FILE`: what a wind file holds — for a GRIB2 forecast its forecasts (reference
//! and valid time, ensemble member), variables, isobaric levels and grid; for a NetCDF file its times,
//! members, levels, variables and grid; for CSV soundings its stations; for an IGRA2 or Wyoming CSV file
//! its sounding times (a Wyoming TEXT:LIST table has none).

use planner_host::scenario::WindFormat;
use planner_host::wind::grib2::{FieldGrid, Inventory};
use planner_host::wind::igra2::{self, Igra2Kind};
use planner_host::wind::station_source::UtcTime;
use planner_host::wind::{wyoming, Soundings};
use std::path::PathBuf;

/// Flags.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The file (GRIB2 or NetCDF forecast, or CSV soundings).
    file: PathBuf,
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// The file's first 4 bytes (fewer for a shorter file).
fn magic(path: &std::path::Path) -> Result<Vec<u8>, super::CliError> {
    use std::io::Read;
    let mut magic = [0u8; 4];
    let mut file = std::fs::File::open(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let n = file.read(&mut magic).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    Ok(magic[..n].to_vec())
}

/// NetCDF classic (`CDF` 1, 2 or 5) or NetCDF-4 (HDF5).
fn is_netcdf(magic: &[u8]) -> bool {
    matches!(magic, [b'C', b'D', b'F', 1 | 2 | 5] | [0x89, b'H', b'D', b'F'])
}

#[cfg(feature = "netcdf")]
fn run_netcdf(args: &Args, out: &mut super::Out) -> Result<(), super::CliError> {
    let file = planner_host::wind::netcdf::NetcdfFile::open(&args.file)
        .map_err(planner_host::wind::gridded::GriddedError::from)
        .map_err(planner_host::wind::SoundingError::from)?;
    let s = file.summary();
    if args.json {
        return out.json(&serde_json::json!({"file": file.file, "format": "netcdf", "summary": s}));
    }
    let g = &s.grid;
    writeln!(out, "{}: netcdf, {} time(s), {} member(s)", file.file, s.times.len(), s.members.len())?;
    writeln!(out, "  times {}", s.times.join(" "))?;
    if !s.members.is_empty() {
        let m: Vec<String> = s.members.iter().map(|m| m.to_string()).collect();
        writeln!(out, "  members {}", m.join(" "))?;
    }
    let levels: Vec<String> = s.levels_hpa.iter().map(|l| l.to_string()).collect();
    writeln!(out, "  levels (hPa) {}", levels.join(" "))?;
    writeln!(out, "  variables {}", s.variables.join(" "))?;
    let heights = match &s.geopotential {
        Some(z) => format!("geopotential {z} / 9.80665"),
        None => "no geopotential: heights from the pressure (US Standard Atmosphere 1976)".into(),
    };
    writeln!(out, "  wind {} {}; {heights}", s.wind_variables[0], s.wind_variables[1])?;
    write_grid(out, g)
}

#[cfg(not(feature = "netcdf"))]
fn run_netcdf(args: &Args, _: &mut super::Out) -> Result<(), super::CliError> {
    Err(format!("{}: this build has no NetCDF support: rebuild with --features netcdf", args.file.display()).into())
}

/// One line describing a latitude/longitude grid.
fn write_grid(out: &mut super::Out, g: &planner_host::wind::gridded::LatLonGrid) -> Result<(), super::CliError> {
    writeln!(
        out,
        "  grid {} × {} lat/lon, first point {} N {} E, steps {}° east, {}° north{}{}",
        g.ni,
        g.nj,
        g.lat_first_deg,
        g.lon_first_deg,
        g.di_deg,
        g.dj_deg,
        if g.lats_deg.is_some() { " (mean; rows unevenly spaced)" } else { "" },
        if g.is_global() { ", global in longitude" } else { "" }
    )?;
    Ok(())
}

/// The format and sounding times of an IGRA2 or Wyoming file, told by its first line (an IGRA2 header
/// starts with `#`; a Wyoming reply's header with `time,longitude,latitude`; a Wyoming TEXT:LIST table
/// with a rule of dashes over `PRES HGHT`, and it lists no time);
/// `None` for anything else (read as the project's CSV).
fn station_times(origin: &str, text: &str) -> Result<Option<(WindFormat, Vec<UtcTime>)>, super::CliError> {
    let first = text.lines().next().unwrap_or("");
    let second = text.lines().nth(1).unwrap_or("");
    if first.trim().starts_with("---") && second.split_whitespace().take(2).eq(["PRES", "HGHT"]) {
        // A TEXT:LIST table has no time: the scenario gives it (and the station and its position).
        return Ok(Some((WindFormat::WyomingList, Vec::new())));
    }
    if first.starts_with("time,longitude,latitude") {
        return Ok(Some((WindFormat::WyomingCsv, wyoming::list_times(origin, text)?)));
    }
    if first.starts_with('#') {
        // The raw format's header is 71 characters (it ends with the position); the derived format's
        // is longer (its derived parameters) and carries no position.
        let (format, kind) = if first.trim_end().len() <= 71 {
            (WindFormat::Igra2, Igra2Kind::Data)
        } else {
            (WindFormat::Igra2Derived, Igra2Kind::Derived { lat_deg: 0.0, lon_deg: 0.0 })
        };
        return Ok(Some((format, igra2::list_times(origin, text, kind)?)));
    }
    Ok(None)
}

/// Prints what the file holds.
pub fn run(args: Args) -> Result<(), super::CliError> {
    let mut out = super::Out::lock();
    let magic = magic(&args.file)?;
    if is_netcdf(&magic) {
        return run_netcdf(&args, &mut out);
    }
    if magic != b"GRIB" {
        let origin = args.file.display().to_string();
        let text = std::fs::read_to_string(&args.file).map_err(|e| format!("{origin}: cannot read: {e}"))?;
        if let Some((format, times)) = station_times(&origin, &text)? {
            let times: Vec<String> = times.iter().map(ToString::to_string).collect();
            if args.json {
                return out.json(&serde_json::json!({"file": origin, "format": format, "times": times}));
            }
            if format == WindFormat::WyomingList {
                writeln!(
                    out,
                    "{origin}: {format} table of one sounding, naming no station, time or position (give wind.stations, wind.time and wind.station_position_deg)"
                )?;
                return Ok(());
            }
            writeln!(out, "{origin}: {format} soundings of one station, {} time(s)", times.len())?;
            for t in &times {
                writeln!(out, "  {t}")?;
            }
            return Ok(());
        }
        let soundings = Soundings::load(&origin, None, &[])?;
        let stations: Vec<serde_json::Value> = soundings
            .stations
            .iter()
            .map(|s| serde_json::json!({"id": s.id, "lat_deg": s.lat_deg, "lon_deg": s.lon_deg, "levels": s.levels.len()}))
            .collect();
        if args.json {
            return out.json(&serde_json::json!({"file": soundings.origin, "format": "csv", "stations": stations}));
        }
        writeln!(out, "{}: csv soundings, {} stations", soundings.origin, soundings.stations.len())?;
        for s in &soundings.stations {
            writeln!(out, "  {} at {} N {} E: {} levels", s.id, s.lat_deg, s.lon_deg, s.levels.len())?;
        }
        return Ok(());
    }
    let inventory = Inventory::scan(&args.file)?;
    let summary = inventory.summary();
    if args.json {
        return out.json(&serde_json::json!({
            "file": inventory.file,
            "format": "grib2",
            "bytes": inventory.bytes,
            "messages": inventory.messages,
            "other_fields": inventory.other,
            "forecasts": summary,
        }));
    }
    writeln!(
        out,
        "{}: grib2, {} bytes, {} messages ({} u/v/gh fields on isobaric levels, {} others), {} forecast(s)",
        inventory.file,
        inventory.bytes,
        inventory.messages,
        inventory.fields.len(),
        inventory.other,
        summary.len()
    )?;
    for f in &summary {
        let member = f.member.map(|m| format!(", member {m}")).unwrap_or_default();
        writeln!(out, "valid {} (run {}{member}): {} messages", f.valid_time, f.reference_time, f.messages)?;
        let names: Vec<&str> = f.variables.iter().map(|v| v.name()).collect();
        writeln!(out, "  variables {}", names.join(" "))?;
        let levels: Vec<String> = f.levels_hpa.iter().map(|l| l.to_string()).collect();
        writeln!(out, "  levels (hPa) {}", levels.join(" "))?;
        for grid in &f.grids {
            match grid {
                FieldGrid::LatLon(g) => write_grid(&mut out, g)?,
                FieldGrid::Unsupported(reason) => writeln!(out, "  grid: {reason}")?,
            }
        }
    }
    Ok(())
}
