//! Eigen-analysis of a linearised flight-dynamics model ẋ = A x + B u: eigenvalues, damping,
//! frequency, time to half / double amplitude, and a name for every mode — unique within a
//! list, and kept along a mode's branch over a sweep of flight conditions.
//!
//! The first nine states are the paper's point-model states
//! x = [u, v, w, p, q, r, φ, θ, ψ] (m/s, rad/s, rad). A full-order model may append further
//! states (inflow, rotor speed, engine, governor...); a mode whose eigenvector lives mostly in
//! them is a [`ModeName::RotorInflow`] mode.
//!
//! # Derived quantities
//! For an eigenvalue λ: ωn = |λ|, ζ = −Re λ / |λ| (0 when Re λ = 0, within 1e-12 1/s), t½ = ln 2 / (−Re λ) when
//! Re λ < 0, t2 = ln 2 / Re λ when Re λ > 0, period = 2π / |Im λ| for a complex pair. One
//! [`Mode`] is returned per complex-conjugate pair (its positive-imaginary member) and per real
//! eigenvalue, sorted by natural frequency.
//!
//! # Mode shapes
//! The eigenvector v is made dimensionless by typical state magnitudes
//! ([`TYPICAL_STATE_MAGNITUDES`]: 10 m/s for velocities, 0.1 rad/s for rates, 0.1 rad for
//! angles, [`TYPICAL_EXTRA_STATE_MAGNITUDE`] for extra states) and scaled to unit length: the
//! mode's *shape* s. Each component's "energy" is |sᵢ|²; the longitudinal states are
//! (u, w, q, θ), the lateral-directional ones (v, p, r, φ, ψ), the rest are rotor states.
//!
//! # A mode's preferred name (the rules)
//! In this order:
//! 1. rotor-state energy larger than the rigid-body energy → `RotorInflow`;
//! 2. |λ| < [`ZERO_EIGENVALUE`] and ψ the largest rigid-body component → `Heading`;
//! 3. longitudinal energy ≥ lateral-directional energy → longitudinal, otherwise
//!    lateral-directional;
//! 4. longitudinal oscillatory: `Phugoid` if u + θ energy exceeds w + q energy and
//!    ωn < [`PHUGOID_MAX_FREQUENCY_RAD_S`], else `ShortPeriod`;
//! 5. longitudinal real: the largest of the groups {u}, {w}, {q, θ} gives `Phugoid` (the real
//!    branch of the hover u–θ oscillation), `HeaveSubsidence` or `PitchSubsidence`;
//! 6. lateral oscillatory: `DutchRoll` (in hover, the coupled v–φ–r oscillation);
//! 7. lateral real: the largest of the groups {v}, {p, φ}, {r, ψ}:
//!    {v} → `DutchRoll` (the real branch of the sway oscillation, by analogy with rule 5);
//!    {p, φ} → `RollSubsidence` if |λ| ≥ [`SLOW_REAL_ROOT_RAD_S`], else `Spiral`;
//!    {r, ψ} → `YawSubsidence` if |λ| ≥ [`SLOW_REAL_ROOT_RAD_S`], else `Spiral` if the roll
//!    group holds at least a tenth of the yaw group's energy, else `YawSubsidence`.
//!
//! Names never depend on the sign of Re λ: hovering helicopters commonly have unstable phugoid
//! and Dutch-roll pairs.
//!
//! # Unique names: an assignment
//! The rules can give two modes of one list the same name (two pitch-dominated real roots in
//! hover; a real phugoid pair). A mode's name is therefore a [`ModeLabel`]: a family
//! ([`ModeName`]) and an instance, written `pitch_subsidence`, `pitch_subsidence_2`, ...; and
//! the labels of a list are chosen together, each used at most once, by a minimum-cost
//! assignment ([`assignment`], the Hungarian method) of modes to labels. The cost of giving a
//! mode the label (family f, instance k) is
//! - forbidden if f does not fit the mode's kind: rotor modes take `RotorInflow` only, rigid
//!   modes never; a longitudinal mode (rule 3) takes a longitudinal family (phugoid, short
//!   period, pitch or heave subsidence), a lateral one a lateral family (Dutch roll, roll
//!   subsidence, spiral, yaw subsidence, heading); `ShortPeriod` is oscillatory only, the
//!   subsidences, spiral and heading real only (a phugoid or Dutch roll may be either: their
//!   real branches);
//! - otherwise [`RULE_MISMATCH_COST`] if f is not the preferred name, plus 1 − the energy
//!   fraction of f's characteristic states ([`ModeName::characteristic_states`]), plus
//!   [`EXTRA_INSTANCE_COST`] × (k − 1).
//!
//! So a mode keeps its preferred name unless another mode fits that family better; the one that
//! fits less takes its next best family, and only when no unused family fits its kind a
//! numbered instance. In one list (no sweep) the instances of a family are numbered by
//! increasing natural frequency.
//!
//! # Coupled modes
//! Helicopters couple their axes strongly (heave and yaw through the rotor torque, pitch and
//! roll through the rotor's gyroscopic and aerodynamic cross-coupling), so a coupled
//! eigenvector's largest component can belong to the "wrong" axis. The coupled model's modes
//! therefore take the labels of the decoupled longitudinal (u, w, q, θ) and
//! lateral-directional (v, p, r, φ, ψ) subsystems' modes, by an assignment whose cost for a
//! decoupled mode's label is the relative eigenvalue distance ([`relative_distance`]) plus
//! [`COUPLED_SHAPE_WEIGHT`] × (1 − the modal assurance criterion ([`modal_assurance`]) of the
//! two shapes' point-model components), still forbidden across oscillatory/real where the
//! family says so. A coupled
//! mode may instead take a label no decoupled mode carries, at [`NEW_COUPLED_LABEL_COST`] plus
//! the one-list cost above, where a family of the other axis costs
//! [`COUPLED_AXIS_MISMATCH_COST`] instead of being forbidden: where coupling turns the decoupled pitch and heave subsidences into a pair,
//! that pair is a `short_period`; rotor modes always take such labels.
//!
//! # Over a sweep: branches
//! [`sweep`] names the lists of a sequence of state matrices (e.g. over airspeed) so that each
//! mode keeps one name along its branch:
//! 1. Between neighbouring points every eigenvalue (both members of a pair) is matched to one of
//!    the next point's by an assignment on relative eigenvalue distance plus 1 − MAC of the
//!    shapes (all states), so that eigenvectors tell apart modes whose eigenvalues cross.
//! 2. A mode whose eigenvalues all go to one mode of the same kind (real → real, pair → pair)
//!    that has no other predecessor *continues* there, unless its eigenvalue moves by
//!    [`MAX_CONTINUATION_MOVE`] of the larger modulus or more (the points are then too far apart
//!    to follow it, and the move is a regrouping). Two real roots going to one pair are a
//!    *coalescence*, a pair going to two real roots a *split*, any other grouping a
//!    *regrouping*; these are the [`TrackEvent`]s, where branches end and begin.
//! 3. A branch is a maximal chain of continuations. Its cost for a label is the sum of the
//!    one-list costs over its points. Branches are named longest first (then by start), each
//!    with its cheapest label not held by a branch that shares a point with it or ends at the
//!    point just before it starts (or starts just after it ends) — except across an event
//!    between the two: the branches after a coalescence or split may continue a name from
//!    before it (the pair of a coalescence takes whichever of its two real roots' names fits it
//!    best, or its own family's, e.g. `short_period` from pitch and heave subsidence; the other
//!    name ends there).
//!
//! So names are unique in every list, a name never jumps from one branch to another between
//! neighbouring points, and a branch is called by the family that fits it best over its whole
//! length (in hover and at speed alike). A point without a matrix breaks every branch.
//!
//! The eigen decomposition is nalgebra's real Schur form (Hessenberg reduction, implicit
//! double-shift QR), its 2×2 blocks rotated to complex triangular form and the eigenvectors by
//! back substitution ([`eigen_pairs`]). Mode naming follows the usual helicopter
//! flight-dynamics vocabulary (Padfield, *Helicopter Flight Dynamics*, ch. 4).
//!
//! # Where it lives
//! [`eigen`]: the eigen decomposition and each eigenvalue's derived quantities and shape;
//! [`naming`]: the naming rules and the labels of one list; [`assignment`]: the minimum-cost
//! assignment, eigenvalue distance and modal assurance criterion the naming and the tracking
//! share; [`sweep`]: branches over a sweep.

mod assignment;
mod eigen;
mod naming;
mod sweep;
#[cfg(test)]
mod tests;

pub use assignment::{assignment, match_nearest, modal_assurance, relative_distance};
pub use eigen::eigen_pairs;
pub use naming::{decoupled_modes, modes};
pub use sweep::{
    Analysis, MAX_CONTINUATION_MOVE, Sweep, SweepPoint, TrackEvent, TrackEventKind, sweep,
};

use crate::point_state::PointState;
use nalgebra::{Complex, DVector};
use serde::{Deserialize, Serialize, Serializer};
use std::fmt;
use thiserror::Error;

/// Number of point-model states that modes are named by.
pub const POINT_STATES: usize = 9;

/// Names of the point-model states, in order.
pub const STATE_NAMES: [&str; POINT_STATES] = ["u", "v", "w", "p", "q", "r", "phi", "theta", "psi"];

/// Typical magnitudes used to make eigenvector components comparable: velocities (m/s), rates
/// (rad/s), angles (rad).
pub const TYPICAL_STATE_MAGNITUDES: [f64; POINT_STATES] =
    [10.0, 10.0, 10.0, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1];

/// Typical magnitude of a state beyond the first nine (flap angles in rad, inflow ratios).
pub const TYPICAL_EXTRA_STATE_MAGNITUDE: f64 = 0.1;

/// Below this modulus (1/s) an eigenvalue counts as zero (an integrator pole).
pub const ZERO_EIGENVALUE: f64 = 1e-6;

/// Longitudinal oscillations slower than this (rad/s) and dominated by u and θ are phugoids
/// (hovering helicopters have phugoids of 0.3–0.8 rad/s; short periods at speed are faster).
pub const PHUGOID_MAX_FREQUENCY_RAD_S: f64 = 1.0;

/// Lateral real roots slower than this (1/s) are spiral candidates; faster ones subsidences.
pub const SLOW_REAL_ROOT_RAD_S: f64 = 0.2;

/// Naming cost of a family that is not the mode's preferred name (module doc).
pub const RULE_MISMATCH_COST: f64 = 1.0;

/// Naming cost of each instance beyond the first of a family (module doc): larger than any
/// fit difference, so that a second instance is used only when no unused family fits.
pub const EXTRA_INSTANCE_COST: f64 = 3.0;

/// Naming cost of a coupled mode taking a label that no decoupled mode carries (module doc).
pub const NEW_COUPLED_LABEL_COST: f64 = 2.0;

/// Cost of a new label (one no decoupled mode carries) of the other axis than a coupled
/// mode's energy says: a coupled mode mixes the axes, and one branch may lean either way along a
/// sweep, so the axis is a preference here, not a constraint (module doc).
pub const COUPLED_AXIS_MISMATCH_COST: f64 = 2.0;

/// Weight of 1 − MAC in a coupled mode's cost for a decoupled mode's label (module doc):
/// larger than [`NEW_COUPLED_LABEL_COST`], so that a coupled mode never takes the label of a
/// decoupled mode whose shape is orthogonal to its own (a sway root called a heave subsidence)
/// to free its own label for another mode.
pub const COUPLED_SHAPE_WEIGHT: f64 = 3.0;

/// Floor (1/s) of the scale of [`relative_distance`], so that roots near the origin compare by
/// their shapes rather than by a ratio of small numbers.
pub const DISTANCE_FLOOR_PER_S: f64 = 0.1;

/// The `Other` family: a last resort that keeps every assignment feasible.
const LAST_RESORT_COST: f64 = 1e3;

/// A label a mode cannot take (finite, so that the assignment stays well defined).
const FORBIDDEN: f64 = 1e9;

/// Relative tolerance on Im λ (times max(1, |λ|)) below which an eigenvalue is real.
const REAL_TOLERANCE: f64 = 1e-9;

/// Below this |Re λ| (1/s) a mode is neutrally stable: neither t½ nor t2 is given.
const NEUTRAL_TOLERANCE: f64 = 1e-12;

// The point states' indices, short.
const U: usize = PointState::U;
const V: usize = PointState::V;
const W: usize = PointState::W;
const P: usize = PointState::P;
const Q: usize = PointState::Q;
const R: usize = PointState::R;
const PHI: usize = PointState::ROLL;
const THETA: usize = PointState::PITCH;
const PSI: usize = PointState::YAW;

/// The longitudinal subsystem's states (u, w, q, θ).
const LONGITUDINAL_STATES: [usize; 4] = [U, W, Q, THETA];
/// The lateral-directional subsystem's states (v, p, r, φ, ψ).
const LATERAL_STATES: [usize; 5] = [V, P, R, PHI, PSI];

#[derive(Debug, Clone, Error, PartialEq)]
pub enum ModesError {
    #[error("state matrix is {rows}×{cols}; it must be square")]
    NotSquare { rows: usize, cols: usize },
    #[error(
        "state matrix has {n} states; at least {POINT_STATES} (u, v, w, p, q, r, φ, θ, ψ) are needed"
    )]
    TooSmall { n: usize },
    #[error("state matrix entry ({row}, {col}) is not finite")]
    NonFinite { row: usize, col: usize },
    #[error("eigenvalue iteration did not converge")]
    NoConvergence,
    #[error("no state matrix at this point of the sweep")]
    Missing,
}

/// What family a mode belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeName {
    Phugoid,
    ShortPeriod,
    PitchSubsidence,
    HeaveSubsidence,
    DutchRoll,
    RollSubsidence,
    Spiral,
    /// Heading / yaw-rate subsidence.
    YawSubsidence,
    /// The ψ integrator pole at the origin.
    Heading,
    /// Dominated by the states beyond the first nine (rotor inflow, rotor speed...).
    RotorInflow,
    /// A last resort of the naming assignment (a shape with no content at all).
    Other,
}

impl ModeName {
    /// Every family, in declaration order.
    pub const ALL: [ModeName; 11] = [
        ModeName::Phugoid,
        ModeName::ShortPeriod,
        ModeName::PitchSubsidence,
        ModeName::HeaveSubsidence,
        ModeName::DutchRoll,
        ModeName::RollSubsidence,
        ModeName::Spiral,
        ModeName::YawSubsidence,
        ModeName::Heading,
        ModeName::RotorInflow,
        ModeName::Other,
    ];

    /// The snake-case name (as serialised).
    pub fn as_str(self) -> &'static str {
        match self {
            ModeName::Phugoid => "phugoid",
            ModeName::ShortPeriod => "short_period",
            ModeName::PitchSubsidence => "pitch_subsidence",
            ModeName::HeaveSubsidence => "heave_subsidence",
            ModeName::DutchRoll => "dutch_roll",
            ModeName::RollSubsidence => "roll_subsidence",
            ModeName::Spiral => "spiral",
            ModeName::YawSubsidence => "yaw_subsidence",
            ModeName::Heading => "heading",
            ModeName::RotorInflow => "rotor_inflow",
            ModeName::Other => "other",
        }
    }

    /// Whether a mode of this family may be oscillatory (`true`) or real (`false`).
    pub fn allows(self, oscillatory: bool) -> bool {
        match self {
            ModeName::ShortPeriod => oscillatory,
            ModeName::PitchSubsidence
            | ModeName::HeaveSubsidence
            | ModeName::RollSubsidence
            | ModeName::Spiral
            | ModeName::YawSubsidence
            | ModeName::Heading => !oscillatory,
            ModeName::Phugoid | ModeName::DutchRoll | ModeName::RotorInflow | ModeName::Other => {
                true
            }
        }
    }

    /// `Some(true)` for the longitudinal families, `Some(false)` for the lateral-directional
    /// ones, `None` for rotor and other.
    pub fn is_longitudinal(self) -> Option<bool> {
        match self {
            ModeName::Phugoid
            | ModeName::ShortPeriod
            | ModeName::PitchSubsidence
            | ModeName::HeaveSubsidence => Some(true),
            ModeName::DutchRoll
            | ModeName::RollSubsidence
            | ModeName::Spiral
            | ModeName::YawSubsidence
            | ModeName::Heading => Some(false),
            ModeName::RotorInflow | ModeName::Other => None,
        }
    }

    /// The point-model states (indices into [`STATE_NAMES`]) whose energy fraction measures how
    /// well a mode fits this family: phugoid u, θ; short period w, q; pitch subsidence q, θ;
    /// heave subsidence w; Dutch roll v, r; roll subsidence p, φ; spiral φ, ψ; yaw subsidence
    /// r, ψ; heading ψ.
    pub fn characteristic_states(self) -> &'static [usize] {
        match self {
            ModeName::Phugoid => &[U, THETA],
            ModeName::ShortPeriod => &[W, Q],
            ModeName::PitchSubsidence => &[Q, THETA],
            ModeName::HeaveSubsidence => &[W],
            ModeName::DutchRoll => &[V, R],
            ModeName::RollSubsidence => &[P, PHI],
            ModeName::Spiral => &[PHI, PSI],
            ModeName::YawSubsidence => &[R, PSI],
            ModeName::Heading => &[PSI],
            ModeName::RotorInflow | ModeName::Other => &[],
        }
    }
}

impl fmt::Display for ModeName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A mode's name in its list: a family and which instance of it (1, 2, ...). Written as the
/// family's name, with `_k` appended for an instance k ≥ 2 (`phugoid`, `phugoid_2`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ModeLabel {
    pub name: ModeName,
    pub instance: u8,
}

impl fmt::Display for ModeLabel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.instance <= 1 {
            write!(f, "{}", self.name)
        } else {
            write!(f, "{}_{}", self.name, self.instance)
        }
    }
}

impl Serialize for ModeLabel {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// One eigenvalue (or complex pair) of the state matrix with its derived quantities.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mode {
    /// The family.
    pub name: ModeName,
    /// Which instance of the family in its list: 1, or 2, 3, ... (module doc); the pair
    /// (`name`, `instance`) is unique in a list — see [`Mode::label`].
    pub instance: u8,
    pub eigenvalue_re: f64,
    /// Positive (or zero) for the member of a pair that is reported.
    pub eigenvalue_im: f64,
    /// ζ = −Re λ / |λ|; 0 when Re λ is zero (within 1e-12 1/s).
    pub damping_ratio: f64,
    /// ωn = |λ| (rad/s).
    pub natural_frequency_rad_s: f64,
    /// ln 2 / (−Re λ), for stable modes.
    pub time_to_half_s: Option<f64>,
    /// ln 2 / Re λ, for unstable modes.
    pub time_to_double_s: Option<f64>,
    /// 2π / Im λ, for oscillatory modes.
    pub period_s: Option<f64>,
    /// |vᵢ / sᵢ| of the point-model states [u, v, w, p, q, r, φ, θ, ψ], scaled so that the
    /// largest is 1 (all 0 if the eigenvector has no point-model content).
    pub participation: [f64; POINT_STATES],
    /// The shape: the eigenvector over all states divided by the typical magnitudes, of unit
    /// length (module doc); not serialised.
    #[serde(skip)]
    pub shape: Vec<Complex<f64>>,
}

impl Mode {
    /// The mode's unique name in its list.
    pub fn label(&self) -> ModeLabel {
        ModeLabel {
            name: self.name,
            instance: self.instance,
        }
    }

    /// The eigenvalue (the positive-imaginary member of a pair).
    pub fn eigenvalue(&self) -> Complex<f64> {
        Complex::new(self.eigenvalue_re, self.eigenvalue_im)
    }

    /// A complex pair (rather than a real root).
    pub fn is_oscillatory(&self) -> bool {
        self.eigenvalue_im > 0.0
    }

    fn set_label(&mut self, label: ModeLabel) {
        self.name = label.name;
        self.instance = label.instance;
    }
}

/// One eigenvalue and its (right) eigenvector.
#[derive(Debug, Clone)]
pub struct EigenPair {
    pub eigenvalue: Complex<f64>,
    pub eigenvector: DVector<Complex<f64>>,
}
