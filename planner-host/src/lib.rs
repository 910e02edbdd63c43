//! # planner-host
//!
//! Plans the flight of a stratospheric aerostat (weak thrusters, a ballonet for altitude) through an
//! uncertain wind field, following Zhai et al., "Optimal Path Planning for High-Altitude Low-Speed
//! Aerostats Under Complex Constraints", Drones 2026, §3–4, with the measured wind sector in the state.
//!
//! The modules follow the pipeline: [`scenario`] → [`wind`] → [`mdp`] → [`solve`] → [`analysis`] /
//! [`export`]; [`compile`] turns a policy into flight-table bytes and [`report`] describes such bytes for
//! people; [`pipeline`] runs them in order and times each stage. Units are in the names (`_m`, `_mps`,
//! `_deg`, `_h`); wind inputs are meteorological (FROM), inside the code a wind is (east, north) in m/s,
//! the way the air moves.
//!
//! `unsafe` is denied except in [`mdp::simd`], the run-time choice of vector instructions, and
//! `mdp::sweep`, the Bellman sweep's AVX-512 and AVX2 kernels, and `mdp::draws_avx2`, the Monte Carlo
//! winds of a sector state four draws at a time.

#![deny(unsafe_code)]

pub mod analysis;
pub mod atomic;
pub mod compile;
pub mod export;
pub mod flash_image;
pub mod grid;
pub mod limits;
pub mod mdp;
pub mod memory;
pub mod names;
pub mod pipeline;
pub mod plot;
pub mod report;
pub mod scenario;
pub mod solve;
pub mod timed_plan;
pub mod wind;

#[cfg(test)]
pub(crate) mod test_support;
