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

/// Hover on the nonlinear plant (RK4 at 2 ms, SCAS at 10 ms): engaged at the trim, then upset
/// by 1 m/s of sideslip, 0.5 m/s of forward speed and 2° of roll.
#[test]
fn scas_recovers_and_holds_a_hover_on_the_nonlinear_plant() {
    let aircraft = Aircraft::default_aircraft();
    let plant = NonlinearPlant::new(aircraft.clone());
    let t = trim::trim(&plant, &TrimCondition::level(0.0), None).expect("hover trims");
    let env = t.environment;
    let mut x = t.state.clone();
    let mut scas = Scas::new(&aircraft, GainSchedule::builtin("x3").unwrap()).unwrap();
    let s0 = vehicle_state(&plant, &x, &env, 0.0);
    scas.reset(&s0);
    let reference = Reference::hover(s0.euler_rad().2);
    let (phi0, theta0, psi0) = s0.euler_rad();
    let mut rb = plant.rigid_body(&x);
    rb.vel_body += nalgebra::Vector3::new(0.5, 1.0, 0.0);
    rb.ned_from_body = sim::rigid_body::ned_from_body_euler(phi0 + 2f64.to_radians(), theta0, psi0);
    plant.set_rigid_body(&mut x, &rb);
    let mut rk = Rk4::new(plant.state_len());
    let (dt, control_every) = (0.002, 5);
    let mut command = s0.controls;
    let (mut peak_speed, mut peak_angle) = (0.0_f64, 0.0_f64);
    let deviation = |s: &VehicleState| {
        let (phi, theta, psi) = s.euler_rad();
        let angle = [phi - phi0, theta - theta0, psi - psi0]
            .iter()
            .fold(0.0_f64, |m, e| m.max(e.abs().to_degrees()));
        (s.vel_ned_m_s.norm(), angle)
    };
    for k in 0..2500 {
        let time = k as f64 * dt;
        if k % control_every == 0 {
            let s = vehicle_state(&plant, &x, &env, time);
            command = scas.update(dt * control_every as f64, &reference, &s);
            assert!(command.is_finite());
            let (speed, angle) = deviation(&s);
            peak_speed = peak_speed.max(speed);
            peak_angle = peak_angle.max(angle);
        }
        rk.step(&plant, &mut x, &command, &env, dt);
    }
    let (speed, angle) = deviation(&vehicle_state(&plant, &x, &env, 5.0));
    eprintln!(
        "nonlinear hover upset: peak {peak_speed:.3} m/s, {peak_angle:.3}°; after 5 s {speed:.3} \
         m/s, {angle:.3}°"
    );
    assert!(
        peak_speed < 1.5 && peak_angle < 5.0,
        "peak {peak_speed} m/s, {peak_angle}°"
    );
    assert!(speed < 0.5, "speed after 5 s: {speed} m/s");
    assert!(angle < 1.0, "attitude after 5 s: {angle}° from trim");
}

/// Flies the SCAS on the LPV plant from the hover trim with the actuators offset from the trim
/// controls by `offset_rad` (engaged there), for `seconds` with the reference `reference(t)`
/// (RK4 at 5 ms, SCAS at 10 ms); the final state and the peak forward speed.
fn fly_lpv(
    offset_rad: [f64; 6],
    seconds: f64,
    reference: impl Fn(f64) -> Reference,
) -> (VehicleState, f64) {
    use sim::lpv_plant::LpvPlant;
    let aircraft = Aircraft::default_aircraft();
    let plant = LpvPlant::new(lpv().clone(), aircraft.clone());
    let env = sim::plant::Environment::free_air();
    let omega = aircraft.drivetrain.reference_rad_s(0.0);
    let hover = lpv().interpolate(0.0, omega, EdgePolicy::Clamp).unwrap();
    let mut z = [0.0; 9];
    z.copy_from_slice(hover.x0.as_slice());
    let mut u = [0.0; 6];
    for (i, v) in u.iter_mut().enumerate() {
        *v = hover.u0[i] + offset_rad[i];
    }
    let rho = sim::plant::Schedule {
        airspeed_m_s: 0.0,
        rotor_speed_rad_s: omega,
    };
    let mut x = plant.state_from_point(&z, &sim::controls::Controls::from_array(u), &rho);
    let mut scas = Scas::new(&aircraft, GainSchedule::builtin("x3").unwrap()).unwrap();
    let s0 = vehicle_state(&plant, &x, &env, 0.0);
    scas.reset(&s0);
    let mut rk = Rk4::new(plant.state_len());
    let (dt, control_every) = (0.005, 2);
    let mut command = s0.controls;
    let mut peak_speed = 0.0_f64;
    let steps = (seconds / dt) as usize;
    for k in 0..steps {
        let time = k as f64 * dt;
        if k % control_every == 0 {
            let s = vehicle_state(&plant, &x, &env, time);
            command = scas.update(dt * control_every as f64, &reference(time), &s);
            peak_speed = peak_speed.max(s.heading_frame_velocity_m_s().x);
        }
        rk.step(&plant, &mut x, &command, &env, dt);
    }
    (
        vehicle_state(&plant, &x, &env, steps as f64 * dt),
        peak_speed,
    )
}

/// Engaged with the cyclic, yaw and collective away from trim: the offsets wash out and the
/// pitch attitude returns to its schedule (an offset kept in the commands would hold it off).
#[test]
fn scas_engaged_off_trim_returns_to_the_schedule_on_the_lpv_plant() {
    let aircraft = Aircraft::default_aircraft();
    let deg = f64::to_radians;
    let offset = [deg(1.0), deg(-1.5), deg(2.0), deg(0.5), deg(1.0), 0.0];
    let (s, _) = fly_lpv(offset, 30.0, |_| Reference::hover(0.0));
    let v = s.heading_frame_velocity_m_s();
    let (phi, theta, psi) = s.euler_rad();
    let theta_trim = aircraft.trim.pitch_rad.as_ref().unwrap().at(0.0);
    eprintln!(
        "lpv off-trim engage after 30 s: {:.4} m/s, θ−θtrim {:.4}°, φ {:.4}°, ψ {:.4}°",
        v.norm(),
        (theta - theta_trim).to_degrees(),
        phi.to_degrees(),
        psi.to_degrees()
    );
    assert!(v.norm() < 0.1, "still moving at {} m/s", v.norm());
    assert!(
        (theta - theta_trim).abs().to_degrees() < 0.1,
        "θ {theta} vs trim {theta_trim}"
    );
    assert!(psi.abs().to_degrees() < 0.5, "ψ {psi}");
}

#[test]
fn scas_accelerates_from_hover_to_20_m_s_on_the_lpv_plant() {
    let aircraft = Aircraft::default_aircraft();
    let (target, accel) = (20.0, 1.0);
    let (s, peak_speed) = fly_lpv([0.0; 6], 45.0, |time| {
        let ramping = time * accel < target;
        Reference {
            forward_speed_m_s: (time * accel).min(target),
            forward_accel_m_s2: if ramping { accel } else { 0.0 },
            ..Reference::hover(0.0)
        }
    });
    let v = s.heading_frame_velocity_m_s();
    let (phi, theta, psi) = s.euler_rad();
    let theta_trim = aircraft.trim.pitch_rad.as_ref().unwrap().at(target);
    assert!((v.x - target).abs() < 0.5, "forward speed {} m/s", v.x);
    assert!(
        v.y.abs() < 0.5 && v.z.abs() < 0.3,
        "lateral {} m/s, climb {} m/s",
        v.y,
        v.z
    );
    assert!(peak_speed < target + 2.0, "overshoot to {peak_speed} m/s");
    assert!(
        psi.abs().to_degrees() < 1.0 && phi.abs().to_degrees() < 3.0,
        "φ {phi}, ψ {psi}"
    );
    assert!(
        (theta - theta_trim).abs().to_degrees() < 1.0,
        "pitch {}° vs trim {}°",
        theta.to_degrees(),
        theta_trim.to_degrees()
    );
    eprintln!(
        "lpv acceleration: forward {:.3} m/s, lateral {:.3}, climb {:.3}, peak {:.3}, φ {:.3}°, \
         θ−θtrim {:.3}°, ψ {:.3}°",
        v.x,
        v.y,
        v.z,
        peak_speed,
        phi.to_degrees(),
        (theta - theta_trim).to_degrees(),
        psi.to_degrees()
    );
}
