//! The methods compared in the evaluation (paper §5.3.1) and what each needs to fly.
//!
//! | method | plan | who decides |
//! |---|---|---|
//! | `3d-mdp` | 3D MDP, objective `paper` (Eq. 16–22) | policy-runtime, from the compiled table |
//! | `3d-mdp-time` | 3D MDP, objective `time` (expected hours) | policy-runtime, from the compiled table |
//! | `2d-mdp` | the same MDP as `3d-mdp` at the station altitude only (objective `paper`) | policy-runtime |
//! | `greedy` | none | the host, from the forecast mean wind ([`Greedy`](super::greedy::Greedy)) |
//!
//! The greedy baseline's rule is in [`greedy`](super::greedy).

use super::simulate::World;
use crate::grid::Geometry;
use crate::pipeline::{Plan, Progress};
use crate::scenario::{Mode, Objective, Scenario};
use crate::wind::{SoundingError, WindModel};
use serde::Serialize;
use thiserror::Error;

/// A method of the evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, clap::ValueEnum)]
pub enum Method {
    /// The 3D MDP with the paper's reward.
    #[value(name = "3d-mdp")]
    #[serde(rename = "3d-mdp")]
    Mdp3d,
    /// The 3D MDP with the expected-time reward.
    #[value(name = "3d-mdp-time")]
    #[serde(rename = "3d-mdp-time")]
    Mdp3dTime,
    /// The paper's MDP at the station altitude only.
    #[value(name = "2d-mdp")]
    #[serde(rename = "2d-mdp")]
    Mdp2d,
    /// Nearest-to-goal after one step, no look-ahead.
    #[value(name = "greedy")]
    #[serde(rename = "greedy")]
    Greedy,
}

impl Method {
    /// All methods, in report order.
    pub const ALL: [Method; 4] = [Method::Mdp3d, Method::Mdp3dTime, Method::Mdp2d, Method::Greedy];

    /// The name in reports and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Method::Mdp3d => "3d-mdp",
            Method::Mdp3dTime => "3d-mdp-time",
            Method::Mdp2d => "2d-mdp",
            Method::Greedy => "greedy",
        }
    }

    /// The MDP a method flies, or `None` for the greedy baseline.
    pub fn plan(self) -> Option<(Mode, Objective)> {
        match self {
            Method::Mdp3d => Some((Mode::ThreeD, Objective::Paper)),
            Method::Mdp3dTime => Some((Mode::ThreeD, Objective::Time)),
            Method::Mdp2d => Some((Mode::TwoD, Objective::Paper)),
            Method::Greedy => None,
        }
    }
}

/// Errors preparing the methods.
#[derive(Debug, Error)]
pub enum AnalysisError {
    /// The soundings could not be used.
    #[error(transparent)]
    Sounding(#[from] SoundingError),
    /// A plan could not be made.
    #[error(transparent)]
    Plan(#[from] crate::pipeline::PlanError),
    /// The policy could not be compiled.
    #[error("compiling the {method} policy: {reason}")]
    Compile {
        /// Method.
        method: &'static str,
        /// Why.
        reason: String,
    },
    /// The compiled table was rejected by the flight runtime.
    #[error("the {method} table was rejected by policy-runtime: {reason}")]
    Table {
        /// Method.
        method: &'static str,
        /// Why.
        reason: String,
    },
}

/// A method ready to fly: its plan and compiled table (none for greedy).
pub struct Prepared {
    /// Which method.
    pub method: Method,
    /// The solved plan (MDP methods).
    pub plan: Option<Plan>,
    /// The compiled table bytes (MDP methods).
    pub table: Option<Vec<u8>>,
}

/// The world and the methods of an evaluation.
pub struct Setup {
    /// The scenario.
    pub scenario: Scenario,
    /// The world's 3D geometry.
    pub geometry: Geometry,
    /// The world's wind.
    pub wind: WindModel,
    /// The methods, in the order asked for.
    pub methods: Vec<Prepared>,
}

/// Compiles a plan's policy into table bytes with the project's compiler.
pub fn compile_table(plan: &Plan, method: Method) -> Result<Vec<u8>, AnalysisError> {
    crate::compile::compile(plan)
        .map(|t| t.bytes)
        .map_err(|e| AnalysisError::Compile { method: method.name(), reason: e.to_string() })
}

impl Setup {
    /// Builds the world (3D geometry and wind) and solves and compiles every MDP method.
    pub fn new(scenario: &Scenario, methods: &[Method]) -> Result<Setup, AnalysisError> {
        let geometry = Geometry::new(scenario, Mode::ThreeD);
        // Refuse an impossible grid before the world's wind is built (each plan checks again).
        crate::memory::check(scenario, &geometry, crate::memory::machine_bytes())
            .map_err(crate::pipeline::PlanError::from)?;
        let wind = WindModel::build(scenario, &geometry)?;
        let mut prepared = Vec::new();
        for &method in methods {
            let (plan, table) = match method.plan() {
                Some((mode, objective)) => {
                    let plan = Plan::run(scenario, mode, objective, Progress::Hidden)?;
                    let table = compile_table(&plan, method)?;
                    (Some(plan), Some(table))
                }
                None => (None, None),
            };
            prepared.push(Prepared { method, plan, table });
        }
        Ok(Setup { scenario: scenario.clone(), geometry, wind, methods: prepared })
    }

    /// The world the flights move through.
    pub fn world(&self) -> World<'_> {
        World::new(&self.scenario, &self.geometry, &self.wind)
    }
}
