//! `compound_sitl`: the aircraft as it flies, for the command line and the tests alike.
//!
//! [`flight`] is the flight runner: the plant (nonlinear or LPV), wind and turbulence, guidance
//! and the SCAS stepped together every control period, as the MAVLink vehicle and every
//! scenario fly it. [`scenario`] is the scenario runner: the scenario file and its criteria,
//! the built-in scenarios, and [`scenario::run`], which flies a scenario's timeline on a flight
//! and judges it. Writing a run's files and the command line itself belong to the binary.

pub mod flight;
pub mod scenario;
