//! The node tables as the LPV plant flies them: each node's point model with the gravity and
//! kinematic Jacobian taken out of its A, flat ([`PlantNode`]), so that their weighted sum at
//! one ρ ([`Interpolated`]) is one vectorised loop; and the affine rows A·dz + B·du of such
//! tables.

use super::form::Form;
use super::{AIR_STEP_S, EXPONENTIAL_MIN_DECAY, FLAP_POINT_STATES};
use crate::flap_model;
use crate::lpv::{INPUTS, Node, STATES, dynamic};
use crate::stitching::{ATTITUDE, BODY_ROWS, FLAP_ANGLES, less_gravity, tabulated_rows};
use nalgebra::{DMatrix, SMatrixView, SVectorView, Vector3};

/// Tabulated rows the plant uses with flap: the six body rows, then the rotor's rate and inflow
/// rows (its angle rows are kinematic, dβ/dt = β̇).
pub(super) const FLAP_ROWS: usize = BODY_ROWS + flap_model::ROTOR_STATES - FLAP_ANGLES;
/// Largest interpolated table: with flap.
const MAX_TABLE_LEN: usize = table_len(FLAP_POINT_STATES, FLAP_ROWS);

/// Whether a diagonal entry d (1/s) of A is a decay too fast for RK4 at step `h_s`.
pub(super) fn is_stiff(d: f64, h_s: f64) -> bool {
    d * h_s < -EXPONENTIAL_MIN_DECAY
}

/// |λ|max (1/s) of a point model's A, or with `without_stiff` of A less the stiff diagonal
/// entries of its rotor rows (those the plant's step integrates exactly at the air step).
pub(super) fn fastest_mode(a: &DMatrix<f64>, without_stiff: bool) -> f64 {
    let n = a.nrows();
    let stiff = |r: usize, c: usize| {
        without_stiff && r == c && r >= STATES + FLAP_ANGLES && is_stiff(a[(r, r)], AIR_STEP_S)
    };
    DMatrix::from_fn(n, n, |r, c| if stiff(r, c) { 0.0 } else { a[(r, c)] })
        .complex_eigenvalues()
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max)
}

/// Length of a node's tables for `n` point states and `rows` used rows: X0 (n), U0 (6), then
/// the used rows of A − G(X0) (rows × [`columns`]: its attitude columns, zero, are left out)
/// and of B (rows × 6), column-major. A node's flat data ([`PlantNode`]) follows them with the
/// trim slopes ∂X0/∂V (n) and ∂U0/∂V (6) above the node and below it (zero when the model has
/// none).
const fn table_len(n: usize, rows: usize) -> usize {
    trim_len(n) + rows * (columns(n) + INPUTS)
}

/// Columns of A − G the plant keeps for `n` point states: all but the attitude's.
pub(super) const fn columns(n: usize) -> usize {
    n - (ATTITUDE.end - ATTITUDE.start)
}

/// Length of a node's trim, X0 and U0, for `n` point states.
pub(super) const fn trim_len(n: usize) -> usize {
    n + INPUTS
}

/// One node with the gravity/kinematic Jacobian removed from its A, flat so that the weighted
/// sum of the nodes (made once a step, [`super::LpvPlant::interpolate_into`]) is one vectorised
/// loop.
#[derive(Debug, Clone)]
pub(super) struct PlantNode {
    pub(super) data: Vec<f64>,
}

impl PlantNode {
    /// From a node's tables of `form`.
    pub(super) fn new(node: &Node, form: Form) -> Self {
        let (x0, a, b) = flown_tables(node, form);
        let n = x0.len();
        let residual = less_gravity(&a, &x0);
        let rows: Vec<usize> = tabulated_rows(n).collect();
        let mut data = Vec::with_capacity(table_len(n, rows.len()) + 2 * trim_len(n));
        data.extend_from_slice(&x0);
        data.extend_from_slice(node.u0.as_slice());
        for (c, col) in residual.column_iter().enumerate() {
            if !ATTITUDE.contains(&c) {
                data.extend(rows.iter().map(|&r| col[r]));
            }
        }
        for col in b.column_iter() {
            data.extend(rows.iter().map(|&r| col[r]));
        }
        for above in [true, false] {
            let slopes = trim_slopes(node, form, above);
            if slopes.is_empty() {
                data.extend(std::iter::repeat_n(0.0, trim_len(n)));
            } else {
                data.extend(slopes);
            }
        }
        Self { data }
    }
}

/// The node tables interpolated at one ρ (as [`table_len`]) and the trim's gravity and
/// kinematic term g(X0), both fixed while ρ is.
pub(super) struct Interpolated {
    pub(super) data: [f64; MAX_TABLE_LEN],
    pub(super) g0: Vector3<f64>,
}

impl Interpolated {
    pub(super) fn new() -> Self {
        Self {
            data: [0.0; MAX_TABLE_LEN],
            g0: Vector3::zeros(),
        }
    }
}

/// The trim slopes above and below (`above`) of the tables a node is flown with, in the order
/// of its trim (empty when the model has none).
fn trim_slopes(node: &Node, form: Form, above: bool) -> Vec<f64> {
    let (Some(x0), Some(u0)) = (&node.x0_per_m_s, &node.u0_per_m_s) else {
        return Vec::new();
    };
    let mut s = x0.side(above).to_vec();
    if let Some(f) = form.flap_tables(node) {
        s.extend_from_slice(f.x0_per_m_s.as_ref().map_or(&[], |r| r.side(above)));
    }
    s.extend_from_slice(u0.side(above));
    s
}

/// The point model a node is flown with: trim state, A and B — its flap tables when `form`
/// flies them (and it has them), else its 9-state ones.
pub(super) fn flown_tables(node: &Node, form: Form) -> (Vec<f64>, DMatrix<f64>, DMatrix<f64>) {
    match form.flap_tables(node) {
        Some(f) => (f.point_trim(node), dynamic(&f.a), dynamic(&f.b)),
        None => (
            node.x0.as_slice().to_vec(),
            dynamic(&node.a),
            dynamic(&node.b),
        ),
    }
}

/// rows-vector A·dz + B·du of a flat node's matrices (R rows, C kept columns, see
/// [`table_len`]), which start at `at`.
pub(super) fn affine<const R: usize, const C: usize>(
    node: &[f64],
    at: usize,
    dz: &[f64],
    du: &[f64],
) -> [f64; FLAP_ROWS] {
    let a = SMatrixView::<f64, R, C>::from_slice(&node[at..at + R * C]);
    let b = SMatrixView::<f64, R, INPUTS>::from_slice(&node[at + R * C..at + R * (C + INPUTS)]);
    let acc = a * SVectorView::<f64, C>::from_slice(&dz[..C])
        + b * SVectorView::<f64, INPUTS>::from_slice(du);
    let mut out = [0.0; FLAP_ROWS];
    out[..R].copy_from_slice(acc.as_slice());
    out
}
