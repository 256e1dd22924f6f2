//! The eigen decomposition's unit tests: the eigen equation on seeded random dense matrices,
//! known complex pairs under a similarity, repeated and defective eigenvalues, exact conjugate
//! pairs and the shapes that are errors.

use super::*;
use nalgebra::{Complex, DMatrix};

/// A small deterministic generator (64-bit LCG), uniform in [−1, 1).
fn uniform(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

fn random_matrix(n: usize, seed: u64) -> DMatrix<f64> {
    let mut s = seed;
    DMatrix::from_fn(n, n, |_, _| uniform(&mut s))
}

/// A well-conditioned random similarity I + 0.3 R / √n.
fn similarity(n: usize, seed: u64) -> DMatrix<f64> {
    DMatrix::identity(n, n) + random_matrix(n, seed) * (0.3 / (n as f64).sqrt())
}

fn complexify(a: &DMatrix<f64>) -> DMatrix<Complex<f64>> {
    a.map(|x| Complex::new(x, 0.0))
}

/// ‖Av − λv‖ / ‖A‖ (Frobenius) of every pair; each eigenvector of unit norm and finite.
fn assert_eigen_equation(a: &DMatrix<f64>, pairs: &[EigenPair], tolerance: f64) {
    assert_eq!(pairs.len(), a.nrows());
    let ac = complexify(a);
    let scale = a.norm().max(f64::MIN_POSITIVE);
    for p in pairs {
        assert!(
            p.eigenvector
                .iter()
                .all(|c| c.re.is_finite() && c.im.is_finite()),
            "λ = {}: eigenvector not finite",
            p.eigenvalue
        );
        assert!(
            (p.eigenvector.norm() - 1.0).abs() < 1e-12,
            "λ = {}: ‖v‖ = {}",
            p.eigenvalue,
            p.eigenvector.norm()
        );
        let residual = (&ac * &p.eigenvector - &p.eigenvector * p.eigenvalue).norm() / scale;
        assert!(
            residual < tolerance,
            "λ = {}: ‖Av − λv‖ / ‖A‖ = {residual:e}",
            p.eigenvalue
        );
    }
}

/// Complex pairs come as the upper member followed by its exact conjugate, with the conjugate
/// eigenvector; real eigenvalues have real eigenvectors.
fn assert_exact_conjugates(pairs: &[EigenPair]) {
    let mut k = 0;
    while k < pairs.len() {
        let p = &pairs[k];
        if p.eigenvalue.im == 0.0 {
            assert!(p.eigenvector.iter().all(|c| c.im == 0.0));
            k += 1;
        } else {
            assert!(
                p.eigenvalue.im > 0.0,
                "upper member first: {}",
                p.eigenvalue
            );
            let lower = &pairs[k + 1];
            assert_eq!(lower.eigenvalue, p.eigenvalue.conj());
            assert_eq!(lower.eigenvector, p.eigenvector.map(|c| c.conj()));
            k += 2;
        }
    }
}

/// The largest relative distance |λ − μ| / max(|μ|, 1) from each expected μ to the nearest
/// computed eigenvalue, with each computed eigenvalue used once.
fn largest_eigenvalue_error(pairs: &[EigenPair], expected: &[Complex<f64>]) -> f64 {
    assert_eq!(pairs.len(), expected.len());
    let mut unused: Vec<Complex<f64>> = pairs.iter().map(|p| p.eigenvalue).collect();
    let mut worst = 0.0_f64;
    for mu in expected {
        let (k, d) = unused
            .iter()
            .enumerate()
            .map(|(k, l)| (k, (l - mu).norm()))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap();
        unused.swap_remove(k);
        worst = worst.max(d / mu.norm().max(1.0));
    }
    worst
}

#[test]
fn random_dense_matrices_satisfy_the_eigen_equation() {
    for n in 9..=40 {
        for seed in 0..3_u64 {
            let a = random_matrix(n, 1000 * n as u64 + seed);
            let pairs = eigen_pairs(&a).unwrap();
            assert_eigen_equation(&a, &pairs, 1e-10);
            assert_exact_conjugates(&pairs);
            // All n eigenvalues: their sum is the trace and V Λ V⁻¹ gives A back.
            let trace: Complex<f64> = pairs.iter().map(|p| p.eigenvalue).sum();
            assert!((trace.re - a.trace()).abs() < 1e-10 * a.norm());
            assert!(trace.im.abs() < 1e-10 * a.norm());
            let v = DMatrix::from_fn(n, n, |i, j| pairs[j].eigenvector[i]);
            let lambda = DMatrix::from_fn(n, n, |i, j| {
                if i == j {
                    pairs[i].eigenvalue
                } else {
                    Complex::new(0.0, 0.0)
                }
            });
            let back = &v * lambda * v.clone().try_inverse().unwrap();
            let error = (back - complexify(&a)).norm() / a.norm();
            assert!(
                error < 1e-8,
                "n = {n}, seed {seed}: ‖VΛV⁻¹ − A‖ / ‖A‖ = {error:e}"
            );
        }
    }
}

#[test]
fn badly_scaled_matrices_satisfy_the_eigen_equation() {
    // Point models mix m/s and rad: D R D⁻¹ with D over six decades.
    for n in [9, 15, 18, 40] {
        let r = random_matrix(n, 77 + n as u64);
        let d: Vec<f64> = (0..n)
            .map(|i| 10f64.powf(-3.0 + 6.0 * i as f64 / (n - 1) as f64))
            .collect();
        let a = DMatrix::from_fn(n, n, |i, j| r[(i, j)] * d[i] / d[j]);
        let pairs = eigen_pairs(&a).unwrap();
        assert_eigen_equation(&a, &pairs, 1e-10);
        assert_exact_conjugates(&pairs);
    }
}

#[test]
fn known_complex_pairs_under_a_similarity() {
    // Rotation-scaling blocks [[σ, ω], [−ω, σ]] (eigenvalues σ ± iω), real roots and a zero.
    let blocks = [(-0.03, 0.4), (-1.0, 2.0), (0.2, 1.1), (-5.0, 30.0)];
    let reals = [-4.0, -0.05, 0.0, 3.0];
    let n = 2 * blocks.len() + reals.len();
    let mut b = DMatrix::zeros(n, n);
    let mut expected = Vec::new();
    for (k, &(sigma, omega)) in blocks.iter().enumerate() {
        let i = 2 * k;
        b[(i, i)] = sigma;
        b[(i + 1, i + 1)] = sigma;
        b[(i, i + 1)] = omega;
        b[(i + 1, i)] = -omega;
        expected.push(Complex::new(sigma, omega));
        expected.push(Complex::new(sigma, -omega));
    }
    for (k, &l) in reals.iter().enumerate() {
        let i = 2 * blocks.len() + k;
        b[(i, i)] = l;
        expected.push(Complex::new(l, 0.0));
    }
    let s = similarity(n, 5);
    let a = &s * &b * s.clone().try_inverse().unwrap();
    let pairs = eigen_pairs(&a).unwrap();
    assert_eigen_equation(&a, &pairs, 1e-10);
    assert_exact_conjugates(&pairs);
    let error = largest_eigenvalue_error(&pairs, &expected);
    assert!(error < 1e-10, "largest relative eigenvalue error {error:e}");
    // Each upper member's eigenvector is S (e_i + i e_{i+1}) up to a complex scale.
    let ac = complexify(&a);
    for p in pairs.iter().filter(|p| p.eigenvalue.im > 0.0) {
        let k = blocks
            .iter()
            .position(|&(sigma, omega)| (p.eigenvalue - Complex::new(sigma, omega)).norm() < 1e-8)
            .unwrap();
        let w = complexify(&s).column(2 * k) + complexify(&s).column(2 * k + 1) * Complex::i();
        let mac = (w.dotc(&p.eigenvector)).norm_sqr() / w.norm_squared();
        assert!((mac - 1.0).abs() < 1e-10, "block {k}: MAC {mac}");
        assert!((&ac * &w - &w * p.eigenvalue).norm() < 1e-10 * w.norm() * a.norm());
    }
}

#[test]
fn identity_has_independent_unit_eigenvectors() {
    let n = 9;
    let pairs = eigen_pairs(&DMatrix::identity(n, n)).unwrap();
    assert!(pairs.iter().all(|p| p.eigenvalue == Complex::new(1.0, 0.0)));
    let v = DMatrix::from_fn(n, n, |i, j| pairs[j].eigenvector[i]);
    let gram = v.adjoint() * &v;
    assert!((gram - DMatrix::identity(n, n)).norm() < 1e-14);
}

#[test]
fn repeated_eigenvalues_keep_their_eigenspaces() {
    // diag(−1, −1, 2, 2, 2, 0, 0, −3, 0.5) under a similarity: three double or triple
    // eigenvalues, the zeros like the heading's integrator, all diagonalisable.
    let diagonal = [-1.0, -1.0, 2.0, 2.0, 2.0, 0.0, 0.0, -3.0, 0.5];
    let n = diagonal.len();
    let s = similarity(n, 11);
    let s_inv = s.clone().try_inverse().unwrap();
    let a = &s * DMatrix::from_diagonal(&DVector::from_row_slice(&diagonal)) * &s_inv;
    let pairs = eigen_pairs(&a).unwrap();
    assert_eigen_equation(&a, &pairs, 1e-10);
    let expected: Vec<Complex<f64>> = diagonal.iter().map(|&l| Complex::new(l, 0.0)).collect();
    let error = largest_eigenvalue_error(&pairs, &expected);
    assert!(error < 1e-7, "largest relative eigenvalue error {error:e}");
    // The eigenvectors of each repeated eigenvalue span its eigenspace: in S's basis they are
    // zero outside the eigenvalue's coordinates and independent within them.
    for value in [-1.0, 2.0, 0.0] {
        let coordinates: Vec<usize> = (0..n).filter(|&i| diagonal[i] == value).collect();
        let vectors: Vec<DVector<Complex<f64>>> = pairs
            .iter()
            .filter(|p| (p.eigenvalue.re - value).abs() < 1e-6)
            .map(|p| complexify(&s_inv) * &p.eigenvector)
            .collect();
        assert_eq!(vectors.len(), coordinates.len());
        let within = DMatrix::from_fn(coordinates.len(), vectors.len(), |i, j| {
            vectors[j][coordinates[i]] / vectors[j].norm()
        });
        let smallest = within.singular_values().min();
        assert!(
            smallest > 1e-3,
            "λ = {value}: eigenvectors nearly dependent ({smallest:e})"
        );
    }
}

#[test]
fn defective_jordan_blocks_give_finite_unit_eigenvectors() {
    // A nilpotent 24×24 Jordan block, as it stands (already triangular: every pivot is zero,
    // and the chain grows by 1/ε a row, far past overflow unless rescaled).
    let mut j = DMatrix::zeros(24, 24);
    for i in 0..23 {
        j[(i, i + 1)] = 1.0;
    }
    let pairs = eigen_pairs(&j).unwrap();
    assert_eigen_equation(&j, &pairs, 1e-10);
    for p in &pairs {
        assert_eq!(p.eigenvalue, Complex::new(0.0, 0.0));
        // The one eigenvector e₁, up to a phase.
        assert!((p.eigenvector[0].norm() - 1.0).abs() < 1e-12);
    }
    // A 3×3 Jordan block of −0.5 among other roots, under a similarity.
    let n = 9;
    let mut b = DMatrix::zeros(n, n);
    for i in 0..3 {
        b[(i, i)] = -0.5;
    }
    b[(0, 1)] = 1.0;
    b[(1, 2)] = 1.0;
    for (i, l) in [
        (3, -2.0),
        (4, 0.7),
        (5, -0.1),
        (6, 0.0),
        (7, 1.5),
        (8, -7.0),
    ] {
        b[(i, i)] = l;
    }
    b[(3, 4)] = 2.0;
    let s = similarity(n, 23);
    let a = &s * &b * s.clone().try_inverse().unwrap();
    let pairs = eigen_pairs(&a).unwrap();
    assert_eigen_equation(&a, &pairs, 1e-10);
    assert_exact_conjugates(&pairs);
    // The three computed roots near −0.5 (split by about ε^(1/3)) all point along the block's
    // one eigenvector S e₁.
    let w = s.column(0).map(|x| Complex::new(x, 0.0));
    let near: Vec<&EigenPair> = pairs
        .iter()
        .filter(|p| (p.eigenvalue - Complex::new(-0.5, 0.0)).norm() < 1e-3)
        .collect();
    assert_eq!(near.len(), 3);
    for p in near {
        let mac = w.dotc(&p.eigenvector).norm_sqr() / w.norm_squared();
        assert!((mac - 1.0).abs() < 1e-6, "λ = {}: MAC {mac}", p.eigenvalue);
    }
}

#[test]
fn small_matrices_and_bad_input() {
    assert!(eigen_pairs(&DMatrix::zeros(0, 0)).unwrap().is_empty());
    let one = eigen_pairs(&DMatrix::from_element(1, 1, -2.5)).unwrap();
    assert_eq!(one[0].eigenvalue, Complex::new(-2.5, 0.0));
    assert_eq!(one[0].eigenvector[0], Complex::new(1.0, 0.0));
    // 2×2: a rotation-scaling pair and a real pair.
    let pair = DMatrix::from_row_slice(2, 2, &[-1.0, 3.0, -2.0, -1.0]);
    let pairs = eigen_pairs(&pair).unwrap();
    assert_eigen_equation(&pair, &pairs, 1e-14);
    assert_exact_conjugates(&pairs);
    assert!((pairs[0].eigenvalue - Complex::new(-1.0, 6f64.sqrt())).norm() < 1e-14);
    let real = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 3.0, -4.0]);
    let pairs = eigen_pairs(&real).unwrap();
    assert_eigen_equation(&real, &pairs, 1e-14);
    assert_exact_conjugates(&pairs);
    assert!(pairs.iter().all(|p| p.eigenvalue.im == 0.0));
    assert_eq!(
        eigen_pairs(&DMatrix::zeros(3, 2)).unwrap_err(),
        ModesError::NotSquare { rows: 3, cols: 2 }
    );
    let mut a = DMatrix::identity(3, 3);
    a[(1, 2)] = f64::INFINITY;
    assert_eq!(
        eigen_pairs(&a).unwrap_err(),
        ModesError::NonFinite { row: 1, col: 2 }
    );
}
