//! The two forms the LPV plant flies: the nine body states of the point models, or with them
//! the main rotor's flap and inflow of the flap tables. Every place where the forms differ asks
//! [`Form`] once.

use super::tables::{FLAP_ROWS, affine, columns, is_stiff, trim_len};
use super::{FLAP, FLAP_POINT_STATES, STATE_LEN};
use crate::flap_model;
use crate::lpv::{FlapTables, Node, STATES};
use crate::stitching::{BODY_ROWS, FLAP_ANGLES};

/// Which point models the plant flies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// The 9-state tables: the body states [u, v, w, p, q, r, φ, θ, ψ].
    Body,
    /// The 18-state flap tables: the nine body states, then β0, β1c, β1s (rad), their rates
    /// (rad/s) and the inflow λ0, λ1s, λ1c; the plant's state carries the nine rotor states
    /// after the actuators.
    Flap,
}

impl Form {
    /// The form a model's tables allow: with flap when it has flap tables.
    pub fn of(has_flap: bool) -> Self {
        if has_flap { Self::Flap } else { Self::Body }
    }

    /// Point states of the tables flown: 9, or 18 with flap.
    pub const fn point_states(self) -> usize {
        match self {
            Self::Body => STATES,
            Self::Flap => FLAP_POINT_STATES,
        }
    }

    /// Rotor states the plant's state carries after the actuators (from index [`FLAP`]): none,
    /// or the nine of the flap tables.
    pub const fn rotor_states(self) -> usize {
        self.point_states() - STATES
    }

    /// Length of the plant's state.
    pub const fn state_len(self) -> usize {
        STATE_LEN + self.rotor_states()
    }

    /// The flap tables of `node` when this form flies them.
    pub fn flap_tables(self, node: &Node) -> Option<&FlapTables> {
        match self {
            Self::Body => None,
            Self::Flap => node.flap.as_ref(),
        }
    }

    /// The tabulated rows A·dz + B·du of interpolated tables `node` (their matrices start at
    /// its trim's end) at the perturbations `dz` (kept columns) and `du`: the six body rows, then
    /// with flap the six rotor rate and inflow rows.
    pub(super) fn tabulated(self, node: &[f64], dz: &[f64], du: &[f64]) -> [f64; FLAP_ROWS] {
        let at = trim_len(self.point_states());
        match self {
            Self::Body => affine::<BODY_ROWS, { columns(STATES) }>(node, at, dz, du),
            Self::Flap => affine::<FLAP_ROWS, { columns(FLAP_POINT_STATES) }>(node, at, dz, du),
        }
    }

    /// Writes the rotor states' derivatives of state `x` into `dx` from the tabulated rows
    /// `rows` (as [`Form::tabulated`]): dβ/dt = β̇ (the trim's rates are zero), then the rotor
    /// rows; nothing without flap.
    pub(super) fn rotor_derivative(self, x: &[f64], rows: &[f64; FLAP_ROWS], dx: &mut [f64]) {
        if self == Self::Flap {
            for i in 0..FLAP_ANGLES {
                dx[FLAP + i] = x[FLAP + FLAP_ANGLES + i];
            }
            dx[FLAP + FLAP_ANGLES..FLAP + flap_model::ROTOR_STATES]
                .copy_from_slice(&rows[BODY_ROWS..FLAP_ROWS]);
        }
    }

    /// Writes into `diag` (indexed by the plant's state) the diagonal entries of the rotor rows
    /// of interpolated tables `node` whose decay is too fast for RK4 at `dt_s` ([`is_stiff`]),
    /// and says whether there is one; never without flap: the body rows are never stiff at the
    /// air step.
    pub(super) fn stiff_rotor_diagonal(self, node: &[f64], dt_s: f64, diag: &mut [f64]) -> bool {
        if self == Self::Body {
            return false;
        }
        let n = FLAP_POINT_STATES;
        let at = trim_len(n);
        let mut any = false;
        for (k, p) in (STATES + FLAP_ANGLES..n).enumerate() {
            // Row p (after the body rows) of kept column p of the flat A − G.
            let d = node[at + columns(p) * FLAP_ROWS + BODY_ROWS + k];
            if is_stiff(d, dt_s) {
                diag[FLAP + p - STATES] = d;
                any = true;
            }
        }
        any
    }
}
