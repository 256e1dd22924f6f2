//! The eigen decomposition of a state matrix (nalgebra's real Schur form, the eigenvectors by
//! back substitution) and, for each eigenvalue or complex pair, its [`Mode`]: ζ, ωn, t½ / t2,
//! period, participation and the dimensionless shape, with its preferred name (the rules of the
//! parent module's doc).

use super::naming::{energies, name_mode};
use super::{
    EigenPair, LATERAL_STATES, LONGITUDINAL_STATES, Mode, ModesError, NEUTRAL_TOLERANCE,
    POINT_STATES, REAL_TOLERANCE, TYPICAL_EXTRA_STATE_MAGNITUDE, TYPICAL_STATE_MAGNITUDES,
};
use nalgebra::{Complex, DMatrix, DVector, Schur};

fn check_matrix(a: &DMatrix<f64>) -> Result<(), ModesError> {
    let (rows, cols) = a.shape();
    if rows != cols {
        return Err(ModesError::NotSquare { rows, cols });
    }
    if rows < POINT_STATES {
        return Err(ModesError::TooSmall { n: rows });
    }
    all_finite(a)
}

/// `NonFinite` naming the first entry (column by column) that is NaN or infinite.
fn all_finite(a: &DMatrix<f64>) -> Result<(), ModesError> {
    match a.iter().position(|x| !x.is_finite()) {
        Some(k) => Err(ModesError::NonFinite {
            row: k % a.nrows(),
            col: k / a.nrows(),
        }),
        None => Ok(()),
    }
}

/// Iterations of the Schur decomposition's QR sweeps allowed per state (LAPACK allows 30
/// per eigenvalue; at least ten states' worth for small matrices).
const SCHUR_SWEEPS_PER_STATE: usize = 30;

/// Eigenvector components are rescaled (the whole vector, which the back substitution allows:
/// it is linear and homogeneous) when one grows beyond this, as it does along a defective
/// eigenvalue's Jordan chain, so that none overflows.
const RESCALE_ABOVE: f64 = 1e100;

/// All eigenvalues and right eigenvectors of a square real matrix (any size ≥ 1), each
/// eigenvector scaled to unit Euclidean norm.
///
/// nalgebra's real Schur decomposition A = Q T Qᵀ (Hessenberg reduction, implicit double-shift
/// QR) gives T quasi-triangular: 1×1 blocks for the real eigenvalues, 2×2 blocks for the
/// complex pairs. A unitary rotation of each 2×2 block makes T complex triangular, and each
/// eigenvector x of T follows by back substitution (as LAPACK's `trevc`: a pivot T_ii − λ
/// smaller than ε‖T‖ is replaced by ε‖T‖, so that a repeated or defective eigenvalue still
/// gives a finite eigenvector), v = Q x. A real eigenvalue has a real eigenvector; a complex
/// pair comes as λ (Im λ > 0) followed by its exact conjugate with the conjugate eigenvector.
pub fn eigen_pairs(a: &DMatrix<f64>) -> Result<Vec<EigenPair>, ModesError> {
    let (rows, cols) = a.shape();
    if rows != cols {
        return Err(ModesError::NotSquare { rows, cols });
    }
    let n = rows;
    if n == 0 {
        return Ok(Vec::new());
    }
    all_finite(a)?;
    let max_sweeps = SCHUR_SWEEPS_PER_STATE * n.max(10);
    let (q, t) = Schur::try_new(a.clone(), f64::EPSILON, max_sweeps)
        .ok_or(ModesError::NoConvergence)?
        .unpack();
    let mut tc = DMatrix::from_fn(n, n, |i, j| {
        if i <= j + 1 {
            Complex::new(t[(i, j)], 0.0)
        } else {
            Complex::new(0.0, 0.0)
        }
    });
    let mut qc = q.map(|x| Complex::new(x, 0.0));
    // The diagonal positions of T's eigenvalues, and whether each is the upper member of a pair.
    let mut roots: Vec<(usize, bool)> = Vec::with_capacity(n);
    let mut k = 0;
    while k < n {
        if k + 1 < n && t[(k + 1, k)] != 0.0 {
            let pair = triangularise_block(&mut tc, &mut qc, k);
            roots.push((k, pair));
            if !pair {
                roots.push((k + 1, false));
            }
            k += 2;
        } else {
            roots.push((k, false));
            k += 1;
        }
    }
    let t_norm = tc.iter().fold(0.0_f64, |m, c| m.max(c.norm()));
    let small_pivot = (f64::EPSILON * t_norm).max(f64::MIN_POSITIVE);
    let mut out = Vec::with_capacity(n);
    for (p, pair) in roots {
        let lambda = tc[(p, p)];
        let mut v = eigenvector(&tc, &qc, p, small_pivot);
        if pair {
            let conj = v.map(|c| c.conj());
            out.push(EigenPair {
                eigenvalue: lambda,
                eigenvector: v,
            });
            out.push(EigenPair {
                eigenvalue: lambda.conj(),
                eigenvector: conj,
            });
        } else {
            // A real eigenvalue's eigenvector is Q times T's real one: what the complex
            // rotations of the blocks add to its imaginary part is rounding.
            v.apply(|c| *c = Complex::new(c.re, 0.0));
            let norm = v.norm();
            if norm > 0.0 {
                v.unscale_mut(norm);
            }
            out.push(EigenPair {
                eigenvalue: lambda,
                eigenvector: v,
            });
        }
    }
    Ok(out)
}

/// Makes the 2×2 diagonal block of the real Schur form at (k, k) upper triangular by a unitary
/// similarity (applied to T and, on the right, to Q); true if the block holds a complex pair,
/// which then stands as λ (Im λ > 0) at (k, k) and its exact conjugate at (k + 1, k + 1).
fn triangularise_block(
    t: &mut DMatrix<Complex<f64>>,
    q: &mut DMatrix<Complex<f64>>,
    k: usize,
) -> bool {
    let (a, b, c, d) = (
        t[(k, k)].re,
        t[(k, k + 1)].re,
        t[(k + 1, k)].re,
        t[(k + 1, k + 1)].re,
    );
    // The block's eigenvalues, in the form nalgebra's decomposition used to keep it.
    let half_trace = 0.5 * (a + d);
    let half_difference = 0.5 * (a - d);
    let discriminant = b * c + half_difference * half_difference;
    let pair = discriminant < 0.0;
    let lambda = if pair {
        Complex::new(half_trace, (-discriminant).sqrt())
    } else {
        Complex::new(half_trace + discriminant.sqrt(), 0.0)
    };
    // An eigenvector (u1, u2) of the block for λ, the larger of its two forms, unit length.
    let from_lower = [lambda - d, Complex::new(c, 0.0)];
    let from_upper = [Complex::new(b, 0.0), lambda - a];
    let norm_of = |u: &[Complex<f64>; 2]| (u[0].norm_sqr() + u[1].norm_sqr()).sqrt();
    let u = if norm_of(&from_lower) >= norm_of(&from_upper) {
        from_lower
    } else {
        from_upper
    };
    let norm = norm_of(&u);
    let (u1, u2) = (u[0] / norm, u[1] / norm);
    // U = [[u1, −ū2], [u2, ū1]]: T ← Uᴴ T U, Q ← Q U.
    let n = t.nrows();
    for j in k..n {
        let (r0, r1) = (t[(k, j)], t[(k + 1, j)]);
        t[(k, j)] = u1.conj() * r0 + u2.conj() * r1;
        t[(k + 1, j)] = -u2 * r0 + u1 * r1;
    }
    let rotate_columns = |m: &mut DMatrix<Complex<f64>>, rows: usize| {
        for i in 0..rows {
            let (c0, c1) = (m[(i, k)], m[(i, k + 1)]);
            m[(i, k)] = c0 * u1 + c1 * u2;
            m[(i, k + 1)] = -c0 * u2.conj() + c1 * u1.conj();
        }
    };
    rotate_columns(t, k + 2);
    rotate_columns(q, n);
    t[(k + 1, k)] = Complex::new(0.0, 0.0);
    t[(k, k)] = lambda;
    t[(k + 1, k + 1)] = if pair {
        lambda.conj()
    } else {
        Complex::new(a + d - lambda.re, 0.0)
    };
    pair
}

/// The unit eigenvector Q x for the eigenvalue T_pp of the upper triangular T: x_p = 1, zero
/// below, the rows above by back substitution with pivots no smaller than `small_pivot`.
fn eigenvector(
    t: &DMatrix<Complex<f64>>,
    q: &DMatrix<Complex<f64>>,
    p: usize,
    small_pivot: f64,
) -> DVector<Complex<f64>> {
    let lambda = t[(p, p)];
    let mut x = DVector::from_element(p + 1, Complex::new(0.0, 0.0));
    x[p] = Complex::new(1.0, 0.0);
    for i in (0..p).rev() {
        let mut s = Complex::new(0.0, 0.0);
        for j in i + 1..=p {
            s += t[(i, j)] * x[j];
        }
        let mut pivot = t[(i, i)] - lambda;
        if pivot.norm() < small_pivot {
            pivot = Complex::new(small_pivot, 0.0);
        }
        x[i] = -s / pivot;
        let size = x[i].norm();
        if size > RESCALE_ABOVE {
            x.rows_mut(i, p + 1 - i).unscale_mut(size);
        }
    }
    let mut v = q.columns(0, p + 1) * x;
    let norm = v.norm();
    v.unscale_mut(norm);
    v
}

/// The coupled modes with their preferred names (rules), instance 1, sorted by frequency.
pub(super) fn raw_coupled(a: &DMatrix<f64>) -> Result<Vec<Mode>, ModesError> {
    check_matrix(a)?;
    let mut out: Vec<Mode> = eigen_pairs(a)?
        .iter()
        .filter(|e| is_upper(e.eigenvalue))
        .map(mode_of)
        .collect();
    sort_by_frequency(&mut out);
    Ok(out)
}

/// The decoupled subsystems' modes with their preferred names, longitudinal first.
pub(super) fn raw_decoupled(a: &DMatrix<f64>) -> Result<Vec<Mode>, ModesError> {
    check_matrix(a)?;
    let mut out = Vec::new();
    for group in [&LONGITUDINAL_STATES[..], &LATERAL_STATES[..]] {
        let sub = DMatrix::from_fn(group.len(), group.len(), |i, j| a[(group[i], group[j])]);
        let mut modes: Vec<Mode> = eigen_pairs(&sub)?
            .iter()
            .filter(|e| is_upper(e.eigenvalue))
            .map(|e| {
                let mut full = DVector::zeros(POINT_STATES);
                for (k, &i) in group.iter().enumerate() {
                    full[i] = e.eigenvector[k];
                }
                mode_of(&EigenPair {
                    eigenvalue: e.eigenvalue,
                    eigenvector: full,
                })
            })
            .collect();
        sort_by_frequency(&mut modes);
        out.extend(modes);
    }
    Ok(out)
}

fn is_upper(lambda: Complex<f64>) -> bool {
    lambda.im >= -REAL_TOLERANCE * lambda.norm().max(1.0)
}

pub(super) fn sort_by_frequency(modes: &mut [Mode]) {
    modes.sort_by(|x, y| {
        x.natural_frequency_rad_s
            .total_cmp(&y.natural_frequency_rad_s)
            .then(x.eigenvalue_re.total_cmp(&y.eigenvalue_re))
    });
}

fn mode_of(e: &EigenPair) -> Mode {
    let lambda = e.eigenvalue;
    let wn = lambda.norm();
    let oscillatory = lambda.im.abs() > REAL_TOLERANCE * wn.max(1.0);
    let (re, im) = if oscillatory {
        (lambda.re, lambda.im.abs())
    } else {
        (lambda.re, 0.0)
    };
    // The shape of the reported (upper) member.
    let flip = oscillatory && lambda.im < 0.0;
    let mut shape: Vec<Complex<f64>> = e
        .eigenvector
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let s = TYPICAL_STATE_MAGNITUDES
                .get(i)
                .copied()
                .unwrap_or(TYPICAL_EXTRA_STATE_MAGNITUDE);
            let c = if flip { c.conj() } else { *c };
            c / s
        })
        .collect();
    let norm = shape.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
    if norm > 0.0 {
        shape.iter_mut().for_each(|c| *c /= norm);
    }
    let mut scaled = [0.0; POINT_STATES];
    for (i, s) in scaled.iter_mut().enumerate() {
        *s = shape[i].norm();
    }
    let (_, extra_energy) = energies(&shape);
    let name = name_mode(&scaled, extra_energy, wn, oscillatory);
    let largest = scaled.iter().fold(0.0_f64, |m, &x| m.max(x));
    let participation = if largest > 0.0 {
        scaled.map(|x| x / largest)
    } else {
        [0.0; POINT_STATES]
    };
    let ln2 = std::f64::consts::LN_2;
    Mode {
        name,
        instance: 1,
        eigenvalue_re: re,
        eigenvalue_im: im,
        damping_ratio: if re.abs() > NEUTRAL_TOLERANCE {
            -re / wn
        } else {
            0.0
        },
        natural_frequency_rad_s: wn,
        time_to_half_s: (re < -NEUTRAL_TOLERANCE).then(|| ln2 / -re),
        time_to_double_s: (re > NEUTRAL_TOLERANCE).then(|| ln2 / re),
        period_s: oscillatory.then(|| 2.0 * std::f64::consts::PI / im),
        participation,
        shape,
    }
}

#[cfg(test)]
mod tests;
