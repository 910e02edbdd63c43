//! What a mission planner reads off a solved MDP: most likely paths (more in issue 5).

pub mod paths;
