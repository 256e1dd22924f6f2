//! Whole-plant checks of the default aircraft: hover trim within momentum theory's bounds, cold
//! trims over the cruise speeds, and the aircraft at rest on its gear.

use sim::aircraft::Aircraft;
use sim::controls::Controls;
use sim::failures::{EngineFailure, Failures};
use sim::integrator::{Propagator, Rk4};
use sim::nonlinear::{NonlinearPlant, Report};
use sim::plant::{Environment, Plant};
use sim::rigid_body::RigidBodyState;
use sim::table::Table1;
use sim::trim::{self, TrimCondition};

fn x3() -> NonlinearPlant {
    NonlinearPlant::new(Aircraft::default_aircraft())
}

const HOVER: TrimCondition = TrimCondition {
    airspeed_m_s: 0.0,
    climb_rate_m_s: 0.0,
    sideslip_rad: 0.0,
    altitude_m: 0.0,
    rotor_speed_rad_s: None,
};

#[test]
fn x3_hover_trim_is_in_the_sanity_range() {
    let plant = x3();
    let t = trim::trim(&plant, &HOVER, None).expect("hover trims");
    assert!(
        t.residual.iter().all(|r| r.abs() < trim::TOLERANCE),
        "{:?}",
        t.residual
    );
    let r = t.report(&plant);
    let rotor = &r.rotors[0];
    // Momentum theory with blade-element profile power (Leishman, Principles of Helicopter
    // Aerodynamics, ch. 2–3): P = κ T^{3/2} / √(2ρA) + ρA(ΩR)³ σ c̄d / 8 (1 − (r_c/R)⁴). The
    // ideal rotor (κ = 1) with zero-lift profile drag is a lower limit no rotor beats; κ = 1.25,
    // the top of the measured range of hover induced-power factors (1.1–1.25), with the
    // section's drag at the mean lift coefficient C̄L = 6 CT/σ, an upper one. The thrust carries
    // the weight and the fuselage download (at most 10 % of it in hover).
    let a = &plant.aircraft;
    let weight = a.total_mass_kg() * 9.80665;
    assert!(
        (weight..1.1 * weight).contains(&rotor.thrust_n),
        "thrust {} against the weight {weight}",
        rotor.thrust_n
    );
    let blade = &a.rotors[0];
    let (rho, area) = (r.density_kg_m3, blade.disc_area_m2());
    let tip_speed = blade.gear_ratio * rotor.rotor_speed_rad_s * blade.radius_m;
    let ct_over_sigma = rotor.thrust_n / (rho * area * tip_speed.powi(2)) / blade.solidity();
    let lift_slope = blade.aerofoil.coefficients(0.01, 0.0).0 / 0.01;
    let cd_at = |cl: f64| blade.aerofoil.coefficients(cl / lift_slope, 0.0).1;
    let profile = |cd: f64| {
        rho * area * tip_speed.powi(3) * blade.solidity() * cd / 8.0
            * (1.0 - (blade.root_cutout_m / blade.radius_m).powi(4))
    };
    let ideal = rotor.thrust_n.powf(1.5) / (2.0 * rho * area).sqrt();
    let lower = ideal + profile(cd_at(0.0));
    let upper = 1.25 * ideal + profile(cd_at(6.0 * ct_over_sigma));
    assert!(
        (lower..upper).contains(&rotor.power_w),
        "rotor power {} W outside momentum theory's {lower}…{upper} W",
        rotor.power_w
    );
    // Shaft torque and power are one figure: Q Ω = P.
    let shaft_speed = blade.gear_ratio * rotor.rotor_speed_rad_s;
    assert!(
        (rotor.torque_n_m * shaft_speed - rotor.power_w).abs() < 0.01 * rotor.power_w,
        "torque {} at {shaft_speed} rad/s against power {}",
        rotor.torque_n_m,
        rotor.power_w
    );
    // Anti-torque: about ±5 kN per propeller, pitches inside −15…40°.
    for p in &r.propellers {
        assert!(
            (2.5e3..8e3).contains(&p.thrust_n.abs()),
            "{} thrust {}",
            p.name,
            p.thrust_n
        );
        assert!(
            (-15.0..=40.0).contains(&p.pitch_rad.to_degrees()),
            "{} pitch {}",
            p.name,
            p.pitch_rad.to_degrees()
        );
    }
    assert!(
        r.propellers[0].thrust_n * r.propellers[1].thrust_n < 0.0,
        "props push opposite ways"
    );
    // The paper's sign: Pd > 0 balances the torque in hover.
    assert!(
        t.controls.pd_rad > 0.0,
        "Pd {}",
        t.controls.pd_rad.to_degrees()
    );
    println!(
        "hover trim: θ0 {:.2}° A1 {:.2}° B1 {:.2}° Pd {:.2}° θ {:.2}° φ {:.2}°, power {:.0} kW, props {:.0}/{:.0} N",
        t.controls.theta0_rad.to_degrees(),
        t.controls.a1_rad.to_degrees(),
        t.controls.b1_rad.to_degrees(),
        t.controls.pd_rad.to_degrees(),
        t.pitch_rad.to_degrees(),
        t.roll_rad.to_degrees(),
        rotor.power_w / 1e3,
        r.propellers[0].thrust_n,
        r.propellers[1].thrust_n
    );
}

/// Every speed of the envelope trims from a cold start, not only at the end of a warm-started
/// chain: above 65 m/s Newton from Pa = 0 found the windmilling propellers' post-stall branch
/// and did not converge (with CLmax no longer rising with Mach, the propeller sections stall
/// earlier), so `trim --speed 68` and the doublets' trims failed.
#[test]
fn x3_trims_cold_at_every_cruise_speed() {
    let plant = x3();
    for v in [50.0, 60.0, 66.0, 68.0] {
        let t = trim::trim(&plant, &TrimCondition::level(v), None)
            .unwrap_or_else(|e| panic!("cold trim at {v} m/s: {e}"));
        let pa = t.controls.pa_rad.to_degrees();
        assert!((15.0..35.0).contains(&pa), "Pa {pa} deg at {v} m/s");
    }
}

/// A lost propeller at 30 m/s: stopped, its blades a drag, and its drive torque gone, so that
/// at the same state the rotor-speed derivative rises by exactly gear·Q_prop/J; the other
/// propeller and the rotor are untouched at that instant.
#[test]
fn a_lost_propeller_stops_drags_and_unloads_the_drive() {
    let plant = x3();
    let t = trim::trim(&plant, &TrimCondition::level(30.0), None).expect("30 m/s trims");
    let right = plant
        .aircraft
        .propellers
        .iter()
        .position(|p| p.name == "right")
        .unwrap();
    let lost = Environment {
        failures: Failures {
            lost_propellers: 1 << right,
            ..Failures::NONE
        },
        ..t.environment
    };
    let n = plant.state_len();
    let (mut dx_healthy, mut dx_lost) = (vec![0.0; n], vec![0.0; n]);
    let (mut healthy, mut failed) = (Report::default(), Report::default());
    plant.evaluate(
        &t.state,
        &t.controls,
        &t.environment,
        &mut dx_healthy,
        Some(&mut healthy),
    );
    plant.evaluate(
        &t.state,
        &t.controls,
        &lost,
        &mut dx_lost,
        Some(&mut failed),
    );
    let (before, after) = (&healthy.propellers[right], &failed.propellers[right]);
    assert!(
        before.thrust_n > 1000.0,
        "healthy thrust {}",
        before.thrust_n
    );
    assert_eq!(after.speed_rad_s, 0.0);
    assert!(
        after.thrust_n < 0.0 && after.thrust_n > -before.thrust_n,
        "stopped propeller's axial force {} N",
        after.thrust_n
    );
    let other = 1 - right;
    assert_eq!(
        failed.propellers[other].thrust_n,
        healthy.propellers[other].thrust_n
    );
    let omega_dot = plant.layout.drivetrain + 1;
    let expected = plant.aircraft.propellers[right].gear_ratio * before.torque_n_m
        / plant.aircraft.drivetrain.inertia_kg_m2();
    let got = dx_lost[omega_dot] - dx_healthy[omega_dot];
    assert!(
        (got - expected).abs() <= 1e-9 * expected.abs(),
        "rotor acceleration rose by {got}, expected {expected}"
    );
}

/// Total power loss in a 30 m/s trim: the engine torque starts to fall at once (its command is
/// zero) and the rotor decelerates; one engine out at the same trim changes nothing at once
/// (the trim needs less than half the power).
#[test]
fn engine_failures_reach_the_drivetrain() {
    let plant = x3();
    let t = trim::trim(&plant, &TrimCondition::level(30.0), None).expect("30 m/s trims");
    let with = |engine| {
        let env = Environment {
            failures: Failures {
                engine,
                ..Failures::NONE
            },
            ..t.environment
        };
        let mut dx = vec![0.0; plant.state_len()];
        plant.evaluate(&t.state, &t.controls, &env, &mut dx, None);
        let d = plant.layout.drivetrain;
        (dx[d + 1], dx[d + 2])
    };
    let (omega_dot, _) = with(EngineFailure::None);
    assert!(omega_dot.abs() < 1e-3, "trimmed: {omega_dot}");
    let q_e = plant.drivetrain_state(&t.state).engine_torque_n_m;
    let (omega_dot, torque_dot) = with(EngineFailure::Total);
    // The file's engine_lag_s is 0.1 s.
    let lag = -q_e / torque_dot;
    assert!(
        (lag - 0.1).abs() < 1e-9,
        "engine torque falls at QE/τe: τe {lag} s"
    );
    assert!(
        omega_dot.abs() < 1e-3,
        "the rotor feels it through the lag: {omega_dot}"
    );
    let (omega_dot, _) = with(EngineFailure::OneEngineOut);
    assert!(
        omega_dot.abs() < 1e-3,
        "one engine out at 30 m/s: {omega_dot}"
    );
}

#[test]
fn x3_rests_on_its_gear_and_lifts_off_vertically() {
    let plant = x3();
    let env = Environment::default();
    // Start 5 cm above the static ground contact with the rotor turning at flat pitch.
    let rb = RigidBodyState {
        pos_ned: nalgebra::Vector3::new(0.0, 0.0, -1.65),
        ..Default::default()
    };
    let flat = Controls {
        theta0_rad: 7.5f64.to_radians(),
        ..Default::default()
    };
    let mut x = plant.initial_state(&rb, &flat, &env);
    let mut rk = Rk4::new(plant.state_len());
    let dt = 0.002;
    for _ in 0..(6.0 / dt) as usize {
        rk.step(&plant, &mut x, &flat, &env, dt);
    }
    let rb = plant.rigid_body(&x);
    assert!(x.iter().all(|v| v.is_finite()));
    assert!(
        rb.vel_ned().norm() < 0.02,
        "still at rest: {:?}",
        rb.vel_ned()
    );
    assert!(
        rb.pos_ned.z > -1.62 && rb.pos_ned.z < -1.50,
        "on the gear: down {}",
        rb.pos_ned.z
    );
    let (roll, pitch, _) = rb.euler_rad();
    assert!(
        roll.abs() < 0.03 && pitch.abs() < 0.05,
        "level: {roll} {pitch}"
    );
    // Controls that hover at the attitude the gear holds (pitch and roll of the aircraft at
    // rest), plus 1° of collective: it leaves the ground going up, not sideways (open loop, so
    // it is judged over the first 3 s only).
    let mut level = plant.clone();
    level.aircraft.trim.pitch_rad =
        Some(Table1::new("pitch", vec![0.0, 1.0], vec![pitch, pitch]).unwrap());
    let hover = trim::trim(&level, &HOVER, None)
        .expect("hover trims")
        .controls;
    let up = Controls {
        theta0_rad: hover.theta0_rad + 1f64.to_radians(),
        ..hover
    };
    let z0 = rb.pos_ned.z;
    let horiz0 = rb.pos_ned.xy();
    for _ in 0..(3.0 / dt) as usize {
        rk.step(&plant, &mut x, &up, &env, dt);
    }
    let rb = plant.rigid_body(&x);
    let climb = z0 - rb.pos_ned.z;
    let drift = (rb.pos_ned.xy() - horiz0).norm();
    assert!(climb > 1.0, "climbed {climb} m");
    assert!(
        drift < 0.5 * climb,
        "drifted {drift} m while climbing {climb} m"
    );
}

/// The conventional helicopters built from the same components trim in hover, with the main
/// rotor at momentum-theory inflow and a tail rotor that balances the torque.
#[test]
fn lynx_and_bo105_trim_in_hover() {
    for (name, airframe_kg, power_kw) in [
        ("lynx", 4313.7, 600.0..800.0),
        ("bo105", 2200.0, 270.0..370.0),
    ] {
        let plant = NonlinearPlant::new(Aircraft::builtin(name).unwrap());
        // Helisim's airframe mass and the four blades of the rotor data.
        let rotor = &plant.aircraft.rotors[0];
        let weight_n = (airframe_kg + 4.0 * rotor.blade_mass_kg) * 9.80665;
        let t = trim::trim(&plant, &HOVER, None).unwrap_or_else(|e| panic!("{name}: {e}"));
        let r = t.report(&plant);
        let rotor = &r.rotors[0];
        // Thrust carries the weight plus the airframe download (a few per cent).
        assert!(
            rotor.thrust_n > weight_n && rotor.thrust_n < 1.08 * weight_n,
            "{name}: thrust {}",
            rotor.thrust_n
        );
        let ct = rotor.thrust_coefficient;
        let lambda_mt = (ct / 2.0).sqrt();
        assert!(
            (rotor.inflow[0] - lambda_mt).abs() < 0.01 * lambda_mt,
            "{name}: λ0 {} vs {lambda_mt}",
            rotor.inflow[0]
        );
        assert!(
            power_kw.contains(&(rotor.power_w / 1e3)),
            "{name}: power {} kW",
            rotor.power_w / 1e3
        );
        // One tail rotor pushing the tail to the right (anti-torque of an anticlockwise rotor).
        assert_eq!(r.propellers.len(), 1);
        assert!(
            r.propellers[0].thrust_n > 0.0,
            "{name}: tail rotor {}",
            r.propellers[0].thrust_n
        );
        println!(
            "{name} hover: θ0 {:.2}° pedal {:.2}° power {:.0} kW tail rotor {:.0} N",
            t.controls.theta0_rad.to_degrees(),
            t.controls.pd_rad.to_degrees(),
            rotor.power_w / 1e3,
            r.propellers[0].thrust_n
        );
    }
}

/// Forward flight trims too, and shows the power bucket: less power at 40 m/s than in hover.
#[test]
fn lynx_and_bo105_trim_in_forward_flight_with_a_power_bucket() {
    for name in ["lynx", "bo105"] {
        let plant = NonlinearPlant::new(Aircraft::builtin(name).unwrap());
        let hover = trim::trim(&plant, &HOVER, None).unwrap_or_else(|e| panic!("{name}: {e}"));
        let cruise = trim::trim(
            &plant,
            &TrimCondition::level(40.0),
            Some(hover.unknowns(&plant)),
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        let p_hover = hover.report(&plant).shaft_power_w();
        let p_cruise = cruise.report(&plant).shaft_power_w();
        assert!(
            p_cruise < 0.75 * p_hover,
            "{name}: {p_cruise} W at 40 m/s vs {p_hover} W in hover"
        );
        // Forward cyclic and a nose-down tendency with speed.
        assert!(
            cruise.controls.b1_rad > hover.controls.b1_rad,
            "{name}: B1 {} vs {}",
            cruise.controls.b1_rad,
            hover.controls.b1_rad
        );
        assert!(
            cruise.pitch_rad < hover.pitch_rad,
            "{name}: θ {} vs {}",
            cruise.pitch_rad,
            hover.pitch_rad
        );
    }
}
