//! The continuous-time algebraic Riccati equation (CARE) of the linear-quadratic regulator:
//!
//! AᵀX + XA − X B R⁻¹ Bᵀ X + Q = 0,  X = Xᵀ ≥ 0,  A − B R⁻¹ BᵀX stable,
//!
//! and the LQR gain K = R⁻¹BᵀX (control u = −K x).
//!
//! # Method
//! 1. **Matrix sign function** of the Hamiltonian H = [[A, −G], [−Q, −Aᵀ]], G = B R⁻¹ Bᵀ, by
//!    the Newton iteration Z ← (Z/c + c Z⁻¹)/2 with determinant scaling c = |det Z|^(1/2n)
//!    (Byers, "Solving the algebraic Riccati equation with the matrix sign function", Linear
//!    Algebra Appl. 85, 1987). With W = sign(H), the stable invariant subspace [I; X] satisfies
//!    (W + I)[I; X] = 0, so X is the least-squares solution of
//!    [W₁₂; W₂₂ + I] X = −[W₁₁ + I; W₂₁] (an SVD solve), then symmetrised.
//! 2. **Newton–Kleinman refinement** (Kleinman, IEEE TAC 13, 1968): with K = R⁻¹BᵀX and
//!    A_K = A − BK, solve the Lyapunov equation A_KᵀX⁺ + X⁺A_K = −(Q + KᵀRK) (as a Kronecker
//!    linear system, fine for the design models' ≤ 30 states) and keep X⁺ while the residual
//!    falls. Each step converges quadratically from a stabilising start, which the sign
//!    function provides; the refinement removes the sign iteration's conditioning losses.
//!
//! The result carries the relative residual ‖AᵀX + XA − XGX + Q‖_F / (‖AᵀX‖_F + ‖XA‖_F +
//! ‖XGX‖_F + ‖Q‖_F) and the closed-loop spectral abscissa. A problem without a stabilising
//! solution (unstabilisable (A, B) or an undetectable unstable mode of (A, Q)) shows up as
//! eigenvalues of H on the imaginary axis: the sign iteration does not converge, and the solver
//! says so rather than returning a non-stabilising X.

use nalgebra::DMatrix;
use thiserror::Error;

/// Iteration limit of the sign function.
const SIGN_MAX_ITERATIONS: usize = 100;
/// Relative step at which the sign iteration has converged.
const SIGN_TOLERANCE: f64 = 1e-12;
/// Newton–Kleinman steps at most.
const KLEINMAN_MAX_STEPS: usize = 8;
/// Relative residual above which a solution is refused.
const RESIDUAL_LIMIT: f64 = 1e-8;

/// Why a CARE could not be solved.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CareError {
    #[error("CARE: {what} has shape {rows}×{cols}, expected {expected}")]
    Shape {
        what: &'static str,
        rows: usize,
        cols: usize,
        expected: String,
    },
    #[error("CARE: {what} contains a non-finite value")]
    NonFinite { what: &'static str },
    #[error("CARE: R is not symmetric positive definite")]
    RNotPositiveDefinite,
    #[error(
        "CARE: the Hamiltonian has eigenvalues on or near the imaginary axis (the sign \
         iteration did not converge in {iterations} steps): (A, B) not stabilisable or (A, Q) \
         not detectable"
    )]
    NoStabilisingSolution { iterations: usize },
    #[error("CARE: solution residual {residual:.2e} above {RESIDUAL_LIMIT:.0e}")]
    Inaccurate { residual: f64 },
    #[error("CARE: the closed loop A − BK is not stable (spectral abscissa {abscissa:.3e} 1/s)")]
    NotStabilising { abscissa: f64 },
}

/// A solved CARE.
#[derive(Debug, Clone, PartialEq)]
pub struct CareSolution {
    /// The stabilising solution X (n × n, symmetric).
    pub x: DMatrix<f64>,
    /// The LQR gain K = R⁻¹BᵀX (m × n), for u = −K x.
    pub k: DMatrix<f64>,
    /// Relative residual of the Riccati equation (see the module docs).
    pub residual: f64,
    /// Largest real part of the eigenvalues of A − BK (1/s), negative.
    pub closed_loop_abscissa: f64,
    /// Sign-function iterations taken.
    pub sign_iterations: usize,
    /// Newton–Kleinman steps kept.
    pub kleinman_steps: usize,
}

fn check_shape(
    what: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), CareError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(CareError::Shape {
            what,
            rows: m.nrows(),
            cols: m.ncols(),
            expected: format!("{rows}×{cols}"),
        });
    }
    if m.iter().any(|v| !v.is_finite()) {
        return Err(CareError::NonFinite { what });
    }
    Ok(())
}

/// The relative Riccati residual of X (see the module docs).
pub fn residual(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>, x: &DMatrix<f64>) -> f64 {
    let atx = a.transpose() * x;
    let xa = x * a;
    let xgx = x * g * x;
    let r = &atx + &xa - &xgx + q;
    let scale = atx.norm() + xa.norm() + xgx.norm() + q.norm();
    if scale == 0.0 { 0.0 } else { r.norm() / scale }
}

/// Largest real part of the eigenvalues of `m` (+∞ if they cannot be computed).
pub fn spectral_abscissa(m: &DMatrix<f64>) -> f64 {
    sim::linearize::eigenvalues(m)
        .map(|ev| ev.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max))
        .unwrap_or(f64::INFINITY)
}

/// Solves AᵀX + XA = −C for X by the Kronecker form (I ⊗ Aᵀ + Aᵀ ⊗ I) vec X = −vec C.
/// `None` if the operator is singular (A has eigenvalues λᵢ + λⱼ = 0).
pub fn lyapunov(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let at = a.transpose();
    let mut op = DMatrix::zeros(n * n, n * n);
    // vec is column-major: X[(i, j)] at j*n + i. (AᵀX)[(i, j)] = Σ_k Aᵀ[(i, k)] X[(k, j)],
    // (XA)[(i, j)] = Σ_k X[(i, k)] A[(k, j)].
    for j in 0..n {
        for i in 0..n {
            let row = j * n + i;
            for k in 0..n {
                op[(row, j * n + k)] += at[(i, k)];
                op[(row, k * n + i)] += a[(k, j)];
            }
        }
    }
    let rhs = DMatrix::from_iterator(n * n, 1, c.iter().map(|v| -v));
    let sol = op.lu().solve(&rhs)?;
    let x = DMatrix::from_column_slice(n, n, sol.as_slice());
    Some((&x + x.transpose()) * 0.5)
}

/// The stabilising solution of the CARE for (A, B, Q, R) and the LQR gain.
pub fn solve(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<CareSolution, CareError> {
    let n = a.nrows();
    let m = b.ncols();
    check_shape("A", a, n, n)?;
    check_shape("B", b, n, m)?;
    check_shape("Q", q, n, n)?;
    check_shape("R", r, m, m)?;
    let q = (q + q.transpose()) * 0.5;
    let r = (r + r.transpose()) * 0.5;
    let r_chol = r
        .clone()
        .cholesky()
        .ok_or(CareError::RNotPositiveDefinite)?;
    let r_inv_bt = r_chol.solve(&b.transpose());
    let g = b * &r_inv_bt;

    // Hamiltonian and its sign.
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-&q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let mut z = h;
    let mut iterations = 0;
    let mut converged = false;
    let mut scaling = true;
    let mut last_step = f64::INFINITY;
    while iterations < SIGN_MAX_ITERATIONS {
        iterations += 1;
        let lu = z.clone().lu();
        let Some(z_inv) = lu.try_inverse() else {
            break;
        };
        // Determinant scaling (from the LU's log-determinant) while far from convergence.
        let c = if scaling {
            let log_det: f64 = lu.u().diagonal().iter().map(|d| d.abs().ln()).sum();
            let c = (-log_det / (2 * n) as f64).exp();
            if c.is_finite() && c > 0.0 { c } else { 1.0 }
        } else {
            1.0
        };
        let next = (&z * c + z_inv / c) * 0.5;
        let step = (&next - &z).norm();
        let size = next.norm();
        z = next;
        if !(size.is_finite() && step.is_finite()) {
            break;
        }
        if step <= 1e-2 * size {
            scaling = false;
        }
        // Converged, or stagnating at round-off after the quadratic phase.
        if step <= SIGN_TOLERANCE * size || (step <= 1e-8 * size && step >= last_step) {
            converged = true;
            break;
        }
        last_step = step;
    }
    if !converged {
        return Err(CareError::NoStabilisingSolution { iterations });
    }
    let w = z;
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&w.view((0, n), (n, n)));
    let mut w22 = w.view((n, n), (n, n)).clone_owned();
    for i in 0..n {
        w22[(i, i)] += 1.0;
    }
    lhs.view_mut((n, 0), (n, n)).copy_from(&w22);
    let mut rhs = DMatrix::zeros(2 * n, n);
    let mut w11 = w.view((0, 0), (n, n)).clone_owned();
    for i in 0..n {
        w11[(i, i)] += 1.0;
    }
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-w11));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-w.view((n, 0), (n, n)).clone_owned()));
    let svd = lhs.svd(true, true);
    let x = svd
        .solve(&rhs, f64::EPSILON * (2 * n) as f64)
        .map_err(|_| CareError::NoStabilisingSolution { iterations })?;
    let mut x = (&x + x.transpose()) * 0.5;
    let mut res = residual(a, &g, &q, &x);

    // Newton–Kleinman refinement while the residual falls.
    let mut kleinman_steps = 0;
    for _ in 0..KLEINMAN_MAX_STEPS {
        let k = &r_inv_bt * &x;
        let ak = a - b * &k;
        let c = &q + k.transpose() * &r * &k;
        let Some(next) = lyapunov(&ak, &c) else {
            break;
        };
        let next_res = residual(a, &g, &q, &next);
        if next_res.is_nan() || next_res >= res {
            break;
        }
        let improvement = res / next_res;
        x = next;
        res = next_res;
        kleinman_steps += 1;
        if improvement < 2.0 {
            break;
        }
    }
    if res.is_nan() || res > RESIDUAL_LIMIT {
        return Err(CareError::Inaccurate { residual: res });
    }
    let k = &r_inv_bt * &x;
    let abscissa = spectral_abscissa(&(a - b * &k));
    if abscissa.is_nan() || abscissa >= 0.0 {
        return Err(CareError::NotStabilising { abscissa });
    }
    Ok(CareSolution {
        x,
        k,
        residual: res,
        closed_loop_abscissa: abscissa,
        sign_iterations: iterations,
        kleinman_steps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Complex;

    /// Independent method: X = X₂X₁⁻¹ from the Hamiltonian's stable eigenvectors.
    fn hamiltonian_eigenvector_solution(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
    ) -> DMatrix<f64> {
        let n = a.nrows();
        let g = b * r.clone().try_inverse().unwrap() * b.transpose();
        let mut h = DMatrix::zeros(2 * n, 2 * n);
        h.view_mut((0, 0), (n, n)).copy_from(a);
        h.view_mut((0, n), (n, n)).copy_from(&(-&g));
        h.view_mut((n, 0), (n, n)).copy_from(&(-q));
        h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
        let pairs = sim::modes::eigen_pairs(&h).unwrap();
        let stable: Vec<_> = pairs.iter().filter(|p| p.eigenvalue.re < 0.0).collect();
        assert_eq!(stable.len(), n);
        let x1 = DMatrix::from_fn(n, n, |i, j| stable[j].eigenvector[i]);
        let x2 = DMatrix::from_fn(n, n, |i, j| stable[j].eigenvector[n + i]);
        let x = x2 * x1.try_inverse().unwrap();
        assert!(x.iter().all(|c: &Complex<f64>| c.im.abs() < 1e-8));
        x.map(|c| c.re)
    }

    /// A deterministic pseudo-random matrix (a linear congruential generator).
    fn lcg_matrix(rows: usize, cols: usize, seed: u64) -> DMatrix<f64> {
        let mut s = seed;
        DMatrix::from_fn(rows, cols, |_, _| {
            s = s
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        })
    }

    #[test]
    fn scalar_care_matches_its_closed_form() {
        // 2 a x − b² x² / r + q = 0 → x = r (a + √(a² + b² q / r)) / b²
        for &(a, b, q, r) in &[
            (1.0, 2.0, 3.0, 0.5),
            (-2.0, 0.3, 10.0, 4.0),
            (0.0, 1.0, 1.0, 1.0),
        ] {
            let s = solve(
                &DMatrix::from_element(1, 1, a),
                &DMatrix::from_element(1, 1, b),
                &DMatrix::from_element(1, 1, q),
                &DMatrix::from_element(1, 1, r),
            )
            .unwrap();
            let exact = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
            assert!(
                (s.x[(0, 0)] - exact).abs() <= 1e-12 * exact,
                "{} vs {exact}",
                s.x[(0, 0)]
            );
            assert!((s.k[(0, 0)] - b * exact / r).abs() <= 1e-12 * exact.max(1.0));
        }
    }

    #[test]
    fn double_integrator_has_the_textbook_solution() {
        // ẍ = u, Q = I, R = 1: X = [[√3, 1], [1, √3]], K = [1, √3].
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let s = solve(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1)).unwrap();
        let r3 = 3.0_f64.sqrt();
        let expected = DMatrix::from_row_slice(2, 2, &[r3, 1.0, 1.0, r3]);
        assert!((&s.x - expected).norm() < 1e-12, "{}", s.x);
        assert!((s.k[(0, 0)] - 1.0).abs() < 1e-12 && (s.k[(0, 1)] - r3).abs() < 1e-12);
        assert!(s.residual < 1e-14);
    }

    #[test]
    fn unstable_coupled_system_agrees_with_the_hamiltonian_eigenvectors() {
        // 12 states (unstable), 4 inputs, Bryson-like diagonal weights.
        let n = 12;
        let mut a = lcg_matrix(n, n, 7) * 2.0;
        for i in 0..n {
            a[(i, i)] += 0.3;
        }
        let b = lcg_matrix(n, 4, 11);
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(n, |i, _| 1.0 + i as f64));
        let r = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![0.5, 1.0, 2.0, 10.0]));
        assert!(
            spectral_abscissa(&a) > 0.0,
            "the test system must be unstable"
        );
        let s = solve(&a, &b, &q, &r).unwrap();
        let oracle = hamiltonian_eigenvector_solution(&a, &b, &q, &r);
        let diff = (&s.x - &oracle).norm() / oracle.norm();
        assert!(diff < 1e-10, "sign+Kleinman vs eigenvectors: {diff:.2e}");
        assert!(s.residual < 1e-13, "residual {:.2e}", s.residual);
        assert!(s.closed_loop_abscissa < 0.0);
        // X symmetric positive definite (Q > 0).
        assert!((&s.x - s.x.transpose()).norm() < 1e-12 * s.x.norm());
        assert!(s.x.clone().cholesky().is_some());
    }

    #[test]
    fn lyapunov_solution_satisfies_its_equation() {
        let mut a = lcg_matrix(6, 6, 3);
        for i in 0..6 {
            a[(i, i)] -= 3.0;
        }
        let c = DMatrix::identity(6, 6);
        let x = lyapunov(&a, &c).unwrap();
        let r = a.transpose() * &x + &x * &a + &c;
        assert!(r.norm() < 1e-12, "{}", r.norm());
    }

    #[test]
    fn uncontrollable_unstable_mode_is_refused() {
        // The second state grows and no input reaches it.
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, 0.5]);
        let b = DMatrix::from_row_slice(2, 1, &[1.0, 0.0]);
        let e = solve(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1));
        assert!(e.is_err(), "{e:?}");
    }

    #[test]
    fn bad_shapes_and_values_are_named() {
        let a = DMatrix::identity(2, 2);
        let b = DMatrix::from_row_slice(3, 1, &[0.0, 1.0, 0.0]);
        let e = solve(&a, &b, &a, &DMatrix::identity(1, 1)).unwrap_err();
        assert!(e.to_string().contains("B has shape 3×1"), "{e}");
        let mut q = DMatrix::identity(2, 2);
        q[(0, 1)] = f64::NAN;
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let e = solve(&a, &b, &q, &DMatrix::identity(1, 1)).unwrap_err();
        assert_eq!(e, CareError::NonFinite { what: "Q" });
        let e = solve(&a, &b, &a, &DMatrix::from_element(1, 1, -1.0)).unwrap_err();
        assert_eq!(e, CareError::RNotPositiveDefinite);
    }
}
