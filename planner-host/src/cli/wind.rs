//! `planner-host wind`: the gridded mean wind of every cell and layer, and its sector masses; with
//! `wind.uncertainty = "ensemble"` also each cell's κ and ρ estimated from the members (`wind/ensemble.rs`).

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
    /// The cell's κ, rad⁻², when estimated from an ensemble's members (absent otherwise: `wind.kappa`).
    #[serde(skip_serializing_if = "Option::is_none")]
    kappa: Option<f64>,
    /// The cell's ρ, when estimated from an ensemble's members (absent otherwise: `wind.rho`).
    #[serde(skip_serializing_if = "Option::is_none")]
    rho: Option<f64>,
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
    // The members whose spread gave κ and ρ per cell (`None`: the scenario's fixed κ and ρ).
    let members = match &model.source {
        WindSource::Forecast(f) => f.ensemble_members.clone(),
        WindSource::Soundings(_) => None,
    };
    let ensemble = members.is_some();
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
                kappa: ensemble.then_some(w.kappa),
                rho: ensemble.then_some(w.rho),
            }
        })
        .collect();
    if args.json {
        let mut json = serde_json::json!({
            "soundings": model.source.origin(),
            // With an ensemble κ and ρ are per cell (each row's `kappa`, `rho`), the scenario's unused.
            "uncertainty": if ensemble { "ensemble" } else { "fixed" },
            "kappa": if ensemble { None } else { Some(scenario.wind.kappa) },
            "rho": if ensemble { None } else { Some(scenario.wind.rho) },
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
    let spread = match &members {
        Some(m) => format!("κ, ρ per cell from the spread of members {m:?}"),
        None => format!("κ = {}, ρ = {}", scenario.wind.kappa, scenario.wind.rho),
    };
    writeln!(
        out,
        "# mean wind from {} ({what}), {spread}; east/north = where the air moves, from = where it blows from",
        model.source.origin(),
    )?;
    writeln!(out, "# sector masses P(k|cell) of the direction the air moves toward: N NE E SE S SW W NW;")?;
    writeln!(
        out,
        "# P(calm): the measured speed below platform.calm_wind_mps = {} m/s (an observation of its own)",
        scenario.platform.calm_wind_mps
    )?;
    let header = "  ix  iy  iz    alt_m  east_mps north_mps speed_mps from_deg  P(N)  P(NE)  P(E)  P(SE)  P(S)  P(SW)  P(W)  P(NW) P(calm)";
    writeln!(out, "{header}{}", if ensemble { "   kappa    rho" } else { "" })?;
    for r in rows {
        let masses: Vec<String> = r.sector_mass.iter().map(|m| format!("{m:.3}")).collect();
        let spread = match (r.kappa, r.rho) {
            (Some(kappa), Some(rho)) => format!(" {kappa:8.3} {rho:6.4}"),
            _ => String::new(),
        };
        writeln!(
            out,
            "{:4} {:3} {:3} {:8.0} {:9.3} {:9.3} {:9.3} {:8.1}  {} {:.3}{spread}",
            r.ix,
            r.iy,
            r.iz,
            r.alt_m,
            r.east_mps,
            r.north_mps,
            r.speed_mps,
            r.from_deg,
            masses.join(" "),
            r.calm_mass,
        )?;
    }
    Ok(())
}
