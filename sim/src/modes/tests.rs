//! The modes' unit tests: known block-diagonal and hover-like models, the assignment against
//! brute force, and sweeps with coalescences, crossings, jumps and missing points.

use super::*;
use crate::linearize::FULL_INFLOW;
use nalgebra::{Complex, DMatrix};
use std::collections::HashSet;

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

/// Asserts that no two modes of a list share a label.
fn assert_unique(modes: &[Mode]) {
    let labels: HashSet<ModeLabel> = modes.iter().map(Mode::label).collect();
    assert_eq!(labels.len(), modes.len(), "duplicated labels: {modes:#?}");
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

/// u̇ = −0.02u; v̇ = −0.1v; ẇ = −0.35w; q̇ = −1.5q, θ̇ = q − 0.12θ;
/// ṗ = −6p, φ̇ = p − 0.03φ; ṙ = −0.8r, ψ̇ = r: every root real.
fn hover_like_model() -> DMatrix<f64> {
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
    a
}

#[test]
fn real_roots_of_a_hover_like_model() {
    let a = hover_like_model();
    let modes = modes(&a).unwrap();
    assert_eq!(modes.len(), 9);
    assert_unique(&modes);
    let name_of = |lambda: f64| {
        let m: Vec<&Mode> = modes
            .iter()
            .filter(|m| (m.eigenvalue_re - lambda).abs() < 1e-10)
            .collect();
        assert_eq!(m.len(), 1, "λ = {lambda}: {modes:#?}");
        m[0].label().to_string()
    };
    assert_eq!(name_of(-0.02), "phugoid");
    assert_eq!(name_of(-0.1), "dutch_roll");
    assert_eq!(name_of(-0.35), "heave_subsidence");
    // Two pitch-dominated real roots (q, and θ alone): one family, two instances numbered
    // by frequency, since no other longitudinal family fits a real root better.
    assert_eq!(name_of(-0.12), "pitch_subsidence");
    assert_eq!(name_of(-1.5), "pitch_subsidence_2");
    assert_eq!(name_of(-6.0), "roll_subsidence");
    assert_eq!(name_of(-0.03), "spiral");
    assert_eq!(name_of(-0.8), "yaw_subsidence");
    assert_eq!(name_of(0.0), "heading");
    // The decoupled lists name them alike.
    let decoupled = decoupled_modes(&a).unwrap();
    assert_unique(&decoupled);
    let mut c: Vec<String> = modes.iter().map(|m| m.label().to_string()).collect();
    let mut d: Vec<String> = decoupled.iter().map(|m| m.label().to_string()).collect();
    c.sort();
    d.sort();
    assert_eq!(c, d);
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
    let (l0, l1s, l1c) = (
        FULL_INFLOW.start,
        FULL_INFLOW.start + 1,
        FULL_INFLOW.start + 2,
    );
    a[(l0, l0)] = -20.0;
    a[(l1s, l1s)] = -35.0;
    a[(l1c, l1c)] = -50.0;
    a[(l1s, l0)] = 5.0;
    a[(l1c, l1s)] = -3.0;
    a[(l0, Q)] = 2.0;
    a[(l1s, P)] = -1.5;
    a[(l1c, W)] = 0.05;
    let modes = modes(&a).unwrap();
    let inflow: Vec<&Mode> = modes
        .iter()
        .filter(|m| m.name == ModeName::RotorInflow)
        .collect();
    assert_eq!(inflow.len(), 3, "{modes:#?}");
    assert_unique(&modes);
    let mut instances: Vec<u8> = inflow.iter().map(|m| m.instance).collect();
    instances.sort_unstable();
    assert_eq!(instances, [1, 2, 3]);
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

/// A small deterministic generator (64-bit LCG), uniform in [0, 1).
fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

/// The cheapest injective row → column map by enumeration.
fn brute_force(cost: &[Vec<f64>]) -> f64 {
    fn go(cost: &[Vec<f64>], row: usize, used: &mut Vec<bool>) -> f64 {
        if row == cost.len() {
            return 0.0;
        }
        let mut best = f64::INFINITY;
        for j in 0..used.len() {
            if !used[j] {
                used[j] = true;
                best = best.min(cost[row][j] + go(cost, row + 1, used));
                used[j] = false;
            }
        }
        best
    }
    go(cost, 0, &mut vec![false; cost[0].len()])
}

#[test]
fn assignment_is_optimal_and_one_to_one() {
    let mut seed = 7;
    for (rows, cols) in [(1, 1), (3, 3), (4, 6), (5, 5), (5, 7), (6, 6)] {
        for _ in 0..20 {
            let cost: Vec<Vec<f64>> = (0..rows)
                .map(|_| (0..cols).map(|_| lcg(&mut seed) * 10.0 - 2.0).collect())
                .collect();
            let a = assignment(&cost);
            assert_eq!(a.len(), rows);
            let distinct: HashSet<usize> = a.iter().copied().collect();
            assert_eq!(distinct.len(), rows, "{a:?}");
            let total: f64 = a.iter().enumerate().map(|(i, &j)| cost[i][j]).sum();
            let best = brute_force(&cost);
            assert!((total - best).abs() < 1e-9, "{total} vs {best}");
        }
    }
    // A greedy choice (row 0 takes its cheapest column) is not optimal here.
    let cost = vec![vec![1.0, 2.0], vec![1.5, 10.0]];
    assert_eq!(assignment(&cost), [1, 0]);
    assert!(assignment(&[]).is_empty());
}

#[test]
fn modal_assurance_ignores_complex_scale() {
    let a = [Complex::new(1.0, 0.0), Complex::new(0.0, 2.0)];
    let b = a.map(|c| c * Complex::new(-0.3, 0.7));
    assert!((modal_assurance(&a, &b) - 1.0).abs() < 1e-12);
    let c = [Complex::new(0.0, 2.0), Complex::new(-1.0, 0.0)];
    // aᴴc = 1·2i·... : a = (1, 2i), c = (2i, −1): conj(1)·2i + conj(2i)·(−1) = 2i + 2i = 4i.
    assert!((modal_assurance(&a, &c) - 4.0 / 5.0).abs() < 1e-12);
    let d = [Complex::new(0.0, 0.0), Complex::new(0.0, 0.0)];
    assert_eq!(modal_assurance(&a, &d), 0.0);
}

/// [`known_model`] with the short-period block on (w, q) replaced by
/// ẇ = −0.5 w + 100√p q, q̇ = −(√p / 100) w − 2.5 q: eigenvalues
/// −1.5 ± √(1 − p), real for p < 1 (a heave-dominated and a pitch-dominated subsidence),
/// a pair for p > 1 (the scale 100 = 10 m/s ÷ 0.1 rad/s keeps both states comparable).
fn coalescing_model(p: f64) -> DMatrix<f64> {
    let mut a = known_model();
    a[(W, W)] = -0.5;
    a[(W, Q)] = 100.0 * p.sqrt();
    a[(Q, W)] = -p.sqrt() / 100.0;
    a[(Q, Q)] = -2.5;
    a
}

#[test]
fn coalescing_roots_are_one_event_and_the_pair_is_the_short_period() {
    let ps: Vec<f64> = (0..10).map(|k| 0.55 + 0.1 * k as f64).collect();
    let matrices: Vec<DMatrix<f64>> = ps.iter().map(|&p| coalescing_model(p)).collect();
    let refs: Vec<Option<&DMatrix<f64>>> = matrices.iter().map(Some).collect();
    let s = sweep(&refs);
    // The closed form: the roots meet at p = 1, between points 4 (0.95) and 5 (1.05).
    for analysis in [Analysis::Decoupled, Analysis::Coupled] {
        let events: Vec<&TrackEvent> = s.events.iter().filter(|e| e.analysis == analysis).collect();
        assert_eq!(events.len(), 1, "{analysis:?}: {events:#?}");
        let e = events[0];
        assert_eq!(e.kind, TrackEventKind::Coalescence);
        assert_eq!(e.index, 4);
        let mut before: Vec<String> = e.before.iter().map(|l| l.to_string()).collect();
        before.sort();
        assert_eq!(before, ["heave_subsidence", "pitch_subsidence"]);
        assert_eq!(e.after.len(), 1);
        assert_eq!(e.after[0].to_string(), "short_period");
    }
    for (k, (point, &p)) in s.points.iter().zip(&ps).enumerate() {
        let point = point.as_ref().unwrap();
        for list in [&point.coupled, &point.decoupled] {
            assert_unique(list);
            let named = |n: ModeName| list.iter().filter(|m| m.name == n).count();
            assert_eq!(named(ModeName::Phugoid), 1);
            if k <= 4 {
                let root = |n: ModeName| list.iter().find(|m| m.name == n).unwrap();
                let d = (1.0 - p).sqrt();
                assert!((root(ModeName::HeaveSubsidence).eigenvalue_re - (-1.5 + d)).abs() < 1e-9);
                assert!((root(ModeName::PitchSubsidence).eigenvalue_re - (-1.5 - d)).abs() < 1e-9);
                assert_eq!(named(ModeName::ShortPeriod), 0);
            } else {
                let sp = list
                    .iter()
                    .find(|m| m.name == ModeName::ShortPeriod)
                    .unwrap();
                assert!((sp.eigenvalue_re + 1.5).abs() < 1e-9);
                assert!((sp.eigenvalue_im - (p - 1.0).sqrt()).abs() < 1e-9);
                assert_eq!(
                    named(ModeName::HeaveSubsidence) + named(ModeName::PitchSubsidence),
                    0
                );
            }
        }
    }
    // Swept the other way, the same roots split once.
    let reversed: Vec<Option<&DMatrix<f64>>> = matrices.iter().rev().map(Some).collect();
    let r = sweep(&reversed);
    assert_eq!(r.events.len(), 2, "{:#?}", r.events);
    assert!(
        r.events
            .iter()
            .all(|e| e.kind == TrackEventKind::Split && e.index == 4)
    );
}

/// Lateral: a (v, r) pair of natural frequency 0.8 + 0.1t and a (p, φ) pair of
/// 1.85 − 0.1t, both ζ = 0.2, so that their eigenvalues cross at t = 5.25; longitudinal as
/// in [`known_model`].
fn crossing_model(t: f64) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(9, 9);
    put_pair(&mut a, U, THETA, 0.3, -0.1, 100.0);
    put_pair(&mut a, W, Q, 2.0, 0.5, 100.0);
    put_pair(&mut a, V, R, 0.8 + 0.1 * t, 0.2, 100.0);
    put_pair(&mut a, P, PHI, 1.85 - 0.1 * t, 0.2, 1.0);
    a
}

#[test]
fn crossing_modes_are_told_apart_by_their_shapes() {
    let matrices: Vec<DMatrix<f64>> = (0..=10).map(|t| crossing_model(t as f64)).collect();
    // Both pairs are lateral oscillations (Dutch-roll family): one list names them
    // dutch_roll and dutch_roll_2 by frequency, so alone it swaps them at the crossing.
    let sway_label = |list: &[Mode]| {
        let m: Vec<&Mode> = list
            .iter()
            .filter(|m| m.participation[V] > 0.5 && m.is_oscillatory())
            .collect();
        assert_eq!(m.len(), 1, "{list:#?}");
        m[0].label()
    };
    let single_first = sway_label(&decoupled_modes(&matrices[0]).unwrap());
    let single_last = sway_label(&decoupled_modes(&matrices[10]).unwrap());
    assert_ne!(single_first, single_last);
    // By eigenvalue proximity alone the crossing step would swap them too: the roots at
    // t = 5 are nearer to the other pair's at t = 6.
    let wn = |t: f64| (0.8 + 0.1 * t, 1.85 - 0.1 * t);
    let ((a5, b5), (a6, b6)) = (wn(5.0), wn(6.0));
    assert!((a5 - b6).abs() + (b5 - a6).abs() < (a5 - a6).abs() + (b5 - b6).abs());
    // Tracked, the sway pair keeps one label and the roll pair the other.
    let refs: Vec<Option<&DMatrix<f64>>> = matrices.iter().map(Some).collect();
    let s = sweep(&refs);
    assert!(s.events.is_empty(), "{:#?}", s.events);
    let first = s.points[0].as_ref().unwrap();
    let (sway_d, sway_c) = (sway_label(&first.decoupled), sway_label(&first.coupled));
    for (t, point) in s.points.iter().enumerate() {
        let point = point.as_ref().unwrap();
        assert_unique(&point.decoupled);
        assert_unique(&point.coupled);
        assert_eq!(sway_label(&point.decoupled), sway_d, "t = {t}");
        assert_eq!(sway_label(&point.coupled), sway_c, "t = {t}");
        let sway = point
            .decoupled
            .iter()
            .find(|m| m.label() == sway_d)
            .unwrap();
        assert!((sway.natural_frequency_rad_s - wn(t as f64).0).abs() < 1e-9);
    }
}

/// A real root that moves by more than its own size between two points (heave subsidence
/// −0.5 → +0.1 1/s, a relative move of 1.2) is a regrouping, not a continuation; the
/// smaller steps before and after it continue.
#[test]
fn a_root_that_jumps_is_a_regrouping() {
    let heave = [-0.45, -0.5, 0.1, 0.12];
    let matrices: Vec<DMatrix<f64>> = heave
        .iter()
        .map(|&z| {
            let mut a = known_model();
            a[(W, Q)] = 0.0;
            a[(Q, W)] = 0.0;
            a[(W, W)] = z;
            a[(Q, Q)] = -2.0;
            a
        })
        .collect();
    let refs: Vec<Option<&DMatrix<f64>>> = matrices.iter().map(Some).collect();
    let s = sweep(&refs);
    assert!(relative_distance(heave[1].into(), heave[2].into()) > MAX_CONTINUATION_MOVE);
    for analysis in [Analysis::Decoupled, Analysis::Coupled] {
        let events: Vec<&TrackEvent> = s.events.iter().filter(|e| e.analysis == analysis).collect();
        assert_eq!(events.len(), 1, "{analysis:?}: {events:#?}");
        assert_eq!(events[0].kind, TrackEventKind::Regrouping);
        assert_eq!(events[0].index, 1);
    }
}

#[test]
fn a_missing_point_is_an_error_and_the_rest_is_named() {
    let matrices: Vec<DMatrix<f64>> = (0..=4).map(|t| crossing_model(t as f64)).collect();
    let refs: Vec<Option<&DMatrix<f64>>> = matrices
        .iter()
        .enumerate()
        .map(|(k, a)| (k != 2).then_some(a))
        .collect();
    let s = sweep(&refs);
    assert_eq!(s.points[2].as_ref().err(), Some(&ModesError::Missing));
    for k in [0, 1, 3, 4] {
        let point = s.points[k].as_ref().unwrap();
        assert_unique(&point.coupled);
        assert_unique(&point.decoupled);
        assert_eq!(point.coupled.len(), modes(&matrices[k]).unwrap().len());
    }
}

#[test]
fn a_coupled_pair_over_real_decoupled_roots_is_not_a_subsidence() {
    // The hover-like model ([`hover_like_model`]), with heave and yaw
    // coupled (ẇ += 30 r, ṙ += −0.01 w): the w–r block [[−0.35, 30], [−0.01, −0.8]] has
    // the pair −0.575 ± i√(0.3 − 0.225²), while the decoupled subsystems keep the heave
    // (−0.35) and yaw (−0.8) subsidences.
    let mut a = hover_like_model();
    a[(W, R)] = 30.0;
    a[(R, W)] = -0.01;
    let decoupled = decoupled_modes(&a).unwrap();
    assert_unique(&decoupled);
    assert!((find(&decoupled, ModeName::HeaveSubsidence).eigenvalue_re + 0.35).abs() < 1e-10);
    assert!((find(&decoupled, ModeName::YawSubsidence).eigenvalue_re + 0.8).abs() < 1e-10);
    let coupled = modes(&a).unwrap();
    assert_unique(&coupled);
    let im = (0.3f64 - 0.225 * 0.225).sqrt();
    let pair: Vec<&Mode> = coupled
        .iter()
        .filter(|m| (m.eigenvalue_re + 0.575).abs() < 1e-9 && (m.eigenvalue_im - im).abs() < 1e-9)
        .collect();
    assert_eq!(pair.len(), 1, "{coupled:#?}");
    for m in &coupled {
        assert!(m.name.allows(m.is_oscillatory()), "{m:#?}");
    }
    assert!(
        coupled
            .iter()
            .all(|m| m.name != ModeName::HeaveSubsidence && m.name != ModeName::YawSubsidence)
    );
}
