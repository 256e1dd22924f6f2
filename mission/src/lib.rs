//! Missions and the MAVLink vehicle protocol.
//!
//! Empty until the MAVLink vehicle issue: this crate exists so that the dependency direction
//! `sim` ← `autopilot` ← `mission` ← binary is fixed from the start.
