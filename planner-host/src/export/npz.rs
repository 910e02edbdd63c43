//! The MDP and our solution as a numpy `.npz`, so that any numpy user or an independent solver can check it.
//!
//! `S` is the number of MDP states **plus one**: index `S − 1` is a single extra terminal failure state
//! that every off-grid move points at. `A = 45`, `K = 72` slots per (state, action): slot `d·9 + o'` is
//! "move to the neighbour in sector d and observe `o'` there" (the wind's sector, or calm for `o' = 8`)
//! with probability `P(d | s, h)·P(o' | j)`; for an off-grid `d` only slot `d·9` is used (→ the failure
//! state, probability `P(d | s, h)`), the other eight are `−1`/0.
//!
//! | member | dtype, shape | meaning |
//! | --- | --- | --- |
//! | `succ` | int32 (S, A, K) | successor state index, −1 for an unused slot |
//! | `prob` | float64 (S, A, K) | its probability, 0 on unused slots |
//! | `reward` | float64 (S, A) | expected immediate reward (maximised), 0 where not valid |
//! | `valid` | bool (S, A) | whether the action is allowed |
//! | `terminal` | bool (S,) | goal states and the failure state |
//! | `gamma`, `epsilon` | float64 () | stopping rule |
//! | `max_iter` | int64 () | sweep cap |
//! | `value` | float64 (S,) | our values |
//! | `policy` | int32 (S,) | our action, −1 for terminal states |
//! | `iterations` | int64 () | our sweep count |
//!
//! Semantics: `V₀ = 0`; synchronous sweeps `V_{n+1}(s) = max_{a valid} reward[s,a] + γ·Σ_K prob·V_n[succ]`
//! over non-terminal `s`, terminal states 0; stop when `max |V_{n+1} − V_n| < ε` or `n = max_iter`; the
//! policy is the argmax of the last sweep (ties to the lowest index).

use crate::mdp::actions::ACTIONS;
use crate::mdp::Mdp;
use crate::scenario::Convergence;
use crate::solve::Solution;
use crate::wind::uncertain::OBSERVATIONS;
use ndarray::{arr0, Array1, Array2, Array3};
use ndarray_npy::NpzWriter;
use std::io::{Seek, Write};

/// Slots per (state, action): 8 movement sectors × 9 observations.
pub const K: usize = 8 * OBSERVATIONS;

/// Dense arrays of the MDP, as exported.
pub struct Dense {
    /// Successor index per (state, action, slot).
    pub succ: Array3<i32>,
    /// Probability per slot.
    pub prob: Array3<f64>,
    /// Reward per (state, action).
    pub reward: Array2<f64>,
    /// Validity per (state, action).
    pub valid: Array2<bool>,
    /// Terminal flags.
    pub terminal: Array1<bool>,
}

/// The dense form of `mdp` (see the module doc).
pub fn dense(mdp: &Mdp) -> Dense {
    let n = mdp.states();
    let g = mdp.geometry();
    let s_all = n + 1;
    let failure = n as i32;
    let mut succ = Array3::<i32>::from_elem((s_all, ACTIONS, K), -1);
    let mut prob = Array3::<f64>::zeros((s_all, ACTIONS, K));
    let mut reward = Array2::<f64>::zeros((s_all, ACTIONS));
    let mut valid = Array2::<bool>::from_elem((s_all, ACTIONS), false);
    let mut terminal = Array1::<bool>::from_elem(s_all, false);
    terminal[n] = true;
    for s in 0..n {
        if mdp.is_terminal(s) {
            terminal[s] = true;
            continue;
        }
        for a in 0..ACTIONS {
            let Some(step) = mdp.step(s, a) else {
                continue;
            };
            valid[[s, a]] = true;
            reward[[s, a]] = f64::from(step.reward);
            for (d, &p) in step.prob.iter().enumerate() {
                if p == 0.0 {
                    continue;
                }
                match step.next_cell(d) {
                    None => {
                        succ[[s, a, d * OBSERVATIONS]] = failure;
                        prob[[s, a, d * OBSERVATIONS]] = f64::from(p);
                    }
                    Some(cell) => {
                        for (k, &m) in mdp.observation_mass(cell).iter().enumerate() {
                            if m > 0.0 {
                                succ[[s, a, d * OBSERVATIONS + k]] = g.state(cell, k) as i32;
                                prob[[s, a, d * OBSERVATIONS + k]] = f64::from(p) * m;
                            }
                        }
                    }
                }
            }
        }
    }
    Dense { succ, prob, reward, valid, terminal }
}

/// Writes the `.npz` to `out`.
pub fn write<W: Write + Seek>(out: W, mdp: &Mdp, rule: &Convergence, solution: &Solution) -> std::io::Result<()> {
    let to_io = |e: ndarray_npy::WriteNpzError| std::io::Error::other(e.to_string());
    let d = dense(mdp);
    let n = mdp.states();
    let mut value = Array1::<f64>::zeros(n + 1);
    let mut policy = Array1::<i32>::from_elem(n + 1, -1);
    for s in 0..n {
        value[s] = solution.value[s];
        policy[s] = solution.policy[s].map_or(-1, i32::from);
    }
    let mut npz = NpzWriter::new_compressed(out);
    npz.add_array("succ", &d.succ).map_err(to_io)?;
    npz.add_array("prob", &d.prob).map_err(to_io)?;
    npz.add_array("reward", &d.reward).map_err(to_io)?;
    npz.add_array("valid", &d.valid).map_err(to_io)?;
    npz.add_array("terminal", &d.terminal).map_err(to_io)?;
    npz.add_array("gamma", &arr0(rule.gamma)).map_err(to_io)?;
    npz.add_array("epsilon", &arr0(rule.epsilon)).map_err(to_io)?;
    npz.add_array("max_iter", &arr0(i64::from(rule.max_sweeps))).map_err(to_io)?;
    npz.add_array("value", &value).map_err(to_io)?;
    npz.add_array("policy", &policy).map_err(to_io)?;
    npz.add_array("iterations", &arr0(i64::from(solution.sweeps))).map_err(to_io)?;
    npz.finish().map_err(to_io)?;
    Ok(())
}
