//! The paper's LPV model (Nie et al., ICMCE 2024, section 4): ẋ = A(ρ)(x − X0(ρ)) +
//! B(ρ)(u − U0(ρ)), y = x, scheduled on ρ = [V, Ω], as tables of the point models over the
//! rectangular scheduling grid ([`crate::grid::Grid`]) and multilinear interpolation between them.
//!
//! Per grid node the model holds the trim state X0 of the nine point states [u, v, w, p, q, r,
//! φ, θ, ψ] (ψ's trim is 0: the point models fly north), the trim controls U0 [A1, B1, Pd, θ0,
//! Pa, δr], A (9×9) and B (9×6). The output equation is y = x (C = I, D = 0), stored implicitly.
//! Each node also holds the 18-state point model with the main rotor's flap in multiblade
//! coordinates ([`FlapTables`], from [`crate::flap_model`]), which the qLPV plant flies; the 9-state
//! tables are the paper's and what the SCAS is designed on.
//! The matrices are interpolated bilinearly in (V, Ω); with a single rotor speed in the grid
//! (constant-speed helicopters) linearly in V alone. The trims (X0, U0 and the rotor trims)
//! follow a cubic Hermite in V (linear in Ω) through the nodes with each node's one-sided slopes
//! ∂/∂V ([`Slopes`], from trims [`TRIM_SLOPE_STEP_M_S`] either side): with ρ following the
//! state, the qLPV model's response to a speed change is A (X0′ dV) + B (U0′ dV) away from the
//! tables, and secant slopes over a 2 m/s cell near a bend of the trim curve put that wrong
//! (a 0.1° collective doublet at 30 m/s was 18 % off with linear trims, 6.5 % with these).
//! Models without slopes (version-1 files) interpolate their trims bilinearly. Outside the grid the caller chooses
//! [`EdgePolicy::Clamp`] (hold the edge values) or [`EdgePolicy::Refuse`]; every lookup says
//! whether ρ was outside.
//!
//! Files are versioned JSON ([`file`]) with provenance: the aircraft's name and a 64-bit FNV-1a
//! hash of its file text, the crate version and a date the caller supplies (the library does
//! not read the clock).
//!
//! - [`model`]: the model as the program holds it (tables as nalgebra values), its checks and
//!   its interpolation;
//! - [`build`]: trims and point models over the grid into a model;
//! - [`file`]: the file format, its versions and their migration.
//!
//! The stitching form the plant flies the tables in is [`crate::stitching`]; the plant is
//! [`crate::lpv_plant`].

pub mod build;
pub mod file;
pub mod model;

pub use build::TRIM_SLOPE_STEP_M_S;
pub use file::FORMAT_VERSION;
pub use model::*;
