//! The most likely path of a policy from a start point (paper §5.1.2 and §5.2.2, Tables 3–4).
//!
//! From the start cell at the station layer, with the most probable observed wind sector, repeat: take
//! the policy's action, move to the neighbour with the highest probability under it (ties to the lowest
//! sector), change layer as the action says, and observe the most probable sector of the new cell. The
//! hop time reported is the action's expected hop time δt̂ (Eq. 17), the same number the reward uses.
//! The walk stops at the goal, off the grid, or when it would revisit a state (the most likely path then
//! loops forever and never arrives).

use crate::mdp::{most_probable, Mdp};
use crate::solve::Solution;
use serde::Serialize;

/// One node of a path.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Node {
    /// Cell (ix, iy).
    pub cell: [u16; 2],
    /// Layer index.
    pub layer: u16,
    /// Observed wind sector at this node.
    pub sector: u8,
    /// Action taken here (`h·5 + v`), `None` at the end.
    pub action: Option<u8>,
    /// Hours of the hop that leaves this node (0 at the end).
    pub hop_h: f64,
}

/// How a most likely path ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PathEnd {
    /// At the goal.
    Goal,
    /// Left the grid.
    OffGrid,
    /// Would loop forever.
    Loop,
}

/// A most likely path.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LikelyPath {
    /// Nodes from the start to the end.
    pub nodes: Vec<Node>,
    /// Sum of the hop times, hours.
    pub hours: f64,
    /// How it ends.
    pub end: PathEnd,
}

impl LikelyPath {
    /// Number of altitude changes along the path.
    pub fn altitude_changes(&self) -> usize {
        self.nodes.windows(2).filter(|w| w[0].layer != w[1].layer).count()
    }
}

/// The most likely path from `start` (ix, iy) at `layer`.
pub fn most_likely_path(mdp: &Mdp, solution: &Solution, start: [u16; 2], layer: u16) -> LikelyPath {
    let g = mdp.geometry();
    let mut column = g.column(start[0], start[1]);
    let mut layer = usize::from(layer);
    let mut nodes = Vec::new();
    let mut seen = vec![false; mdp.states()];
    let mut hours = 0.0;
    loop {
        let cell = g.cell(column, layer);
        let sector = most_probable(mdp.observation_mass(cell));
        let s = g.state(cell, sector);
        let (ix, iy) = g.column_xy(column);
        let mut node = Node { cell: [ix, iy], layer: layer as u16, sector: sector as u8, action: None, hop_h: 0.0 };
        let goal = mdp.is_goal_column(column);
        if goal || seen[s] {
            nodes.push(node);
            return LikelyPath { nodes, hours, end: if goal { PathEnd::Goal } else { PathEnd::Loop } };
        }
        seen[s] = true;
        // The solver gives every non-terminal state an allowed action (level flight without thrust is
        // always allowed), so the chain always has a step here.
        let step = mdp.policy_step(s, &solution.policy).expect("a solved policy acts in every non-terminal state");
        let d = most_probable(step.prob);
        node.action = solution.policy[s];
        node.hop_h = f64::from(step.hop_h);
        hours += node.hop_h;
        nodes.push(node);
        match step.next_cell(d) {
            None => return LikelyPath { nodes, hours, end: PathEnd::OffGrid },
            Some(next) => (column, layer) = g.cell_parts(next),
        }
    }
}
