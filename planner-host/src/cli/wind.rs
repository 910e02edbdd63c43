//! `planner-host wind`: the gridded mean wind of every cell and layer, and its sector masses.

use super::common::ScenarioArg;
use planner_host::grid::Geometry;
use planner_host::wind::{sounding::from_direction_deg, WindModel, WindSource};
use serde::Serialize;

/// Flags.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    scenario: ScenarioArg,
    /// 3d (every layer) or 2d (the station altitude only).
    #[arg(long, value_enum, default_value = "3d")]
    mode: planner_host::scenario::Mode,
    /// One JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// Bytes a row takes with `--json`, bounded: its pretty-printed text is about 510 bytes on the default
/// scenario, and the `serde_json` value tree built before it somewhat more.
const JSON_ROW_BYTES: usize = 2048;

#[derive(Serialize)]
struct CellRow {
    ix: u16,
    iy: u16,
    iz: usize,
    alt_m: f64,
    east_mps: f64,
    north_mps: f64,
    speed_mps: f64,
    from_deg: f64,
    sector_mass: [f64; 8],
    /// P(calm): the measured speed below `platform.calm_wind_mps` (the observation "calm").
    calm_mass: f64,
}

/// Prints the wind.
pub fn run(args: Args) -> Result<(), super::CliError> {
    let mut out = super::Out::lock();
    let scenario = args.scenario.load()?;
    let geometry = Geometry::new(&scenario, args.mode);
    // Per cell: the row, and with --json its value tree and text.
    let row_bytes = std::mem::size_of::<CellRow>() + if args.json { JSON_ROW_BYTES } else { 0 };
    planner_host::memory::check_wind(&geometry, row_bytes, planner_host::memory::machine_bytes())?;
    let model = WindModel::build(&scenario, &geometry)?;
    let rows: Vec<CellRow> = (0..geometry.cells())
        .map(|cell| {
            let (column, iz) = geometry.cell_parts(cell);
            let (ix, iy) = geometry.column_xy(column);
            let w = &model.cells[cell];
            CellRow {
                ix,
                iy,
                iz,
                alt_m: geometry.layer_alt_m[iz],
                east_mps: w.mean_mps.x,
                north_mps: w.mean_mps.y,
                speed_mps: w.speed_mps,
                from_deg: from_direction_deg(w.mean_mps),
                sector_mass: w.sector_mass,
                calm_mass: w.calm_mass(scenario.platform.calm_wind_mps),
            }
        })
        .collect();
    if args.json {
        let mut json = serde_json::json!({
            "soundings": model.source.origin(),
            "kappa": scenario.wind.kappa,
            "rho": scenario.wind.rho,
            "calm_wind_mps": scenario.platform.calm_wind_mps,
            "sectors": ["N", "NE", "E", "SE", "S", "SW", "W", "NW"],
            "cells": rows,
        });
        match &model.source {
            WindSource::Soundings(s) => {
                json["stations"] = s.stations.iter().map(|s| s.id.clone()).collect::<Vec<_>>().into();
            }
            WindSource::Forecast(f) => json["provenance"] = serde_json::to_value(f)?,
        }
        out.json(&json)?;
        return Ok(());
    }
    let what = match &model.source {
        WindSource::Soundings(s) => format!("{} stations", s.stations.len()),
        WindSource::Forecast(f) => format!(
            "{}, valid {}, run {}{}{}, levels {:?} hPa",
            f.format,
            f.valid_time.as_deref().unwrap_or("unknown"),
            f.reference_time.as_deref().unwrap_or("unknown"),
            f.member.map(|m| format!(", member {m}")).unwrap_or_default(),
            f.heights.as_ref().map(|h| format!(", heights from {h}")).unwrap_or_default(),
            f.levels_used_hpa
        ),
    };
    writeln!(
        out,
        "# mean wind from {} ({what}), κ = {}, ρ = {}; east/north = where the air moves, from = where it blows from",
        model.source.origin(),
        scenario.wind.kappa,
        scenario.wind.rho
    )?;
    writeln!(out, "# sector masses P(k|cell) of the direction the air moves toward: N NE E SE S SW W NW;")?;
    writeln!(
        out,
        "# P(calm): the measured speed below platform.calm_wind_mps = {} m/s (an observation of its own)",
        scenario.platform.calm_wind_mps
    )?;
    writeln!(out, "  ix  iy  iz    alt_m  east_mps north_mps speed_mps from_deg  P(N)  P(NE)  P(E)  P(SE)  P(S)  P(SW)  P(W)  P(NW) P(calm)")?;
    for r in rows {
        let masses: Vec<String> = r.sector_mass.iter().map(|m| format!("{m:.3}")).collect();
        writeln!(
            out,
            "{:4} {:3} {:3} {:8.0} {:9.3} {:9.3} {:9.3} {:8.1}  {} {:.3}",
            r.ix,
            r.iy,
            r.iz,
            r.alt_m,
            r.east_mps,
            r.north_mps,
            r.speed_mps,
            r.from_deg,
            masses.join(" "),
            r.calm_mass
        )?;
    }
    Ok(())
}
