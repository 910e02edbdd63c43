//! `planner-host plot`: writes the SVG figures (paper Figs. 13–15 and reachability versus u_max).

use super::common::ScenarioArg;
use planner_host::analysis::reach::reach_map;
use planner_host::memory::Work;
use planner_host::pipeline::{Plan, Progress};
use planner_host::plot::{self, figures, Curve};
use planner_host::scenario::{Mode, Objective};
use std::path::PathBuf;

/// Flags.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    scenario: ScenarioArg,
    /// Folder to write the SVG files into (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Layer of the 3D heat map (default: the station layer).
    #[arg(long, value_name = "L")]
    layer: Option<u16>,
    /// Thrust levels of the 2D heat maps (Fig. 13), m/s.
    #[arg(long, value_name = "MPS,...", value_delimiter = ',', default_value = "0,2,5", allow_hyphen_values = true)]
    umax_2d: Vec<f64>,
    /// Thrust levels of the reachability curves, m/s.
    #[arg(
        long,
        value_name = "MPS,...",
        value_delimiter = ',',
        default_value = "0,1,2,3,4,5",
        allow_hyphen_values = true
    )]
    umax: Vec<f64>,
    /// Reward: paper or time. Default: the scenario's solver.objective.
    #[arg(long, value_enum)]
    objective: Option<Objective>,
    /// Instead of planning, draw `map.svg` from GeoJSON maps written by `reach` / `paths --geojson`
    /// (repeatable: cells of one file, paths of another).
    #[arg(long, value_name = "FILE")]
    geojson: Vec<PathBuf>,
    /// The plan of the maps to draw, e.g. "3D u_max 5" (default: each file's last).
    #[arg(long, value_name = "LABEL", requires = "geojson")]
    plan: Option<String>,
}

/// Draws `map.svg` from the GeoJSON files.
fn map_from_geojson(args: &Args) -> Result<(), super::CliError> {
    let mut layers = plot::GeoLayers::default();
    for file in &args.geojson {
        let text = std::fs::read_to_string(file).map_err(|e| format!("{}: cannot read: {e}", file.display()))?;
        layers
            .add_geojson(&text, args.plan.as_deref())
            .map_err(|e| format!("{}: not a GeoJSON map: {e}", file.display()))?;
    }
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: cannot create: {e}", args.out.display()))?;
    let title = "reachable cells (E[T]), most likely paths, goal and start points";
    let written = plot::map(&args.out.join("map.svg"), title, &layers)?;
    writeln!(super::Out::lock(), "{}", written.display())?;
    Ok(())
}

fn label(u: f64) -> String {
    format!("{u}").replace('.', "p")
}

/// Plans, draws and lists the files written.
pub fn run(args: Args) -> Result<(), super::CliError> {
    if !args.geojson.is_empty() {
        return map_from_geojson(&args);
    }
    let mut out = super::Out::lock();
    let base = args.scenario.load()?;
    let objective = args.objective.unwrap_or(base.solver.objective);
    let deadline_h = base.evaluation.reach_deadline_h;
    let probability = base.evaluation.reach_probability;
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: cannot create: {e}", args.out.display()))?;
    let mut written = Vec::new();
    let mut curves = vec![
        Curve { name: "2D (station altitude)".into(), points: Vec::new() },
        Curve { name: "3D (altitude band)".into(), points: Vec::new() },
    ];
    let mut umax_all: Vec<f64> = args.umax.iter().chain(&args.umax_2d).copied().collect();
    umax_all.push(base.platform.umax_mps);
    umax_all.sort_by(f64::total_cmp);
    umax_all.dedup();
    let alt = base.grid.station_alt_m;
    let plans_2d =
        Plan::over_umax(Work::Plot, &base, objective, umax_all.iter().map(|&u| (Mode::TwoD, u)), Progress::Terminal);
    for (&u, plan) in umax_all.iter().zip(plans_2d) {
        let plan = plan?;
        let (map, arrival) = reach_map(&plan, deadline_h, probability);
        if args.umax.contains(&u) {
            curves[0].points.push((u, 100.0 * map.row().share));
        }
        if args.umax_2d.contains(&u) {
            let title = format!("2D, u_max {u} m/s, {alt} m: expected flight time, policy and wind");
            let heat = figures::heat_map(&plan, &arrival, 0, probability, &title);
            written.push(plot::heat_map(&args.out.join(format!("fig13_2d_umax{}.svg", label(u))), &heat)?);
        }
    }
    let umax_3d: Vec<f64> =
        umax_all.iter().copied().filter(|u| args.umax.contains(u) || *u == base.platform.umax_mps).collect();
    let plans_3d =
        Plan::over_umax(Work::Plot, &base, objective, umax_3d.iter().map(|&u| (Mode::ThreeD, u)), Progress::Terminal);
    for (&u, plan) in umax_3d.iter().zip(plans_3d) {
        let plan = plan?;
        let is_main = u == base.platform.umax_mps;
        let (map, arrival) = reach_map(&plan, deadline_h, probability);
        if args.umax.contains(&u) {
            curves[1].points.push((u, 100.0 * map.row().share));
        }
        if is_main {
            let g = &plan.geometry;
            let layer = args.layer.unwrap_or(g.station_layer);
            if usize::from(layer) >= g.layers() {
                return Err(format!("--layer: {layer} is not a layer (0..{})", g.layers() - 1).into());
            }
            let layer_alt = g.layer_alt_m[usize::from(layer)];
            let title =
                format!("3D, u_max {u} m/s, layer {layer} ({layer_alt} m): expected flight time, policy and wind");
            let heat = figures::heat_map(&plan, &arrival, usize::from(layer), probability, &title);
            written.push(plot::heat_map(&args.out.join(format!("fig14_3d_layer{layer}.svg")), &heat)?);
            let traces = figures::traces(&plan);
            let grid = (g.grid.nx, g.grid.ny, f64::from(g.grid.cell_m) / 1000.0);
            let goal = [g.goal.0, g.goal.1];
            written.push(plot::planform(
                &args.out.join("fig15_paths_planform.svg"),
                &format!("3D most likely paths, u_max {u} m/s"),
                grid,
                goal,
                &traces,
            )?);
            let band = (g.layer_alt_m[0], g.layer_alt_m[g.layers() - 1]);
            written.push(plot::altitude(
                &args.out.join("fig15_paths_altitude.svg"),
                &format!("3D most likely paths, u_max {u} m/s: altitude versus time"),
                band,
                &traces,
            )?);
        }
    }
    written.push(plot::reach_curves(
        &args.out.join("reachability_vs_umax.svg"),
        &format!("cells reaching the goal within {deadline_h} h with probability ≥ {probability}"),
        &curves,
    )?);
    for path in &written {
        writeln!(out, "{}", path.display())?;
    }
    Ok(())
}
