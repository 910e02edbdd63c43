//! The data of the figures, from solved plans.

use super::{HeatMap, Trace};
use crate::analysis::paths::{most_likely_path, LikelyPath};
use crate::analysis::reach::Arrival;
use crate::mdp::actions::{split, thrust_mps};
use crate::mdp::most_probable;
use crate::pipeline::Plan;

/// The heat map of `layer` of a plan: `E[T | T ≤ mission limit]` from `arrival` where the flight
/// arrives within the mission limit with probability at least `probability` (grey elsewhere: a mean
/// over rare arrivals would look like a good cell), the policy's mean ground velocity (mean wind +
/// thrust of the action taken for the cell's most probable wind sector) and the mean wind.
pub fn heat_map(plan: &Plan, arrival: &Arrival, layer: usize, probability: f64, title: &str) -> HeatMap {
    let g = &plan.geometry;
    let mut map = HeatMap {
        title: title.to_string(),
        nx: g.grid.nx,
        ny: g.grid.ny,
        cell_km: f64::from(g.grid.cell_m) / 1000.0,
        values_h: Vec::new(),
        value_label: "expected flight time (h)".to_string(),
        no_value_label: format!("arrival within {} h less likely than {probability}", arrival.limit_h),
        policy: Vec::new(),
        wind_mps: Vec::new(),
        goal: [g.goal.0, g.goal.1],
        starts: plan.scenario.starts.iter().map(|s| (s.name.clone(), s.cell)).collect(),
    };
    for column in 0..g.columns() {
        let cell = g.cell(column, layer);
        let wind = plan.wind.cells[cell].mean_mps;
        let k = most_probable(plan.mdp.observation_mass(cell));
        let arrow = plan.solution.policy[g.state(cell, k)].map(|a| {
            let (h, _) = split(usize::from(a));
            wind + thrust_mps(&plan.scenario.platform, h)
        });
        let value = if g.is_goal(column) {
            Some(0.0)
        } else if arrival.within_limit[cell] >= probability {
            arrival.expected_h(cell)
        } else {
            None
        };
        map.values_h.push(value);
        map.policy.push(arrow);
        map.wind_mps.push(wind);
    }
    map
}

/// A most likely path as a trace (km, hours since launch, layer altitude).
pub fn trace(plan: &Plan, name: &str, path: &LikelyPath) -> Trace {
    let g = &plan.geometry;
    let mut t = 0.0;
    let mut out = Trace { name: name.to_string(), points_km: Vec::new(), times_h: Vec::new(), alts_m: Vec::new() };
    for n in &path.nodes {
        let (e, north) = g.grid.cell_centre_m(n.cell[0], n.cell[1]);
        out.points_km.push((f64::from(e) / 1000.0, f64::from(north) / 1000.0));
        out.times_h.push(t);
        out.alts_m.push(g.layer_alt_m[usize::from(n.layer)]);
        t += n.hop_h;
    }
    out
}

/// The most likely path from every start point of the plan's scenario, as traces.
pub fn traces(plan: &Plan) -> Vec<Trace> {
    plan.scenario
        .starts
        .iter()
        .map(|s| {
            let path = most_likely_path(&plan.mdp, &plan.solution, s.cell, plan.geometry.station_layer);
            let label = format!(
                "{} ({:.1} h{})",
                s.name,
                path.hours,
                match path.end {
                    crate::analysis::paths::PathEnd::Goal => "",
                    crate::analysis::paths::PathEnd::OffGrid => ", leaves the grid",
                    crate::analysis::paths::PathEnd::Loop => ", loops",
                }
            );
            trace(plan, &label, &path)
        })
        .collect()
}
