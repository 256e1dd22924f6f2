//! The compound-helicopter plant: aircraft data, the nonlinear flight-dynamics model and its
//! integrator.
//!
//! Units are SI and angles radians inside the crate; frames are NED (earth) and FRD (body),
//! with hub and blade frames for rotors. Vectors carry their frame in their name
//! (`vel_body`, `pos_ned`); rotations are named `a_from_b`.

pub mod actuators;
pub mod aerofoil;
pub mod aircraft;
pub mod angle;
pub mod atmosphere;
pub mod blade_element;
pub mod controls;
pub mod drivetrain;
pub mod failures;
pub mod fastmath;
pub mod flap_model;
pub mod fuselage;
pub mod grid;
pub mod ground;
pub mod integrator;
pub mod linearize;
pub mod loads;
pub mod lpv;
pub mod lpv_plant;
pub mod mean;
pub mod modes;
pub mod nonlinear;
pub mod parallel;
pub mod periodic;
pub mod plant;
pub mod point_model;
pub mod point_state;
pub mod propeller;
pub mod rigid_body;
pub mod rotor;
pub mod rotor_wash;
pub mod schedule;
pub mod stitching;
pub mod surfaces;
pub mod table;
pub mod trim;
pub mod validate;
pub mod vortex_ring;
pub mod wind;
