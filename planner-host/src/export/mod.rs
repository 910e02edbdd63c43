//! Exports for independent checking: the MDP and our solution as numpy `.npz` ([`npz`]).

pub mod npz;
