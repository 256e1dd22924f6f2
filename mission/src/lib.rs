//! Missions and the MAVLink vehicle protocol.

pub mod endpoint;
pub mod flight;
pub mod geo;
pub mod link;
pub mod params;
pub mod persist;
pub mod sitl;
pub mod telemetry;
#[cfg(test)]
mod testing;
pub mod tlog;
pub mod vehicle;
