//! Eigen-analysis of a linearised flight-dynamics model ẋ = A x + B u: eigenvalues, damping,
//! frequency, time to half / double amplitude, and a name for every mode.
//!
//! The first nine states are the paper's point-model states
//! x = [u, v, w, p, q, r, φ, θ, ψ] (m/s, rad/s, rad). A full-order model may append further
//! states (blade flap, inflow, rotor speed, actuators...); modes are named by the first nine
//! components only, and a mode whose eigenvector lives mostly in the extra states is called
//! [`ModeName::RotorInflow`].
//!
//! # Derived quantities
//! For an eigenvalue λ: ωn = |λ|, ζ = −Re λ / |λ| (0 when Re λ = 0, within 1e-12 1/s), t½ = ln 2 / (−Re λ) when
//! Re λ < 0, t2 = ln 2 / Re λ when Re λ > 0, period = 2π / |Im λ| for a complex pair. One
//! [`Mode`] is returned per complex-conjugate pair (its positive-imaginary member) and per real
//! eigenvalue, sorted by natural frequency.
//!
//! # Naming rules
//! The eigenvector v is made dimensionless by typical state magnitudes
//! ([`TYPICAL_STATE_MAGNITUDES`]: 10 m/s for velocities, 0.1 rad/s for rates, 0.1 rad for
//! angles, [`TYPICAL_EXTRA_STATE_MAGNITUDE`] for extra states) and each component's "energy"
//! is |vᵢ / sᵢ|². Then, in this order:
//! 1. extra-state energy larger than the rigid-body energy → `RotorInflow`;
//! 2. |λ| < [`ZERO_EIGENVALUE`] and ψ the largest rigid-body component → `Heading`;
//! 3. longitudinal energy (u, w, q, θ) ≥ lateral-directional energy (v, p, r, φ, ψ) →
//!    longitudinal, otherwise lateral-directional;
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
//! Helicopters couple their axes strongly (heave and yaw through the rotor torque, pitch and
//! roll through the rotor's gyroscopic and aerodynamic cross-coupling), so a coupled
//! eigenvector's largest component can belong to the "wrong" axis. The rules are therefore
//! applied to the modes of the decoupled longitudinal (u, w, q, θ) and lateral-directional
//! (v, p, r, φ, ψ) subsystems of A, and each coupled eigenvalue takes the name of the nearest
//! decoupled one (a greedy one-to-one matching by distance in the complex plane); rules 1–2
//! are applied to the coupled eigenvector itself.
//!
//! `Other` is kept for eigenvectors with no rigid-body content at all in a 9-state model
//! (cannot happen for a valid eigenvector) and for future rules. Names never depend on the
//! sign of Re λ: hovering helicopters commonly have unstable phugoid and Dutch-roll pairs.
//!
//! The eigen decomposition is faer's dense real nonsymmetric solver (Hessenberg reduction,
//! QR iteration to real Schur form, back substitution for the eigenvectors). Mode naming follows
//! the usual helicopter flight-dynamics vocabulary (Padfield, *Helicopter Flight Dynamics*,
//! ch. 4).

use nalgebra::{Complex, DMatrix, DVector};
use serde::{Deserialize, Serialize};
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

/// Relative tolerance on Im λ (times max(1, |λ|)) below which an eigenvalue is real.
const REAL_TOLERANCE: f64 = 1e-9;

/// Below this |Re λ| (1/s) a mode is neutrally stable: neither t½ nor t2 is given.
const NEUTRAL_TOLERANCE: f64 = 1e-12;

const U: usize = 0;
const V: usize = 1;
const W: usize = 2;
const P: usize = 3;
const Q: usize = 4;
const R: usize = 5;
const PHI: usize = 6;
const THETA: usize = 7;
const PSI: usize = 8;

/// The longitudinal subsystem's states (u, w, q, θ).
const LONGITUDINAL_STATES: [usize; 4] = [U, W, Q, THETA];
/// The lateral-directional subsystem's states (v, p, r, φ, ψ).
const LATERAL_STATES: [usize; 5] = [V, P, R, PHI, PSI];

#[derive(Debug, Error, PartialEq)]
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
}

/// What a mode is called.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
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
    /// Dominated by the states beyond the first nine (rotor flap, inflow...).
    RotorInflow,
    Other,
}

/// One eigenvalue (or complex pair) of the state matrix with its derived quantities.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mode {
    pub name: ModeName,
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
}

/// One eigenvalue and its (right) eigenvector.
#[derive(Debug, Clone)]
pub struct EigenPair {
    pub eigenvalue: Complex<f64>,
    pub eigenvector: DVector<Complex<f64>>,
}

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

/// The modes of the state matrix `a` (n × n, n ≥ 9, first nine states as in the module doc),
/// one per real eigenvalue and per complex pair, sorted by natural frequency.
pub fn modes(a: &DMatrix<f64>) -> Result<Vec<Mode>, ModesError> {
    check_matrix(a)?;
    let upper = |e: &&EigenPair| e.eigenvalue.im >= -REAL_TOLERANCE * e.eigenvalue.norm().max(1.0);
    let mut out: Vec<Mode> = eigen_pairs(a)?.iter().filter(upper).map(mode_of).collect();
    // Names from the decoupled subsystems, matched to the coupled eigenvalues (module doc).
    let candidates: Vec<(Complex<f64>, ModeName)> = decoupled_modes(a)?
        .iter()
        .map(|m| (Complex::new(m.eigenvalue_re, m.eigenvalue_im), m.name))
        .collect();
    let named: Vec<usize> = (0..out.len())
        .filter(|&i| !matches!(out[i].name, ModeName::RotorInflow | ModeName::Heading))
        .collect();
    let coupled: Vec<Complex<f64>> = named
        .iter()
        .map(|&i| Complex::new(out[i].eigenvalue_re, out[i].eigenvalue_im))
        .collect();
    let targets: Vec<Complex<f64>> = candidates.iter().map(|c| c.0).collect();
    for (k, j) in match_nearest(&coupled, &targets) {
        out[named[k]].name = candidates[j].1;
    }
    out.sort_by(|x, y| {
        x.natural_frequency_rad_s
            .total_cmp(&y.natural_frequency_rad_s)
            .then(x.eigenvalue_re.total_cmp(&y.eigenvalue_re))
    });
    Ok(out)
}

/// A one-to-one matching of `a` to `b` by distance in the complex plane, greedy over all pairs
/// (closest pair first): the (index in `a`, index in `b`) pairs, as many as the shorter list.
pub fn match_nearest(a: &[Complex<f64>], b: &[Complex<f64>]) -> Vec<(usize, usize)> {
    let mut pairs: Vec<(f64, usize, usize)> = a
        .iter()
        .enumerate()
        .flat_map(|(i, x)| {
            b.iter()
                .enumerate()
                .map(move |(j, y)| ((x - y).norm(), i, j))
        })
        .collect();
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
    let (mut used_a, mut used_b) = (vec![false; a.len()], vec![false; b.len()]);
    let mut out = Vec::with_capacity(a.len().min(b.len()));
    for (_, i, j) in pairs {
        if !used_a[i] && !used_b[j] {
            used_a[i] = true;
            used_b[j] = true;
            out.push((i, j));
        }
    }
    out
}

/// The modes of the decoupled longitudinal (u, w, q, θ) and lateral-directional (v, p, r, φ, ψ)
/// subsystems of `a` — the presentation of the paper's Fig. 4 — longitudinal first, each group
/// sorted by natural frequency. Participation refers to the nine point-model states, with zeros
/// for the other group.
pub fn decoupled_modes(a: &DMatrix<f64>) -> Result<Vec<Mode>, ModesError> {
    check_matrix(a)?;
    let upper = |e: &&EigenPair| e.eigenvalue.im >= -REAL_TOLERANCE * e.eigenvalue.norm().max(1.0);
    let mut out = Vec::new();
    for group in [&LONGITUDINAL_STATES[..], &LATERAL_STATES[..]] {
        let sub = DMatrix::from_fn(group.len(), group.len(), |i, j| a[(group[i], group[j])]);
        let mut modes: Vec<Mode> = eigen_pairs(&sub)?
            .iter()
            .filter(upper)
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
        modes.sort_by(|x, y| {
            x.natural_frequency_rad_s
                .total_cmp(&y.natural_frequency_rad_s)
        });
        out.extend(modes);
    }
    Ok(out)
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
    let ln2 = std::f64::consts::LN_2;
    let mut scaled = [0.0; POINT_STATES];
    for (i, s) in scaled.iter_mut().enumerate() {
        *s = e.eigenvector[i].norm() / TYPICAL_STATE_MAGNITUDES[i];
    }
    let extra_energy: f64 = e
        .eigenvector
        .iter()
        .skip(POINT_STATES)
        .map(|c| c.norm_sqr() / (TYPICAL_EXTRA_STATE_MAGNITUDE * TYPICAL_EXTRA_STATE_MAGNITUDE))
        .sum();
    let name = name_mode(&scaled, extra_energy, wn, oscillatory);
    let largest = scaled.iter().fold(0.0_f64, |m, &x| m.max(x));
    let participation = if largest > 0.0 {
        scaled.map(|x| x / largest)
    } else {
        [0.0; POINT_STATES]
    };
    Mode {
        name,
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
    }
}

/// The naming rules of the module doc. `scaled` holds |vᵢ / sᵢ| of the nine point states.
fn name_mode(
    scaled: &[f64; POINT_STATES],
    extra_energy: f64,
    wn: f64,
    oscillatory: bool,
) -> ModeName {
    let e = scaled.map(|x| x * x);
    let rigid: f64 = e.iter().sum();
    if extra_energy > rigid {
        return ModeName::RotorInflow;
    }
    if rigid == 0.0 {
        return ModeName::Other;
    }
    let psi_largest = (0..POINT_STATES).all(|i| e[PSI] >= e[i]);
    if wn < ZERO_EIGENVALUE && psi_largest {
        return ModeName::Heading;
    }
    let longitudinal = e[U] + e[W] + e[Q] + e[THETA];
    let lateral = e[V] + e[P] + e[R] + e[PHI] + e[PSI];
    if longitudinal >= lateral {
        if oscillatory {
            if e[U] + e[THETA] > e[W] + e[Q] && wn < PHUGOID_MAX_FREQUENCY_RAD_S {
                ModeName::Phugoid
            } else {
                ModeName::ShortPeriod
            }
        } else {
            let pitch = e[Q] + e[THETA];
            if e[U] >= e[W] && e[U] >= pitch {
                ModeName::Phugoid
            } else if e[W] >= pitch {
                ModeName::HeaveSubsidence
            } else {
                ModeName::PitchSubsidence
            }
        }
    } else if oscillatory {
        ModeName::DutchRoll
    } else {
        let roll = e[P] + e[PHI];
        let yaw = e[R] + e[PSI];
        let slow = wn < SLOW_REAL_ROOT_RAD_S;
        if e[V] > roll && e[V] > yaw {
            ModeName::DutchRoll
        } else if roll >= yaw {
            if slow {
                ModeName::Spiral
            } else {
                ModeName::RollSubsidence
            }
        } else if slow && roll >= 0.1 * yaw {
            ModeName::Spiral
        } else {
            ModeName::YawSubsidence
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Places the 2×2 block [[σ, −ωd k], [ωd / k, σ]] on states (i, j): eigenvalues σ ± iωd
    /// with |xᵢ| / |xⱼ| = k.
    fn put_pair(a: &mut DMatrix<f64>, i: usize, j: usize, wn: f64, zeta: f64, k: f64) {
        let sigma = -zeta * wn;
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        a[(i, i)] = sigma;
        a[(j, j)] = sigma;
        a[(i, j)] = -wd * k;
        a[(j, i)] = wd / k;
    }

    /// Block-diagonal 9×9 of known systems: phugoid (u, θ) 0.3 rad/s ζ = −0.1; short period
    /// (w, q) 2 rad/s ζ = 0.5; Dutch roll (v, r) 1.2 rad/s ζ = 0.15; and on (p, φ, ψ):
    /// ṗ = −4p, φ̇ = p − 0.05φ, ψ̇ = 0.02φ (roll subsidence −4, spiral −0.05, heading 0).
    fn known_model() -> DMatrix<f64> {
        let mut a = DMatrix::zeros(9, 9);
        put_pair(&mut a, U, THETA, 0.3, -0.1, 100.0);
        put_pair(&mut a, W, Q, 2.0, 0.5, 100.0);
        put_pair(&mut a, V, R, 1.2, 0.15, 100.0);
        a[(P, P)] = -4.0;
        a[(PHI, P)] = 1.0;
        a[(PHI, PHI)] = -0.05;
        a[(PSI, PHI)] = 0.02;
        a
    }

    fn find(modes: &[Mode], name: ModeName) -> &Mode {
        let found: Vec<&Mode> = modes.iter().filter(|m| m.name == name).collect();
        assert_eq!(found.len(), 1, "{name:?} in {modes:#?}");
        found[0]
    }

    fn pair(wn: f64, zeta: f64) -> (f64, f64) {
        (-zeta * wn, wn * (1.0 - zeta * zeta).sqrt())
    }

    #[test]
    fn known_block_diagonal_model_is_named_and_measured() {
        let modes = modes(&known_model()).unwrap();
        assert_eq!(modes.len(), 6, "3 pairs + 3 real roots: {modes:#?}");
        let ln2 = std::f64::consts::LN_2;
        for (name, wn, zeta) in [
            (ModeName::Phugoid, 0.3, -0.1),
            (ModeName::ShortPeriod, 2.0, 0.5),
            (ModeName::DutchRoll, 1.2, 0.15),
        ] {
            let m = find(&modes, name);
            let (re, im) = pair(wn, zeta);
            assert!((m.eigenvalue_re - re).abs() < 1e-10, "{m:?}");
            assert!((m.eigenvalue_im - im).abs() < 1e-10, "{m:?}");
            assert!((m.natural_frequency_rad_s - wn).abs() < 1e-10);
            assert!((m.damping_ratio - zeta).abs() < 1e-10);
            let period = m.period_s.unwrap();
            assert!((period - 2.0 * std::f64::consts::PI / im).abs() < 1e-8);
            if zeta < 0.0 {
                assert!(m.time_to_half_s.is_none());
                assert!((m.time_to_double_s.unwrap() - ln2 / re).abs() < 1e-8);
            } else {
                assert!(m.time_to_double_s.is_none());
                assert!((m.time_to_half_s.unwrap() - ln2 / -re).abs() < 1e-8);
            }
        }
        let phugoid = find(&modes, ModeName::Phugoid);
        assert!(phugoid.participation[U] > 0.99 && phugoid.participation[THETA] > 0.99);
        assert!(phugoid.participation[W] < 1e-9);

        for (name, lambda) in [
            (ModeName::RollSubsidence, -4.0),
            (ModeName::Spiral, -0.05),
            (ModeName::Heading, 0.0),
        ] {
            let m = find(&modes, name);
            assert!((m.eigenvalue_re - lambda).abs() < 1e-10, "{m:?}");
            assert_eq!(m.eigenvalue_im, 0.0);
            assert!(m.period_s.is_none());
            if lambda < 0.0 {
                assert!((m.damping_ratio - 1.0).abs() < 1e-12);
                assert!((m.time_to_half_s.unwrap() - ln2 / -lambda).abs() < 1e-8);
                assert!(m.time_to_double_s.is_none());
            }
        }
        // Sorted by natural frequency: heading first, roll subsidence last.
        assert_eq!(modes[0].name, ModeName::Heading);
        assert_eq!(modes[5].name, ModeName::RollSubsidence);
    }

    #[test]
    fn names_do_not_depend_on_stability() {
        let mut a = known_model();
        put_pair(&mut a, W, Q, 2.0, -0.3, 100.0);
        put_pair(&mut a, V, R, 1.2, -0.2, 100.0);
        put_pair(&mut a, U, THETA, 0.3, 0.4, 100.0);
        let modes = modes(&a).unwrap();
        assert!(
            find(&modes, ModeName::ShortPeriod)
                .time_to_double_s
                .is_some()
        );
        assert!(find(&modes, ModeName::DutchRoll).time_to_double_s.is_some());
        assert!(find(&modes, ModeName::Phugoid).time_to_half_s.is_some());
    }

    #[test]
    fn real_roots_of_a_hover_like_model() {
        // u̇ = −0.02u; v̇ = −0.1v; ẇ = −0.35w; q̇ = −1.5q, θ̇ = q − 0.12θ;
        // ṗ = −6p, φ̇ = p − 0.03φ; ṙ = −0.8r, ψ̇ = r.
        let mut a = DMatrix::zeros(9, 9);
        a[(U, U)] = -0.02;
        a[(V, V)] = -0.1;
        a[(W, W)] = -0.35;
        a[(Q, Q)] = -1.5;
        a[(THETA, Q)] = 1.0;
        a[(THETA, THETA)] = -0.12;
        a[(P, P)] = -6.0;
        a[(PHI, P)] = 1.0;
        a[(PHI, PHI)] = -0.03;
        a[(R, R)] = -0.8;
        a[(PSI, R)] = 1.0;
        let modes = modes(&a).unwrap();
        assert_eq!(modes.len(), 9);
        let name_of = |lambda: f64| {
            let m: Vec<&Mode> = modes
                .iter()
                .filter(|m| (m.eigenvalue_re - lambda).abs() < 1e-10)
                .collect();
            assert_eq!(m.len(), 1, "λ = {lambda}: {modes:#?}");
            m[0].name
        };
        assert_eq!(name_of(-0.02), ModeName::Phugoid);
        assert_eq!(name_of(-0.1), ModeName::DutchRoll);
        assert_eq!(name_of(-0.35), ModeName::HeaveSubsidence);
        assert_eq!(name_of(-1.5), ModeName::PitchSubsidence);
        assert_eq!(name_of(-0.12), ModeName::PitchSubsidence);
        assert_eq!(name_of(-6.0), ModeName::RollSubsidence);
        assert_eq!(name_of(-0.03), ModeName::Spiral);
        assert_eq!(name_of(-0.8), ModeName::YawSubsidence);
        assert_eq!(name_of(0.0), ModeName::Heading);
    }

    #[test]
    fn zero_heading_eigenvalue_is_heading_and_neutral() {
        let modes = modes(&known_model()).unwrap();
        let h = find(&modes, ModeName::Heading);
        assert!(h.natural_frequency_rad_s < 1e-12);
        assert_eq!(h.damping_ratio, 0.0);
        assert!(h.time_to_half_s.is_none() && h.time_to_double_s.is_none());
        assert!(h.period_s.is_none());
        assert_eq!(h.participation[PSI], 1.0);
    }

    #[test]
    fn eigenvectors_satisfy_the_eigen_equation() {
        // A deterministic, dense, nonsymmetric 9×9 with complex and real eigenvalues.
        let a = DMatrix::from_fn(9, 9, |i, j| {
            let x = ((i * 7 + j * 13 + 3) % 17) as f64 / 17.0 - 0.5;
            if i == j { x - 1.0 } else { x }
        });
        let pairs = eigen_pairs(&a).unwrap();
        assert_eq!(pairs.len(), 9);
        assert!(pairs.iter().any(|p| p.eigenvalue.im.abs() > 1e-3));
        let ac = a.map(|x| Complex::new(x, 0.0));
        for p in &pairs {
            let residual = (&ac * &p.eigenvector - &p.eigenvector * p.eigenvalue).norm();
            assert!(
                residual < 1e-10,
                "λ = {}: ‖Av − λv‖ = {residual}",
                p.eigenvalue
            );
            assert!((p.eigenvector.norm() - 1.0).abs() < 1e-12);
        }
        // One mode per pair and per real root: the count matches the eigenvalues with Im ≥ 0.
        let modes = modes(&a).unwrap();
        let expected = pairs.iter().filter(|p| p.eigenvalue.im >= -1e-9).count();
        assert_eq!(modes.len(), expected);
        assert!(modes.iter().all(|m| m.eigenvalue_im >= 0.0));
    }

    #[test]
    fn full_order_extra_states_are_rotor_inflow() {
        let mut a = DMatrix::zeros(12, 12);
        a.view_mut((0, 0), (9, 9)).copy_from(&known_model());
        // Three fast extra states, coupled among themselves and driven by q, p and w (one way,
        // so that the eigenvalues are those of the blocks).
        a[(9, 9)] = -20.0;
        a[(10, 10)] = -35.0;
        a[(11, 11)] = -50.0;
        a[(10, 9)] = 5.0;
        a[(11, 10)] = -3.0;
        a[(9, Q)] = 2.0;
        a[(10, P)] = -1.5;
        a[(11, W)] = 0.05;
        let modes = modes(&a).unwrap();
        let inflow: Vec<&Mode> = modes
            .iter()
            .filter(|m| m.name == ModeName::RotorInflow)
            .collect();
        assert_eq!(inflow.len(), 3, "{modes:#?}");
        for lambda in [-20.0, -35.0, -50.0] {
            assert!(
                inflow
                    .iter()
                    .any(|m| (m.eigenvalue_re - lambda).abs() < 1e-9)
            );
        }
        // The rigid-body modes keep their names.
        for name in [
            ModeName::Phugoid,
            ModeName::ShortPeriod,
            ModeName::DutchRoll,
            ModeName::RollSubsidence,
            ModeName::Spiral,
            ModeName::Heading,
        ] {
            find(&modes, name);
        }
    }

    #[test]
    fn bad_matrices_are_errors() {
        assert_eq!(
            modes(&DMatrix::zeros(9, 8)),
            Err(ModesError::NotSquare { rows: 9, cols: 8 })
        );
        assert_eq!(
            modes(&DMatrix::zeros(4, 4)),
            Err(ModesError::TooSmall { n: 4 })
        );
        let mut a = known_model();
        a[(2, 5)] = f64::NAN;
        assert_eq!(modes(&a), Err(ModesError::NonFinite { row: 2, col: 5 }));
    }

    #[test]
    fn mode_names_serialise_as_snake_case() {
        let json = serde_json::to_string(&ModeName::ShortPeriod).unwrap();
        assert_eq!(json, "\"short_period\"");
        let json = serde_json::to_string(&ModeName::RotorInflow).unwrap();
        assert_eq!(json, "\"rotor_inflow\"");
    }
}
