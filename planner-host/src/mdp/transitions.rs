//! Assembly of the MDP's rows: transitions and rewards (paper §4.3.3–4.3.4, Eq. 14–17 and 20–22).
//!
//! For every state `(cell, o)` (`o` the observation: a sector or calm) the draws of that state ([`Draws::new`] in [`sampling`](super::sampling),
//! or the nodes of [`quadrature`](super::quadrature)) are counted per horizontal action `h` into the
//! movement probabilities `P(d | s, h)` ([`Draws::movement`], Eq. 15), on the **same** draws for all nine
//! actions (common random numbers). The hop time (Eq. 17) follows `solver.hop_time`: by default the mean
//! of the draws' own hop times, `δt̂ = (1/N)·Σ_n dist_{d_n} / max(|v_n|, min_ground_speed)`
//! ([`Draws::movement_and_hops`]) — what a flight's hop takes on average; or the paper's rule with the
//! mean velocity `v̄ = (1/N)Σ v_n`, `δt̂ = Σ_d P(d)·dist_d / max(|v̄|, min_ground_speed)`, which by Jensen's
//! inequality is shorter (the README gives the measured difference). The five vertical actions move
//! the layer by `round(rate·δt̂/Δz)` (Eq. 10, with the band constraint), and the rewards follow
//! [`reward`] (Eq. 16–22).
//!
//! One cell (9 states) is one rayon task, written in place into the MDP's arrays; every state's draws
//! come from its own stream, so the result does not depend on the thread count.

use super::actions::{self, ACTIONS, HORIZONTAL, LEVEL, VERTICAL};
use super::quadrature::Lattice;
use super::reward::{self, Outcome};
use super::sampling::{samplers, stream, DrawBuffers, Draws};
use super::{Mdp, MovementBuffers, MovementRow, INVALID, OFF_GRID};
use crate::grid::Geometry;
use crate::scenario::{HopTime, Mode, Objective, Scenario, TransitionMethod};
use crate::wind::uncertain::{SectorSampler, CALM, OBSERVATIONS};
use crate::wind::WindModel;
use rayon::prelude::*;

/// Where the results of one state go (slices of the MDP's arrays, pre-filled as "not allowed").
struct Row<'a> {
    prob: &'a mut [MovementRow],
    hop_h: &'a mut [f32],
    next_layer: &'a mut [u8],
    reward: &'a mut [f32],
}

/// What every state's row is computed from: the inputs of [`build`] and the per-column tables it derives
/// once (shared read-only by all rayon tasks).
struct RowContext<'a> {
    scenario: &'a Scenario,
    geometry: &'a Geometry,
    wind: &'a WindModel,
    objective: Objective,
    /// Per column: neighbour column in each sector, [`OFF_GRID`] off the grid.
    neighbour: &'a [[u32; 8]],
    /// Per column: whether it is the goal.
    goal_column: &'a [bool],
    /// The quadrature nodes (used only with `solver.transitions = "quadrature"`).
    lattice: &'a Lattice,
}

/// Builds the whole MDP.
pub fn build(
    scenario: &Scenario,
    geometry: &Geometry,
    wind: &WindModel,
    objective: Objective,
    progress: Option<&indicatif::ProgressBar>,
) -> Mdp {
    assert!(geometry.layers() <= super::MAX_LAYERS, "more layers than the compact layout supports");
    let columns = geometry.columns();
    let neighbour: Vec<[u32; 8]> = (0..columns)
        .map(|c| std::array::from_fn(|d| geometry.neighbour(c, d).map_or(OFF_GRID, |n| n as u32)))
        .collect();
    let goal_column: Vec<bool> = (0..columns).map(|c| geometry.is_goal(c)).collect();
    let lattice = Lattice::new(scenario.solver.quadrature_points as usize);
    let context = RowContext {
        scenario,
        geometry,
        wind,
        objective,
        neighbour: &neighbour,
        goal_column: &goal_column,
        lattice: &lattice,
    };
    let states = geometry.states();
    let mut prob = vec![MovementRow::default(); states * HORIZONTAL];
    let mut hop_h = vec![0.0f32; states * HORIZONTAL];
    let mut next_layer = vec![INVALID; states * ACTIONS];
    let mut reward = vec![0.0f32; states * ACTIONS];
    // One cell (9 states) per task, written in place: no intermediate copy of the whole MDP.
    const O: usize = OBSERVATIONS;
    prob.par_chunks_mut(O * HORIZONTAL)
        .zip(hop_h.par_chunks_mut(O * HORIZONTAL))
        .zip(next_layer.par_chunks_mut(O * ACTIONS))
        .zip(reward.par_chunks_mut(O * ACTIONS))
        .enumerate()
        .for_each(|(cell, (((prob, hop_h), next_layer), reward))| {
            let laws = context.laws(cell);
            let mut buffers = (MovementBuffers::default(), DrawBuffers::default());
            for k in 0..O {
                let row = Row {
                    prob: &mut prob[k * HORIZONTAL..(k + 1) * HORIZONTAL],
                    hop_h: &mut hop_h[k * HORIZONTAL..(k + 1) * HORIZONTAL],
                    next_layer: &mut next_layer[k * ACTIONS..(k + 1) * ACTIONS],
                    reward: &mut reward[k * ACTIONS..(k + 1) * ACTIONS],
                };
                context.state_row(cell, k, &laws, &mut buffers, row);
            }
            if let Some(bar) = progress {
                bar.inc(1);
            }
        });
    Mdp {
        geometry: geometry.clone(),
        objective,
        prob,
        hop_h,
        next_layer,
        reward,
        neighbour,
        observation_mass: wind.cells.iter().map(|c| c.observation_mass(scenario.platform.calm_wind_mps)).collect(),
        goal_column,
    }
}

/// What the draws of a cell's nine states share: its eight sector samplers and, for the quadrature, the
/// nodes' speeds of a sector observation and of calm.
struct CellLaws<'w> {
    samplers: Vec<SectorSampler<'w>>,
    nodes: Nodes,
}

/// How a state's draws are made ([`TransitionMethod`]).
enum Nodes {
    /// N Monte Carlo draws from the state's own stream.
    MonteCarlo,
    /// The lattice's nodes, with these speeds for a sector observation and for calm.
    Quadrature { sector: Vec<f64>, calm: Vec<f64> },
}

impl<'w> RowContext<'w> {
    /// The [`CellLaws`] of `cell`.
    fn laws(&self, cell: usize) -> CellLaws<'w> {
        let (here, calm_mps) = (&self.wind.cells[cell], self.scenario.platform.calm_wind_mps);
        let nodes = match self.scenario.solver.transitions {
            TransitionMethod::MonteCarlo => Nodes::MonteCarlo,
            TransitionMethod::Quadrature => Nodes::Quadrature {
                sector: self.lattice.speeds(here, 0, calm_mps),
                calm: self.lattice.speeds(here, CALM, calm_mps),
            },
        };
        CellLaws { samplers: samplers(here), nodes }
    }

    /// The draws of state `(cell, o)`: N Monte Carlo draws from its own stream, or the lattice's nodes.
    fn draws(&self, cell: usize, o: usize, laws: &CellLaws<'_>, buffers: &mut DrawBuffers) -> Draws {
        let (solver, here) = (&self.scenario.solver, &self.wind.cells[cell]);
        match &laws.nodes {
            Nodes::MonteCarlo => {
                let (calm_mps, n) = (self.scenario.platform.calm_wind_mps, solver.samples as usize);
                Draws::new_from(&laws.samplers, buffers, here, o, calm_mps, n, &mut stream(solver.seed, cell, o))
            }
            Nodes::Quadrature { sector, calm } => {
                let speeds = if o == CALM { calm } else { sector };
                Draws::quadrature_from(&laws.samplers, speeds, here, o, self.lattice)
            }
        }
    }

    /// Fills `row` for state `(cell, o)`; the goal column's rows stay "not allowed" (absorbing).
    fn state_row(
        &self,
        cell: usize,
        k: usize,
        laws: &CellLaws<'_>,
        (buffers, draw_buffers): &mut (MovementBuffers, DrawBuffers),
        row: Row<'_>,
    ) {
        let RowContext { scenario, geometry, wind, objective, neighbour, goal_column, .. } = *self;
        let (column, iz) = geometry.cell_parts(cell);
        if goal_column[column] {
            return; // absorbing: no action, value 0
        }
        let platform = &scenario.platform;
        let draws = self.draws(cell, k, laws, draw_buffers);

        let (gx, gy) = (f64::from(geometry.goal.0), f64::from(geometry.goal.1));
        let (x, y) = geometry.column_xy(column);
        let (dx, dy) = (gx - f64::from(x), gy - f64::from(y));
        let outcomes: [Outcome; 8] = std::array::from_fn(|d| match neighbour[column][d] {
            OFF_GRID => Outcome::OffGrid,
            n if goal_column[n as usize] => Outcome::Goal,
            n => {
                let (nx, ny) = geometry.column_xy(n as usize);
                let dist2 = |px: f64, py: f64| (gx - px).powi(2) + (gy - py).powi(2);
                if dist2(f64::from(nx), f64::from(ny)) < dist2(f64::from(x), f64::from(y)) {
                    Outcome::Closer
                } else {
                    Outcome::Away
                }
            }
        });
        let layers = geometry.layers() as i64;
        let spacing_m = f64::from(geometry.grid.layer_spacing_m);

        for h in 0..HORIZONTAL {
            if !actions::horizontal_allowed(platform, h) {
                continue;
            }
            let thrust = actions::thrust_mps(platform, h);
            let floor = platform.min_ground_speed_mps;
            let (prob, hop_s) = match scenario.solver.hop_time {
                HopTime::MeanOfDraws => {
                    let (prob, inverse) = draws.movement_and_hops_with(thrust, floor, buffers);
                    (prob, (0..8).map(|d| geometry.hop_m(d) * inverse[d]).sum::<f64>())
                }
                HopTime::Paper => {
                    let prob = draws.movement_with(thrust, buffers);
                    let speed = (draws.mean_mps + thrust).norm().max(floor);
                    (prob, (0..8).map(|d| prob[d] * geometry.hop_m(d) / speed).sum::<f64>())
                }
            };
            let hop_h = hop_s / 3600.0;
            row.prob[h] = MovementRow(prob.map(|p| p as f32));
            row.hop_h[h] = hop_h as f32;
            let horizontal: f64 = (0..8).map(|d| prob[d] * reward::horizontal(objective, outcomes[d], hop_h)).sum();

            // Layers reached by the five vertical actions (Eq. 10 with the band constraint).
            let mut reached: [Option<usize>; VERTICAL] = [None; VERTICAL];
            for (v, slot) in reached.iter_mut().enumerate() {
                if geometry.mode == Mode::TwoD && v != LEVEL {
                    continue;
                }
                let dz = (actions::vertical_rate_mps(platform, v) * hop_s / spacing_m).round() as i64;
                let layer = iz as i64 + dz;
                if v == LEVEL || (0..layers).contains(&layer) {
                    *slot = Some(if v == LEVEL { iz } else { layer as usize });
                }
            }
            let vertical = match objective {
                Objective::Paper => {
                    let winds = reached.map(|l| {
                        l.map(|l| {
                            let m = wind.cells[geometry.cell(column, l)].mean_mps;
                            (m.x, m.y)
                        })
                    });
                    reward::vertical(&winds, dx, dy, scenario.solver.vertical_reward_scale)
                }
                Objective::Time => [0.0; VERTICAL],
            };
            for v in 0..VERTICAL {
                if let Some(layer) = reached[v] {
                    let a = actions::action(h, v);
                    row.next_layer[a] = layer as u8;
                    row.reward[a] = (horizontal + vertical[v]) as f32;
                }
            }
        }
    }
}
