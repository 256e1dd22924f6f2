//! The stability and control augmentation system, guidance and flight modes (no I/O).
//!
//! Empty until the SCAS issue: this crate exists so that the dependency direction
//! `sim` ← `autopilot` ← `mission` ← binary is fixed from the start.
