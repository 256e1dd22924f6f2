//! The stability and control augmentation system, guidance and flight modes (no I/O).

pub mod autorotation;
pub mod care;
pub mod closed_loop;
pub mod design;
pub mod failsafe;
pub mod gains;
pub mod goal;
pub mod guidance;
pub mod held_trim;
pub mod reference;
pub mod scas;
pub mod state;
