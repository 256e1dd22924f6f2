//! Missions and the MAVLink vehicle protocol.

pub mod executor;
pub mod flight;
pub mod geo;
pub mod link;
pub mod mission_file;
pub mod persist;
pub mod plan;
pub mod store;
pub mod transfer;
