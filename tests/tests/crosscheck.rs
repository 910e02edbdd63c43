//! Guards the host ↔ runtime agreement (docs/architecture.md §4): for the default scenario in 2D and in 3D, every state
//! (each cell, layer and observation: eight wind sectors and calm) is decided by policy-runtime from the
//! compiled bytes — at the cell centre, at the layer's altitude, with a wind in the middle of the sector
//! (or, for calm, a wind below the table's threshold), given both as local metres and as
//! latitude/longitude — and must be the host's policy: 100 %. Also: the default 3D table fits the
//! 40 KiB budget, and in 3D, points near cell, layer and sector edges and near the calm threshold reach
//! the state an f64 reference computes, with the host's command for it.

use planner_host::pipeline::Plan;
use planner_host::scenario::Mode;
use policy_runtime::{Command, DecideError, Grid, Observation, Policy, Position};
use proptest::prelude::*;

/// Budget of the default 3D table: 40 KiB, so that it stays well inside one 256 KiB flash slot of
/// `firmware-example/memory.x` beside a time-sliced or signed table's growth (a size regression check).
const TABLE_BUDGET_BYTES: usize = 40 * 1024;

use tests::default_compiled as compiled;
use tests::{state_parts, wind_for, wind_toward, CALM_MPS};

/// The command the host's policy gives state `s`: its action's canonical command, or station keeping at
/// the goal (where the policy has no action).
fn host_command(plan: &Plan, s: usize) -> Command {
    match plan.solution.policy[s] {
        Some(a) => Command::from_action(a).expect("an MDP action"),
        None => Command::STATION_KEEPING,
    }
}

/// Latitude/longitude of the local point `(east, north)`, inverting the runtime's projection.
fn lat_lon(grid: &Grid, east_m: f64, north_m: f64) -> (f64, f64) {
    let (east_per_deg, north_per_deg) = grid.metres_per_deg();
    (grid.center_lat_deg + north_m / f64::from(north_per_deg), grid.center_lon_deg + east_m / f64::from(east_per_deg))
}

/// Decides every state from the bytes and compares with the host: all must agree.
fn crosscheck_every_state(mode: Mode) {
    let (plan, table) = compiled(mode);
    let policy = Policy::from_bytes(&table.bytes).expect("the compiled table loads");
    let grid = policy.table().grid;
    assert_eq!(grid, plan.geometry.grid);
    let states = plan.solution.policy.len();
    assert_eq!(states, policy.state_count());
    assert_eq!(states, usize::from(grid.nx) * usize::from(grid.ny) * usize::from(grid.nz) * 9);
    assert_eq!(f64::from(policy.table().min_wind_mps), CALM_MPS);
    let mut agree = 0usize;
    let mut disagreements = Vec::new();
    for s in 0..states {
        let (ix, iy, iz, k) = state_parts(&grid, s);
        let (east_m, north_m) = grid.cell_centre_m(ix, iy);
        let (lat_deg, lon_deg) = lat_lon(&grid, f64::from(east_m), f64::from(north_m));
        let (wind_east_mps, wind_north_mps) = wind_for(k, s);
        let expected = host_command(plan, s);
        let mut ok = true;
        for position in [Position::Local { east_m, north_m }, Position::LatLon { lat_deg, lon_deg }] {
            let obs = Observation { position, alt_m: grid.layer_alt_m(iz), wind_east_mps, wind_north_mps };
            let quantised = policy.quantise(&obs).map(|q| q.state);
            let decided = policy.decide(&obs);
            if quantised != Ok(s) || decided != Ok(expected) {
                ok = false;
                if disagreements.len() < 10 {
                    disagreements.push(format!(
                        "state {s} ({ix}, {iy}, {iz}, {k}) via {position:?}: runtime {quantised:?} {decided:?}, host {expected:?}"
                    ));
                }
            }
        }
        agree += usize::from(ok);
    }
    eprintln!(
        "{mode:?}: {agree} / {states} states agree ({:.1} %), table {} bytes",
        100.0 * agree as f64 / states as f64,
        table.bytes.len()
    );
    assert!(disagreements.is_empty(), "{} disagreements, first: {disagreements:#?}", states - agree);
    assert_eq!(agree, states, "100 % of the states must agree");
}

#[test]
fn every_state_agrees_2d() {
    crosscheck_every_state(Mode::TwoD);
}

#[test]
fn every_state_agrees_3d() {
    crosscheck_every_state(Mode::ThreeD);
}

#[test]
fn default_3d_table_fits_the_budget() {
    let (plan, table) = compiled(Mode::ThreeD);
    assert_eq!(table.states, 21 * 21 * 11 * 9);
    assert!(table.bytes.len() <= TABLE_BUDGET_BYTES, "{} bytes > {TABLE_BUDGET_BYTES}", table.bytes.len());
    // The alphabet is station keeping plus the distinct actions the policy uses.
    let distinct: std::collections::BTreeSet<u8> = plan.solution.policy.iter().flatten().copied().collect();
    assert_eq!(table.alphabet_len, 1 + distinct.len());
    assert_eq!(table.bits_per_entry, policy_runtime::bits_for(table.alphabet_len));
    assert_eq!(f64::from(Policy::from_bytes(&table.bytes).unwrap().table().min_wind_mps), CALM_MPS);
    assert_eq!(plan.scenario.platform.calm_wind_mps, CALM_MPS);
}

#[test]
fn goal_keeps_station_at_every_layer_and_observation() {
    for mode in [Mode::TwoD, Mode::ThreeD] {
        let (plan, table) = compiled(mode);
        let policy = Policy::from_bytes(&table.bytes).unwrap();
        let (gx, gy) = plan.geometry.goal;
        for iz in 0..policy.table().grid.nz {
            for k in 0..9 {
                assert_eq!(
                    policy.command_at(gx, gy, iz, k),
                    Ok(Command::STATION_KEEPING),
                    "{mode:?} layer {iz} observation {k}"
                );
            }
        }
    }
}

/// Where `x` falls on an axis of `n` cells of `cell` m centred on 0, in f64: `None` outside.
fn reference_index(x: f32, n: u16, cell: f32) -> Option<u16> {
    let t = ((f64::from(x) + f64::from(n) * f64::from(cell) / 2.0) / f64::from(cell)).floor();
    (t >= 0.0 && t < f64::from(n)).then_some(t as u16)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2_000, ..ProptestConfig::default() })]

    /// In 3D: a point `delta` from a cell edge (east or north), `delta_z` from a layer boundary, with a
    /// wind `delta_deg` from a sector boundary, reaches the reference state and the host's command for it.
    /// Speeds reach below the calm threshold: there the reference observation is calm, whatever the
    /// bearing.
    #[test]
    fn near_edges_in_3d_reach_the_reference_state(
        edge in 0u16..=21,
        row in 0u16..21,
        north_axis in any::<bool>(),
        delta_m in prop_oneof![0.1f64..1.0, 1.0f64..9_999.0],
        before in any::<bool>(),
        layer_edge in 0u16..=11,
        delta_z in prop_oneof![0.01f64..1.0, 1.0f64..99.0],
        below in any::<bool>(),
        boundary in 0u8..8,
        delta_deg in prop_oneof![0.001f64..0.1, 0.1f64..22.4],
        clockwise in any::<bool>(),
        speed in prop_oneof![0.0f64..0.499, 0.501f64..0.6, 0.6f64..40.0],
    ) {
        let (plan, table) = compiled(Mode::ThreeD);
        let policy = Policy::from_bytes(&table.bytes).unwrap();
        let grid = policy.table().grid;
        let cell = f64::from(grid.cell_m);
        let edge_m = -f64::from(grid.nx) * cell / 2.0 + f64::from(edge) * cell;
        let along = (edge_m + if before { -delta_m } else { delta_m }) as f32;
        let (_, across) = grid.cell_centre_m(row, row);
        let (east_m, north_m) = if north_axis { (across, along) } else { (along, across) };
        let spacing = f64::from(grid.layer_spacing_m);
        let boundary_z = f64::from(grid.lowest_layer_alt_m) + (f64::from(layer_edge) - 0.5) * spacing;
        let alt_m = (boundary_z + if below { -delta_z } else { delta_z }) as f32;
        let start = 45.0 * f64::from(boundary) - 22.5;
        let bearing = start + if clockwise { delta_deg } else { -delta_deg };
        let (wind_east_mps, wind_north_mps) = wind_toward(bearing, speed);
        let obs = Observation { position: Position::Local { east_m, north_m }, alt_m, wind_east_mps, wind_north_mps };

        let ix = reference_index(east_m, grid.nx, grid.cell_m);
        let iy = reference_index(north_m, grid.ny, grid.cell_m);
        let iz_t = ((f64::from(alt_m) - f64::from(grid.lowest_layer_alt_m)) / spacing + 0.5).floor();
        let iz = (iz_t >= 0.0 && iz_t < f64::from(grid.nz)).then_some(iz_t as u16);
        let k = if speed < CALM_MPS { 8 } else { (((bearing + 22.5) / 45.0).floor().rem_euclid(8.0)) as u8 };
        match (ix, iy, iz) {
            (None, _, _) | (_, None, _) => prop_assert_eq!(policy.decide(&obs), Err(DecideError::OutsideGrid)),
            (_, _, None) => prop_assert_eq!(policy.decide(&obs), Err(DecideError::OutsideBand)),
            (Some(ix), Some(iy), Some(iz)) => {
                let s = ((usize::from(iz) * 21 + usize::from(iy)) * 21 + usize::from(ix)) * 9 + usize::from(k);
                let q = policy.quantise(&obs).unwrap();
                prop_assert_eq!((q.ix, q.iy, q.iz, q.observation, q.state), (ix, iy, iz, k, s));
                prop_assert_eq!(policy.decide(&obs), Ok(host_command(plan, s)));
            }
        }
    }
}
