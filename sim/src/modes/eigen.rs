//! The eigen decomposition of a state matrix (faer's dense real nonsymmetric solver) and, for
//! each eigenvalue or complex pair, its [`Mode`]: ζ, ωn, t½ / t2, period, participation and
//! the dimensionless shape, with its preferred name (the rules of the parent module's doc).

use super::naming::{energies, name_mode};
use super::{
    EigenPair, LATERAL_STATES, LONGITUDINAL_STATES, Mode, ModesError, NEUTRAL_TOLERANCE,
    POINT_STATES, REAL_TOLERANCE, TYPICAL_EXTRA_STATE_MAGNITUDE, TYPICAL_STATE_MAGNITUDES,
};
use nalgebra::{Complex, DMatrix, DVector};

fn check_matrix(a: &DMatrix<f64>) -> Result<(), ModesError> {
    let (rows, cols) = a.shape();
    if rows != cols {
        return Err(ModesError::NotSquare { rows, cols });
    }
    if rows < POINT_STATES {
        return Err(ModesError::TooSmall { n: rows });
    }
    for col in 0..cols {
        for row in 0..rows {
            if !a[(row, col)].is_finite() {
                return Err(ModesError::NonFinite { row, col });
            }
        }
    }
    Ok(())
}

/// All eigenvalues and right eigenvectors of a square real matrix (any size ≥ 1), each
/// eigenvector scaled to unit Euclidean norm.
pub fn eigen_pairs(a: &DMatrix<f64>) -> Result<Vec<EigenPair>, ModesError> {
    let (rows, cols) = a.shape();
    if rows != cols {
        return Err(ModesError::NotSquare { rows, cols });
    }
    let n = rows;
    if n == 0 {
        return Ok(Vec::new());
    }
    let m = faer::Mat::from_fn(n, n, |i, j| a[(i, j)]);
    let evd = m.eigen().map_err(|_| ModesError::NoConvergence)?;
    let s = evd.S().column_vector();
    let u = evd.U();
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let lambda = s[k];
        let mut v = DVector::from_fn(n, |i, _| {
            let c = u[(i, k)];
            Complex::new(c.re, c.im)
        });
        let norm = v.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
        if norm > 0.0 {
            v.unscale_mut(norm);
        }
        out.push(EigenPair {
            eigenvalue: Complex::new(lambda.re, lambda.im),
            eigenvector: v,
        });
    }
    Ok(out)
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
