//! Missions and the MAVLink vehicle protocol.

/// The MAVLink dialect the vehicle speaks: ArduPilot's `ardupilotmega` (which includes
/// `common`), as ArduCopter does, so that ArduPilot's own messages (EKF_STATUS_REPORT, MEMINFO,
/// AHRS, ...) and commands are available to ground stations that read them.
pub use mavlink::dialects::ardupilotmega as dialect;

pub mod endpoint;
pub mod executor;
pub mod flight;
pub mod ftp;
pub mod geo;
pub mod inbound;
pub mod link;
pub mod mission_file;
pub mod params;
pub mod persist;
pub mod plan;
pub mod signing;
pub mod sitl;
pub mod step;
pub mod store;
pub mod streams;
pub mod telemetry;
#[cfg(test)]
mod testing;
pub mod tlog;
pub mod transfer;
pub mod vehicle;
pub mod wire;
