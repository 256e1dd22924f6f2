//! The compound-helicopter plant: aircraft data, the nonlinear flight-dynamics model and its
//! integrator.
//!
//! Units are SI and angles radians inside the crate; frames are NED (earth) and FRD (body),
//! with hub and blade frames for rotors. Vectors carry their frame in their name
//! (`vel_body`, `pos_ned`); rotations are named `a_from_b`.

pub mod aerofoil;
pub mod fuselage;
pub mod loads;
pub mod rotor_wash;
pub mod surfaces;
pub mod table;
pub mod validate;
