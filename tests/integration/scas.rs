//! The SCAS on the default aircraft: the committed gains are what the design produces, the
//! frozen-point closed loop meets the thresholds at hover, 30 and 68 m/s on the LPV
//! model, and, flown by the production runner ([`Flight`]), the SCAS holds a hover on the
//! nonlinear plant and engages off trim and accelerates on the LPV plant.

use autopilot::closed_loop::{self, FrozenPoint, Thresholds};
use autopilot::design;
use autopilot::gains::GainSchedule;
use autopilot::goal::Goal;
use autopilot::guidance::GuidanceLimits;
use autopilot::state::VehicleState;
use compound_sitl::flight::{Flight, FlightSetup, Start};
use mission::flight::FlightSystem;
use nalgebra::Vector3;
use sim::aircraft::{Aircraft, BUILTIN};
use sim::controls::Controls;
use sim::grid::Grid;
use sim::lpv::{EdgePolicy, Interpolated, LpvModel, Provenance};
use sim::nonlinear::NonlinearPlant;
use sim::rigid_body::ned_from_body_euler;
use sim::wind::WindConfig;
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

/// The LPV model's point at (V, Ω) as the closed-loop analysis takes it.
fn frozen(i: &Interpolated, rotor_speed_rad_s: f64) -> FrozenPoint<'_> {
    FrozenPoint {
        a: &i.a,
        b: &i.b,
        x0: &i.x0,
        rotor_speed_rad_s,
    }
}

/// Every node's trim state has its node's speed as its scheduling speed, so the tables and
/// the gains designed on them are read where they were made.
#[test]
fn every_node_trim_schedules_at_its_node_speed() {
    for n in &lpv().nodes {
        let v = sim::schedule::of_point_trim(n.x0.as_slice());
        assert!(
            (v - n.airspeed_m_s).abs() < 1e-12,
            "node at {} m/s: {v}",
            n.airspeed_m_s
        );
    }
}

#[test]
fn committed_gains_are_the_design_output() {
    let aircraft = Aircraft::default_aircraft();
    let (designed, refused) = design::design(lpv(), &aircraft, &design::default_weights()).unwrap();
    let committed = GainSchedule::builtin("x3").unwrap();
    // Every actuator gets a re-allocated schedule, but without the lateral cyclic, the
    // longitudinal cyclic or the collective some speed keeps a pole on the axis (no other
    // control gives roll at 29 m/s, pitch or height in backward flight at -2.5 m/s), so those
    // fly only from the next checked speed above it: 30, 28 and 0 m/s (nodes and midpoints
    // are checked).
    assert!(refused.is_empty(), "{refused:?}");
    let floors: Vec<(&str, Option<f64>)> = committed
        .reallocations()
        .iter()
        .map(|r| (r.lost.as_str(), r.min_airspeed_m_s))
        .collect();
    assert_eq!(
        floors,
        [
            ("a1", Some(30.0)),
            ("b1", Some(28.0)),
            ("pd", None),
            ("theta0", Some(0.0)),
            ("pa", None),
            ("delta_r", None)
        ]
    );
    // Only the schedule without the lateral cyclic has weights of its own.
    for r in committed.reallocations() {
        let lost = Controls::NAMES.iter().position(|n| *n == r.lost).unwrap();
        let own = design::reallocation_weights(committed.weights(), lost);
        assert_eq!(r.weights.is_some(), lost == Controls::A1, "{}", r.lost);
        assert_eq!(r.weights.unwrap_or(*committed.weights()), own);
    }
    assert_eq!(
        designed.reallocations().len(),
        committed.reallocations().len()
    );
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
        assert_eq!(d.held_range_rad.len(), c.held_range_rad.len());
        for (a, b) in d
            .held_range_rad
            .iter()
            .flatten()
            .zip(c.held_range_rad.iter().flatten())
        {
            assert!(close(*a, *b), "held range at {v} m/s: {a} vs {b}");
        }
    }
    for (rd, rc) in designed
        .reallocations()
        .iter()
        .zip(committed.reallocations())
    {
        assert_eq!(rd.lost, rc.lost);
        assert_eq!(rd.min_airspeed_m_s, rc.min_airspeed_m_s);
        assert_eq!(rd.weights, rc.weights);
        for (d, c) in rd.node.iter().zip(&rc.node) {
            let gains = |n: &autopilot::gains::NodeLaw| -> Vec<f64> {
                n.feedback_gain
                    .iter()
                    .chain(&n.integral_gain)
                    .flatten()
                    .copied()
                    .collect()
            };
            for (a, b) in gains(d).iter().zip(gains(c)) {
                assert!(
                    close(*a, b),
                    "{} gain at {} m/s: {a} vs {b}",
                    rd.lost,
                    d.airspeed_m_s
                );
            }
        }
    }
}

/// Each shipped re-allocated schedule, on the LPV model at hover, 30 and 68 m/s with its
/// actuator lost (from its lowest airspeed up, and at that speed): stable and within the
/// check's damping and margins, and no loop moves the lost actuator (its design-model input
/// column is zero).
#[test]
fn reallocated_schedules_meet_the_thresholds_without_their_actuator() {
    let aircraft = Aircraft::default_aircraft();
    let gains = GainSchedule::builtin("x3").unwrap();
    for r in gains.reallocations() {
        let lost = Controls::NAMES.iter().position(|n| *n == r.lost).unwrap();
        let floor = r.min_airspeed_m_s.unwrap_or(0.0);
        let speeds = [0.0, 30.0, 68.0, floor];
        for v in speeds.into_iter().filter(|&v| v >= floor) {
            let omega = aircraft.drivetrain.reference_rad_s(v);
            let i = lpv().interpolate(v, omega, EdgePolicy::Clamp).unwrap();
            let cl = closed_loop::analyse_point(frozen(&i, omega), &aircraft, &gains, Some(lost))
                .expect("eigenvalues");
            let failures = cl.failures(&Thresholds::default());
            assert!(
                failures.is_empty(),
                "without {} at {v} m/s: {failures:?}",
                r.lost
            );
            let model = design::DesignModel::new(&i.a, &i.b, &i.x0, &aircraft, Some(lost));
            assert!(
                model
                    .b
                    .row(sim::lpv::STATES + lost)
                    .iter()
                    .all(|b| *b == 0.0)
            );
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
        let cl = closed_loop::analyse_point(frozen(&i, omega), &aircraft, &gains, None)
            .expect("eigenvalues");
        let failures = cl.failures(&Thresholds::default());
        assert!(failures.is_empty(), "{v} m/s: {failures:?}");
        assert!(cl.spectral_abscissa < 0.0);
        assert!(cl.min_damping >= 0.35);
        assert!(cl.worst_gain_margin().0 >= 6.0 && cl.worst_phase_margin().0 >= 45.0);
    }
}

/// Height of the hover starts above the ground (m): out of ground effect.
const HOVER_HEIGHT_M: f64 = 100.0;

/// The production flight runner on the default aircraft with the built-in gains, started in the
/// hover trim `HOVER_HEIGHT_M` above the ground, heading north, in still air, with the SCAS
/// engaged; the LPV plant flies when `lpv` is given, else the nonlinear one.
fn hover_flight(lpv: Option<LpvModel>, guidance: GuidanceLimits) -> Flight {
    Flight::new(FlightSetup {
        aircraft: Aircraft::default_aircraft(),
        lpv,
        nonlinear_steps: sim::nonlinear::Steps::OWN,
        gains: GainSchedule::builtin("x3").unwrap(),
        guidance,
        wind: WindConfig::default(),
        seed: 0,
        start: Start::Trimmed {
            airspeed_m_s: 0.0,
            height_m: HOVER_HEIGHT_M,
            heading_rad: 0.0,
        },
    })
    .expect("the hover start trims")
}

/// Guidance's goal of a hover: no velocity, the heading `heading_rad`.
fn hover_goal(heading_rad: f64) -> Goal {
    Goal::Velocity {
        velocity_ned_m_s: Vector3::zeros(),
        heading_rad: Some(heading_rad),
    }
}

/// One control period of `flight`, which must not fault nor command anything non-finite.
fn step(flight: &mut Flight) {
    flight.step();
    if let Some(fault) = flight.fault() {
        panic!("flight fault: {fault}");
    }
    assert!(flight.commands().is_finite(), "{:?}", flight.commands());
}

/// Hover on the nonlinear plant, flown by the production runner (the plant's own step, guidance
/// and the SCAS every 10 ms on the measured state, the ground below): engaged at the trim,
/// holding it, then upset by 1 m/s of sideslip, 0.5 m/s of forward speed and 2° of roll.
#[test]
fn scas_recovers_and_holds_a_hover_on_the_nonlinear_plant() {
    let mut flight = hover_flight(None, GuidanceLimits::default());
    let (phi0, theta0, psi0) = flight.state().euler_rad();
    flight.set_goal(hover_goal(psi0));
    flight.upset(|rb, _| {
        rb.vel_body += Vector3::new(0.5, 1.0, 0.0);
        rb.ned_from_body = ned_from_body_euler(phi0 + 2f64.to_radians(), theta0, psi0);
    });
    let (mut peak_speed, mut peak_angle) = (0.0_f64, 0.0_f64);
    let deviation = |s: &VehicleState| {
        let (phi, theta, psi) = s.euler_rad();
        let angle = [phi - phi0, theta - theta0, psi - psi0]
            .iter()
            .fold(0.0_f64, |m, e| m.max(e.abs().to_degrees()));
        (s.vel_ned_m_s.norm(), angle)
    };
    let periods = (5.0 / flight.period_s()).round() as usize;
    for _ in 0..periods {
        let (speed, angle) = deviation(&flight.state());
        peak_speed = peak_speed.max(speed);
        peak_angle = peak_angle.max(angle);
        step(&mut flight);
    }
    let (speed, angle) = deviation(&flight.state());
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

/// Flies the LPV plant with the production runner from the hover trim, the actuators offset
/// from the trim controls by `offset_rad` (rad) and the SCAS engaged there, for `seconds` after
/// `goal` with the guidance `limits`; the final state and the peak forward ground speed (m/s).
fn fly_lpv(
    offset_rad: [f64; 6],
    seconds: f64,
    goal: Goal,
    limits: GuidanceLimits,
) -> (VehicleState, f64) {
    let mut flight = hover_flight(Some(lpv().clone()), limits);
    flight.set_goal(goal);
    flight.upset(|_, controls| {
        let trim = controls.to_array();
        *controls = Controls::from_array(std::array::from_fn(|i| trim[i] + offset_rad[i]));
    });
    flight.engage_scas();
    let mut peak_speed = 0.0_f64;
    let periods = (seconds / flight.period_s()).round() as usize;
    for _ in 0..periods {
        peak_speed = peak_speed.max(flight.state().heading_frame_velocity_m_s().x);
        step(&mut flight);
    }
    (flight.state(), peak_speed)
}

/// Engaged with the cyclic, yaw and collective away from trim: the offsets wash out and the
/// pitch attitude returns to its schedule (an offset kept in the commands would hold it off).
#[test]
fn scas_engaged_off_trim_returns_to_the_schedule_on_the_lpv_plant() {
    let aircraft = Aircraft::default_aircraft();
    let deg = f64::to_radians;
    let offset = [deg(1.0), deg(-1.5), deg(2.0), deg(0.5), deg(1.0), 0.0];
    let (s, _) = fly_lpv(offset, 30.0, hover_goal(0.0), GuidanceLimits::default());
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

/// From hover to 20 m/s north, guidance's velocity reference at up to 1 m/s², on the LPV plant:
/// the speed settles within 0.5 m/s of it, overshooting by less than 2 m/s, level, wings and
/// heading held, on the pitch schedule.
#[test]
fn scas_accelerates_from_hover_to_20_m_s_on_the_lpv_plant() {
    let aircraft = Aircraft::default_aircraft();
    let (target, accel) = (20.0, 1.0);
    let goal = Goal::Velocity {
        velocity_ned_m_s: Vector3::new(target, 0.0, 0.0),
        heading_rad: Some(0.0),
    };
    let limits = GuidanceLimits {
        accel_m_s2: accel,
        ..GuidanceLimits::default()
    };
    let (s, peak_speed) = fly_lpv([0.0; 6], 45.0, goal, limits);
    let v = s.heading_frame_velocity_m_s();
    let (phi, theta, psi) = s.euler_rad();
    let theta_trim = aircraft.trim.pitch_rad.as_ref().unwrap().at(target);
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
}
