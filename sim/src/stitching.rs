//! The stitching form of the LPV model (Tobias & Tischler, “A Model Stitching Architecture for
//! Continuous Full Flight-Envelope Simulation of Fixed-Wing Aircraft and Rotorcraft from
//! Discrete Point Linear Models”, US Army AMRDEC SR-16-001, 2016): the translational gravity and
//! kinematic terms g(z) of the point states and their Jacobian G(z), which the tables hold as
//! A − G and the plant computes exactly; which rows of a point model are tabulated; and the
//! attitude columns of A, which are G's (the loads see the attitude through gravity only).
//! Used by the model builder ([`crate::lpv`]), which writes the attitude columns so and checks
//! a file's, and by the plant ([`crate::lpv_plant`]), which flies A − G.

use crate::lpv::{STATES, StateMatrix};
use crate::point_state::PointState;
use crate::rigid_body::STANDARD_GRAVITY_M_S2;
use nalgebra::{DMatrix, SVector, Vector3};

/// Rows of A and B the plant uses: the body accelerations u̇, v̇, ẇ, ṗ, q̇, ṙ (the attitude
/// kinematics are exact) and, with flap, the six rotor rows other than the flap angles'.
pub const BODY_ROWS: usize = 6;
/// Flap angles β0, β1c, β1s: their rows are the exact kinematics dβ/dt = β̇, not tabulated.
pub const FLAP_ANGLES: usize = 3;
/// Columns of the attitude φ, θ, ψ in the point states.
pub const ATTITUDE: std::ops::Range<usize> = PointState::ATTITUDE;

/// Rows of an `n`-state point model the plant tabulates (see [`BODY_ROWS`]).
pub fn tabulated_rows(n: usize) -> impl Iterator<Item = usize> + Clone {
    (0..BODY_ROWS).chain((STATES + FLAP_ANGLES).min(n)..n)
}

/// (row, column, value) of the attitude columns of the rows the plant tabulates, for the
/// point model with trim state `x0` (9 or 18 states): the gravity term's derivatives G(X0),
/// zero in the rotational and rotor rows. The plant carries the attitude through the exact
/// gravity term only, which is the whole of it in free air; a point model's own values there
/// differ by its finite differences' noise (below 1e-5 1/s² on the default grid).
pub fn attitude_columns(x0: &[f64]) -> impl Iterator<Item = (usize, usize, f64)> {
    let g = gravity_kinematic_jacobian(&SVector::from_column_slice(&x0[..STATES]));
    tabulated_rows(x0.len())
        .flat_map(move |r| ATTITUDE.map(move |c| (r, c, if r < STATES { g[(r, c)] } else { 0.0 })))
}

/// The translational gravity and kinematic terms g(z) of the point states
/// z = [u, v, w, p, q, r, φ, θ, ψ].
pub fn gravity_kinematic(z: &SVector<f64, STATES>) -> Vector3<f64> {
    let g = STANDARD_GRAVITY_M_S2;
    let s = PointState::from(*z);
    let (u, v, w) = (s.u_m_s, s.v_m_s, s.w_m_s);
    let (p, q, r, phi, theta) = (s.p_rad_s, s.q_rad_s, s.r_rad_s, s.roll_rad, s.pitch_rad);
    Vector3::new(
        -g * theta.sin() - (q * w - r * v),
        g * theta.cos() * phi.sin() - (r * u - p * w),
        g * theta.cos() * phi.cos() - (p * v - q * u),
    )
}

/// ∂g/∂z (3×9) of [`gravity_kinematic`], in the translational rows of a 9×9 matrix.
pub fn gravity_kinematic_jacobian(z: &SVector<f64, STATES>) -> StateMatrix {
    let g = STANDARD_GRAVITY_M_S2;
    let s = PointState::from(*z);
    let (u, v, w) = (s.u_m_s, s.v_m_s, s.w_m_s);
    let (p, q, r, phi, theta) = (s.p_rad_s, s.q_rad_s, s.r_rad_s, s.roll_rad, s.pitch_rad);
    let (sp, cp) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let mut j = StateMatrix::zeros();
    // Row u̇.
    j[(0, 1)] = r;
    j[(0, 2)] = -q;
    j[(0, 4)] = -w;
    j[(0, 5)] = v;
    j[(0, 7)] = -g * ct;
    // Row v̇.
    j[(1, 0)] = -r;
    j[(1, 2)] = p;
    j[(1, 3)] = w;
    j[(1, 5)] = -u;
    j[(1, 6)] = g * ct * cp;
    j[(1, 7)] = -g * st * sp;
    // Row ẇ.
    j[(2, 0)] = q;
    j[(2, 1)] = -p;
    j[(2, 3)] = -v;
    j[(2, 4)] = u;
    j[(2, 6)] = -g * ct * sp;
    j[(2, 7)] = -g * st * cp;
    j
}

/// A point model's A (9 or 18 states, trim state `x0`) less G(X0) in its body rows: the part
/// the plant tabulates, g(x) − g(X0) being computed exactly.
pub fn less_gravity(a: &DMatrix<f64>, x0: &[f64]) -> DMatrix<f64> {
    let g = gravity_kinematic_jacobian(&SVector::from_column_slice(&x0[..STATES]));
    let mut out = a.clone();
    for r in 0..STATES {
        for c in 0..STATES {
            out[(r, c)] -= g[(r, c)];
        }
    }
    out
}

/// A point model's A with its tabulated attitude columns set to gravity's
/// ([`attitude_columns`]): how the builder writes them (the point models differ there by
/// their finite differences' noise).
pub fn with_gravity_attitude(a: &DMatrix<f64>, x0: &[f64]) -> DMatrix<f64> {
    let mut a = a.clone();
    for (r, c, g) in attitude_columns(x0) {
        a[(r, c)] = g;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    /// G is g's Jacobian: central differences of g at an arbitrary point state.
    #[test]
    fn the_jacobian_is_the_derivative_of_the_gravity_and_kinematic_terms() {
        let z = SVector::<f64, STATES>::from_column_slice(&[
            30.0, -2.0, 3.5, 0.2, -0.1, 0.05, 0.3, -0.2, 1.0,
        ]);
        let j = gravity_kinematic_jacobian(&z);
        let h = 1e-6;
        for c in 0..STATES {
            let (mut zp, mut zm) = (z, z);
            zp[c] += h;
            zm[c] -= h;
            let d = (gravity_kinematic(&zp) - gravity_kinematic(&zm)) / (2.0 * h);
            for r in 0..3 {
                assert!(
                    (j[(r, c)] - d[r]).abs() < 1e-6,
                    "({r}, {c}): {} {}",
                    j[(r, c)],
                    d[r]
                );
            }
            for r in 3..STATES {
                assert_eq!(j[(r, c)], 0.0);
            }
        }
        // Level and at rest: gravity along body z alone.
        let g = gravity_kinematic(&SVector::zeros());
        assert_eq!(g, Vector3::new(0.0, 0.0, STANDARD_GRAVITY_M_S2));
    }

    /// The attitude columns of a flap model: gravity's in the translational rows, zero in the
    /// rotational and tabulated rotor rows, none in the flap angles' rows (not tabulated).
    #[test]
    fn attitude_columns_are_gravitys_in_the_tabulated_rows() {
        let mut x0 = vec![0.0; 18];
        x0[PointState::PITCH] = 0.1;
        let cols: Vec<_> = attitude_columns(&x0).collect();
        assert_eq!(cols.len(), (BODY_ROWS + 18 - STATES - FLAP_ANGLES) * 3);
        assert!(
            cols.iter()
                .all(|&(r, _, _)| !(STATES..STATES + FLAP_ANGLES).contains(&r))
        );
        let theta = cols.iter().find(|&&(r, c, _)| r == 0 && c == 7).unwrap().2;
        assert_eq!(theta, -STANDARD_GRAVITY_M_S2 * 0.1_f64.cos());
        assert!(
            cols.iter()
                .filter(|&&(r, _, _)| r >= 3)
                .all(|&(_, _, g)| g == 0.0)
        );
    }
}
