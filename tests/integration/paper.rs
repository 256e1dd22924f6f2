//! The paper's findings on the default aircraft (sections 4.2 and Figs. 3–4 of Nie et al.,
//! ICMCE 2024), each as a test that fails if the model stops showing it.

use sim::aircraft::Aircraft;
use sim::linearize::LinearizeOptions;
use sim::modes::{self, Mode, ModeName};
use sim::nonlinear::NonlinearPlant;
use sim::point_model::{self, PointModel};
use sim::trim::{self, TrimCondition};
use std::sync::OnceLock;

const SPEEDS: [f64; 5] = [0.0, 10.0, 30.0, 50.0, 68.0];

fn plant() -> &'static NonlinearPlant {
    static P: OnceLock<NonlinearPlant> = OnceLock::new();
    P.get_or_init(|| NonlinearPlant::new(Aircraft::default_aircraft()))
}

/// Point models at [`SPEEDS`] on the rotor-speed schedule, made once for all tests.
fn models() -> &'static Vec<PointModel> {
    static M: OnceLock<Vec<PointModel>> = OnceLock::new();
    M.get_or_init(|| {
        let conditions: Vec<TrimCondition> =
            SPEEDS.iter().map(|&v| TrimCondition::level(v)).collect();
        point_model::point_models(
            plant(),
            &conditions,
            &LinearizeOptions::default(),
            2,
            &|| {},
        )
        .into_iter()
        .map(|r| r.expect("every speed trims and linearises"))
        .collect()
    })
}

fn at(v: f64) -> &'static PointModel {
    models()
        .iter()
        .find(|m| m.trim.condition.airspeed_m_s == v)
        .expect("speed in SPEEDS")
}

/// The decoupled longitudinal and lateral modes (the paper's Fig. 4) named `name` at `v`.
fn decoupled(v: f64, name: ModeName) -> Vec<Mode> {
    modes::decoupled_modes(&at(v).model.a)
        .unwrap()
        .into_iter()
        .filter(|m| m.name == name)
        .collect()
}

#[test]
fn collective_and_differential_pitch_fall_at_high_speed() {
    // Fig. 3: the wing offloads the rotor and the fins the anti-torque.
    let (hover, fast) = (&at(0.0).trim, &at(68.0).trim);
    assert!(
        fast.controls.theta0_rad < hover.controls.theta0_rad - 2f64.to_radians(),
        "θ0 {} → {}",
        hover.controls.theta0_rad.to_degrees(),
        fast.controls.theta0_rad.to_degrees()
    );
    assert!(
        fast.controls.pd_rad < hover.controls.pd_rad - 3f64.to_radians(),
        "Pd {} → {}",
        hover.controls.pd_rad.to_degrees(),
        fast.controls.pd_rad.to_degrees()
    );
    assert!(
        fast.pitch_rad < at(30.0).trim.pitch_rad,
        "θ falls at high speed"
    );
    let shares = at(68.0).trim.mean_report(plant()).lift_shares();
    assert!(
        shares.surfaces > 0.2,
        "the wing carries a fifth of the weight or more at 68 m/s: {}",
        shares.surfaces
    );
}

#[test]
fn phugoid_is_unstable_at_low_speed_and_stable_at_high_speed() {
    let hover = decoupled(0.0, ModeName::Phugoid);
    assert!(
        hover
            .iter()
            .any(|m| m.eigenvalue_re > 0.0 && m.eigenvalue_im > 0.0),
        "{hover:?}"
    );
    for v in [50.0, 68.0] {
        assert!(
            decoupled(v, ModeName::Phugoid)
                .iter()
                .all(|m| m.eigenvalue_re < 0.0),
            "{v} m/s"
        );
    }
}

#[test]
fn dutch_roll_is_unstable_in_hover_and_stable_at_speed() {
    let hover = decoupled(0.0, ModeName::DutchRoll);
    assert!(
        hover
            .iter()
            .any(|m| m.eigenvalue_re > 0.0 && m.eigenvalue_im > 0.0),
        "{hover:?}"
    );
    for v in [30.0, 50.0, 68.0] {
        let dr = decoupled(v, ModeName::DutchRoll);
        assert!(
            !dr.is_empty() && dr.iter().all(|m| m.eigenvalue_re < 0.0),
            "{v} m/s: {dr:?}"
        );
    }
    // "the damping of dutch roll mode decreases at high speed"
    let zeta = |v| decoupled(v, ModeName::DutchRoll)[0].damping_ratio;
    assert!(
        zeta(68.0) < zeta(50.0),
        "ζ {} at 50 m/s, {} at 68 m/s",
        zeta(50.0),
        zeta(68.0)
    );
}

#[test]
fn pitch_and_heave_subsidence_merge_into_a_short_period() {
    assert_eq!(decoupled(0.0, ModeName::PitchSubsidence).len(), 1);
    assert_eq!(decoupled(0.0, ModeName::HeaveSubsidence).len(), 1);
    for v in [50.0, 68.0] {
        let sp = decoupled(v, ModeName::ShortPeriod);
        assert!(
            sp.len() == 1 && sp[0].eigenvalue_im > 0.0 && sp[0].eigenvalue_re < 0.0,
            "{v} m/s: {sp:?}"
        );
        assert!(
            decoupled(v, ModeName::PitchSubsidence).is_empty()
                && decoupled(v, ModeName::HeaveSubsidence).is_empty(),
            "{v} m/s"
        );
    }
}

#[test]
fn trims_converge_and_are_continuous_in_speed() {
    // Every 1.5 m/s from hover to 66 m/s (Fig. 3 spans 0–68 m/s).
    let conditions: Vec<TrimCondition> = (0..=44)
        .map(|i| TrimCondition::level(1.5 * i as f64))
        .collect();
    let trims: Vec<_> = trim::sweep_parallel(plant(), &conditions, 2, &|| {})
        .into_iter()
        .map(|t| t.expect("trims"))
        .collect();
    for t in &trims {
        assert!(
            t.residual.iter().all(|r| r.abs() < trim::TOLERANCE),
            "{}: {:?}",
            t.condition.airspeed_m_s,
            t.residual
        );
    }
    // Continuity is told by how a difference shrinks with the step, not by its size: across a
    // jump J every step's difference keeps J, while a continuous curve's difference over
    // 1.5 m/s is about half its difference over the 3 m/s that contain it. So over every
    // 1.5 m/s step, each control and the roll attitude must change by at most 0.75 times the
    // larger of its changes over the two 3 m/s steps containing it (0.5 for a straight line,
    // 1 at a jump), above a floor of 0.05° (near a turning point, where both vanish).
    //
    // Smoothness is not claimed: the second differences that quarter from 6 to 3 m/s steps in
    // most of the envelope do not between 24 and 30 m/s, where the left propeller's thrust
    // crosses zero (Pa's second difference at 27 m/s is 1.14° at 1.5 m/s steps against 1.81°
    // at 3 m/s, a ratio of 0.63 where a twice-differentiable curve gives 0.25 and a kink 0.5).
    let values: Vec<Vec<f64>> = trims
        .iter()
        .map(|t| {
            let mut v: Vec<f64> = t
                .controls
                .to_array()
                .iter()
                .map(|x| x.to_degrees())
                .collect();
            v.push(t.roll_rad.to_degrees());
            v
        })
        .collect();
    let names: Vec<&str> = sim::controls::Controls::NAMES
        .iter()
        .copied()
        .chain(["roll"])
        .collect();
    let n = values.len();
    for k in 0..names.len() {
        for j in 0..n - 1 {
            let step = values[j + 1][k] - values[j][k];
            let containing = [j.checked_sub(1), (j + 2 < n).then_some(j)]
                .into_iter()
                .flatten()
                .map(|i| (values[i + 2][k] - values[i][k]).abs())
                .fold(0.0, f64::max);
            assert!(
                step.abs() <= 0.75 * containing + 0.05,
                "{} jumps by {step}° between {} and {} m/s ({containing}° over 3 m/s)",
                names[k],
                1.5 * j as f64,
                1.5 * (j + 1) as f64
            );
        }
    }
}
