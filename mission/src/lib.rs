//! Missions and the MAVLink vehicle protocol.

pub mod flight;
pub mod geo;
pub mod link;
pub mod persist;
