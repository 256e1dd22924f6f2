//! Missions and the MAVLink vehicle protocol.

pub mod endpoint;
pub mod executor;
pub mod flight;
pub mod geo;
pub mod link;
pub mod mission_file;
pub mod params;
pub mod persist;
pub mod plan;
pub mod signing;
pub mod sitl;
pub mod store;
pub mod telemetry;
#[cfg(test)]
mod testing;
pub mod tlog;
pub mod transfer;
pub mod vehicle;
