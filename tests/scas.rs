//! The SCAS on the default aircraft: the committed gains are what the design produces, the
//! frozen-point closed loop meets the thresholds at hover, 30 and 68 m/s on the LPV
//! model, and the SCAS holds a hover on the nonlinear plant.

use autopilot::closed_loop::{self, Thresholds};
use autopilot::design;
use autopilot::gains::GainSchedule;
use autopilot::reference::Reference;
use autopilot::scas::Scas;
use autopilot::state::VehicleState;
use sim::aircraft::{Aircraft, BUILTIN};
use sim::grid::Grid;
use sim::integrator::Rk4;
use sim::lpv::{EdgePolicy, LpvModel, Provenance};
use sim::nonlinear::NonlinearPlant;
use sim::plant::Plant;
use sim::trim::{self, TrimCondition};
use std::sync::OnceLock;

/// The default LPV model (built once per test binary).
fn lpv() -> &'static LpvModel {
    static MODEL: OnceLock<LpvModel> = OnceLock::new();
    MODEL.get_or_init(|| {
        let plant = NonlinearPlant::new(Aircraft::default_aircraft());
        let grid = Grid::default_for(&plant.aircraft.drivetrain);
        LpvModel::build(
            &plant,
            &grid,
            Provenance::new(&plant.aircraft.name, BUILTIN[0].1, ""),
            sim::parallel::available_threads(),
            &|| {},
        )
        .expect("the default LPV model builds")
    })
}

#[test]
fn committed_gains_are_the_design_output() {
    let aircraft = Aircraft::default_aircraft();
    let designed = design::design(lpv(), &aircraft, &design::default_weights()).unwrap();
    let committed = GainSchedule::builtin("x3").unwrap();
    assert_eq!(designed.provenance(), committed.provenance());
    assert_eq!(designed.weights(), committed.weights());
    assert_eq!(designed.nodes().len(), committed.nodes().len());
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * (1.0 + a.abs().max(b.abs()));
    for (d, c) in designed.nodes().iter().zip(committed.nodes()) {
        let v = d.airspeed_m_s;
        for (rd, rc) in d.feedback_gain.iter().zip(&c.feedback_gain) {
            for (a, b) in rd.iter().zip(rc) {
                assert!(close(*a, *b), "feedback gain at {v} m/s: {a} vs {b}");
            }
        }
        for (rd, rc) in d.integral_gain.iter().zip(&c.integral_gain) {
            for (a, b) in rd.iter().zip(rc) {
                assert!(close(*a, *b), "integral gain at {v} m/s: {a} vs {b}");
            }
        }
        for (a, b) in d.trim_controls_rad.iter().zip(&c.trim_controls_rad) {
            assert!(close(*a, *b), "trim control at {v} m/s: {a} vs {b}");
        }
    }
}

#[test]
fn closed_loop_meets_the_thresholds_at_hover_30_and_68_m_s() {
    let aircraft = Aircraft::default_aircraft();
    let gains = GainSchedule::builtin("x3").unwrap();
    for v in [0.0, 30.0, 68.0] {
        let omega = aircraft.drivetrain.reference_rad_s(v);
        let i = lpv().interpolate(v, omega, EdgePolicy::Clamp).unwrap();
        let cl = closed_loop::analyse_point(&i.a, &i.b, &i.x0, &aircraft, &gains, v, omega)
            .expect("eigenvalues");
        let failures = cl.failures(&Thresholds::default());
        assert!(failures.is_empty(), "{v} m/s: {failures:?}");
        assert!(cl.spectral_abscissa < 0.0);
        assert!(cl.min_damping >= 0.35);
        assert!(cl.worst_gain_margin().0 >= 6.0 && cl.worst_phase_margin().0 >= 45.0);
    }
}

/// The vehicle state the SCAS sees of a plant state (perfect sensors, free air).
fn vehicle_state<P: Plant>(
    plant: &P,
    x: &[f64],
    env: &sim::plant::Environment,
    t: f64,
) -> VehicleState {
    let rb = plant.rigid_body(x);
    let vel_ned = rb.vel_ned();
    VehicleState {
        time_s: t,
        pos_ned_m: rb.pos_ned,
        vel_ned_m_s: vel_ned,
        air_vel_body_m_s: rb.vel_body - env.wind_body(&rb),
        ned_from_body: rb.ned_from_body,
        omega_body_rad_s: rb.omega_body,
        rotor_speed_rad_s: plant.schedule(x, env).rotor_speed_rad_s,
        power_fraction: 0.5,
        height_agl_m: env.ground_down_m - rb.pos_ned.z,
        on_ground: false,
        controls: plant.actuator_positions(x),
    }
}

#[test]
fn scas_holds_a_hover_on_the_nonlinear_plant() {
    let aircraft = Aircraft::default_aircraft();
    let plant = NonlinearPlant::new(aircraft.clone());
    let t = trim::trim(&plant, &TrimCondition::level(0.0), None).expect("hover trims");
    let env = t.environment;
    let mut x = t.state.clone();
    let mut scas = Scas::new(&aircraft, GainSchedule::builtin("x3").unwrap()).unwrap();
    let s0 = vehicle_state(&plant, &x, &env, 0.0);
    scas.reset(&s0);
    let reference = Reference::hover(s0.euler_rad().2);
    let mut rk = Rk4::new(plant.state_len());
    let (dt, control_every) = (0.002, 5);
    let mut command = s0.controls;
    let (mut worst_speed, mut worst_angle) = (0.0_f64, 0.0_f64);
    for k in 0..2500 {
        let time = k as f64 * dt;
        if k % control_every == 0 {
            let s = vehicle_state(&plant, &x, &env, time);
            command = scas.update(dt * control_every as f64, &reference, &s);
            assert!(command.is_finite());
            worst_speed = worst_speed.max(s.vel_ned_m_s.norm());
            let (phi, theta, psi) = s.euler_rad();
            let (phi0, theta0, psi0) = s0.euler_rad();
            for e in [phi - phi0, theta - theta0, psi - psi0] {
                worst_angle = worst_angle.max(e.abs().to_degrees());
            }
        }
        rk.step(&plant, &mut x, &command, &env, dt);
    }
    assert!(worst_speed < 0.5, "speed reached {worst_speed} m/s");
    assert!(worst_angle < 1.0, "attitude moved {worst_angle}° from trim");
}
