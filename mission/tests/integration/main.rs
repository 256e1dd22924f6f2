//! The mission crate's integration tests, in one test binary (one link instead of one per
//! file): the MAVLink input's fuzz targets and hostile-value catalogue, the mission transfer
//! protocol, home and heights, and the crash safety of the persisted state.

// The shared test code (`support`, which includes the crate's `testing` module) names these
// as `crate::...`.
use mission::{flight, geo, link, plan, vehicle, wire};

mod fuzz;
mod home_and_heights;
mod hostile_catalogue;
mod mission_protocol;
mod persist_crash;
mod support;
