//! `planner-host sources FILE`: what a wind file holds — for a GRIB2 forecast its forecasts (reference
//! and valid time, ensemble member), variables, isobaric levels and grid; for CSV soundings its stations; for an IGRA2 or Wyoming file its sounding times.

use planner_host::scenario::WindFormat;
use planner_host::wind::grib2::{FieldGrid, Inventory};
use planner_host::wind::igra2::{self, Igra2Kind};
use planner_host::wind::station_source::UtcTime;
use planner_host::wind::{wyoming, Soundings};
use std::path::PathBuf;

/// Flags.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The file (GRIB2 forecast, or CSV soundings).
    file: PathBuf,
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
}

fn is_grib(path: &std::path::Path) -> Result<bool, super::CliError> {
    use std::io::Read;
    let mut magic = [0u8; 4];
    let mut file = std::fs::File::open(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let n = file.read(&mut magic).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    Ok(n == 4 && &magic == b"GRIB")
}

/// The format and sounding times of an IGRA2 or Wyoming file, told by its first line (an IGRA2 header
/// starts with `#`; a Wyoming reply's header with `time,longitude,latitude`);
/// `None` for anything else (read as the project's CSV).
fn station_times(origin: &str, text: &str) -> Result<Option<(WindFormat, Vec<UtcTime>)>, super::CliError> {
    let first = text.lines().next().unwrap_or("");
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
    if !is_grib(&args.file)? {
        let origin = args.file.display().to_string();
        let text = std::fs::read_to_string(&args.file).map_err(|e| format!("{origin}: cannot read: {e}"))?;
        if let Some((format, times)) = station_times(&origin, &text)? {
            let times: Vec<String> = times.iter().map(ToString::to_string).collect();
            if args.json {
                return out.json(&serde_json::json!({"file": origin, "format": format, "times": times}));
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
                FieldGrid::LatLon(g) => writeln!(
                    out,
                    "  grid {} × {} lat/lon, first point {} N {} E, steps {}° east, {}° north{}",
                    g.ni,
                    g.nj,
                    g.lat_first_deg,
                    g.lon_first_deg,
                    g.di_deg,
                    g.dj_deg,
                    if g.is_global() { ", global in longitude" } else { "" }
                )?,
                FieldGrid::Unsupported(reason) => writeln!(out, "  grid: {reason}")?,
            }
        }
    }
    Ok(())
}
