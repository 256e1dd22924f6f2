//! The stability and control augmentation system, guidance and flight modes (no I/O).

pub mod goal;
pub mod guidance;
pub mod reference;
pub mod state;
