//! What a mission planner reads off a solved MDP (paper §5): reachability, optimal paths, closed-loop
//! simulation of the compiled policy against baselines, and the Monte Carlo evaluation.
//!
//! * [`paths`]: the most likely path of a policy from a start point (Tables 3–4).
//! * [`expected`]: policy evaluation on the MDP's chain: probability of arrival, expected flight time.
//! * [`launch`]: Tables 3–4 rows and the launch-point ranking.
//! * [`reach`]: reachability within a deadline by exact DP over (state, time bin) (Table 2).
//! * [`flight`]: the pilots: the flight runtime flying the compiled table bytes.
//! * [`simulate`]: the true world, common random numbers, and the `grid` and `continuous` simulators.
//! * [`methods`]: `3d-mdp`, `3d-mdp-time`, `2d-mdp` and the `greedy` baseline, each ready to fly.
//! * [`greedy`]: the `greedy` baseline's pilot.
//! * [`evaluate`]: AFT, σ and success rate per start point and method (Table 5).
//! * [`timed_eval`]: on a `[time]` scenario, the static, time-aware and re-planned policies (uplinked
//!   through the firmware's slots) in a wind that changes in time.

pub mod evaluate;
pub mod expected;
pub mod flight;
pub mod greedy;
pub mod launch;
pub mod methods;
pub mod paths;
pub mod reach;
pub mod simulate;
pub mod timed_eval;
