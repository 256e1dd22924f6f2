//! Rotor checks against closed forms: Lock number and flap frequency, hover momentum theory and
//! profile power, and the disc's response to steady body rates in hover.

use super::*;
use approx::assert_relative_eq;

const RHO: f64 = 1.225;
const SOUND: f64 = 340.3;

fn aerofoil(cd0: f64) -> Aerofoil {
    crate::aerofoil::test_section("test", 5.9, 1.4, cd0, 0.0, 0.95, true)
}

/// The default aircraft's main rotor in the test's own aerofoil, at the shaft centre: 5 blades
/// of 55 kg, R = 6.3 m, c = 0.38 m, root cut-out 1.26 m, 20 elements, no tip loss.
fn raw_rotor(hinge_offset_m: f64, twist_deg: f64, rotation: &str) -> RawRotor {
    toml::from_str(&format!(
        r#"
        name = "main"
        position_m = [0.0, 0.0, 0.0]
        shaft_tilt_forward_deg = 0.0
        rotation = "{rotation}"
        blades = 5
        radius_m = 6.3
        chord_m = 0.38
        root_cutout_m = 1.26
        twist_deg = {twist_deg}
        hinge_offset_m = {hinge_offset_m}
        blade_mass_kg = 55.0
        elements = 20
        aerofoil = "test"
        tip_loss_factor = 1.0
        "#
    ))
    .unwrap()
}

fn rotor(hinge_offset_m: f64, twist_deg: f64, rotation: &str, cd0: f64) -> Rotor {
    let raw = raw_rotor(hinge_offset_m, twist_deg, rotation);
    Rotor::from_raw("rotor[0]", &raw, aerofoil(cd0)).unwrap()
}

/// A rotor input at 33.3 rad/s, azimuth 0.3 rad, θ0 = 0.1 rad, no cyclic, no gravity, no
/// inflow, out of ground effect, with the given flap angles and rates; tests change fields
/// with struct update syntax.
fn input<'a>(air: &'a AirData, flap: &'a [f64], flap_rate: &'a [f64]) -> RotorInput<'a> {
    RotorInput {
        air,
        gravity_body: Vector3::zeros(),
        drivetrain_azimuth_rad: 0.3,
        drivetrain_speed_rad_s: 33.3,
        theta0_rad: 0.1,
        a1_rad: 0.0,
        b1_rad: 0.0,
        flap,
        flap_rate,
        inflow: [0.0; 3],
        hub_height_m: f64::INFINITY,
    }
}

struct Settled {
    out: RotorOutput,
    flap: Vec<Vec<f64>>,
    psi: Vec<f64>,
    inflow: [f64; 3],
}

/// Integrates flap and inflow with the hub fixed at the CG, the body moving at constant
/// velocity and rate, until periodic; records the last revolution.
fn settle(rotor: &Rotor, theta0: f64, omega_body: Vector3<f64>, vel: Vector3<f64>) -> Settled {
    settle_with(rotor, theta0, omega_body, vel, false, SOUND)
}

/// As [`settle`]; `uniform_inflow` freezes λ1s = λ1c = 0 (the textbook flapping assumption).
fn settle_with(
    rotor: &Rotor,
    theta0: f64,
    omega_body: Vector3<f64>,
    vel: Vector3<f64>,
    uniform_inflow: bool,
    sound: f64,
) -> Settled {
    let nb = rotor.blades;
    let omega: f64 = 33.3;
    let dt = 0.0005;
    let air = AirData {
        sound_speed_m_s: sound,
        ..AirData::sea_level(vel, omega_body)
    };
    let n = rotor.state_len();
    let deriv = |x: &[f64], psi: f64| {
        let input = RotorInput {
            drivetrain_azimuth_rad: psi,
            drivetrain_speed_rad_s: omega,
            theta0_rad: theta0,
            inflow: rotor.inflow(x),
            ..input(&air, &x[rotor.flap_states()], &x[rotor.flap_rate_states()])
        };
        let mut out = RotorOutput::default();
        rotor.evaluate(&input, &mut out);
        let mut dx = vec![0.0; n];
        dx[rotor.flap_states()].copy_from_slice(&x[rotor.flap_rate_states()]);
        dx[rotor.flap_rate_states()].copy_from_slice(&out.flap_free[..nb]);
        dx[rotor.inflow_states()].copy_from_slice(&out.inflow_rates);
        if uniform_inflow {
            // λ1s and λ1c held at zero.
            dx[rotor.inflow_states()][1..].fill(0.0);
        }
        (dx, out)
    };
    let mut x = vec![0.0; n];
    x[rotor.inflow_states().start] = 0.05;
    let mut t = 0.0;
    let steps_per_rev = (2.0 * PI / omega / dt).round() as usize;
    let revs = 60;
    let mut flap = Vec::new();
    let mut psi = Vec::new();
    let mut last = RotorOutput::default();
    for i in 0..revs * steps_per_rev {
        let p = omega * t;
        let (k1, _) = deriv(&x, p);
        let x2: Vec<f64> = x.iter().zip(&k1).map(|(a, b)| a + 0.5 * dt * b).collect();
        let (k2, _) = deriv(&x2, p + 0.5 * dt * omega);
        let x3: Vec<f64> = x.iter().zip(&k2).map(|(a, b)| a + 0.5 * dt * b).collect();
        let (k3, _) = deriv(&x3, p + 0.5 * dt * omega);
        let x4: Vec<f64> = x.iter().zip(&k3).map(|(a, b)| a + dt * b).collect();
        let (k4, _) = deriv(&x4, p + dt * omega);
        for j in 0..n {
            x[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        t += dt;
        if i >= (revs - 1) * steps_per_rev {
            let (_, out) = deriv(&x, omega * t);
            flap.push(x[rotor.flap_states()].to_vec());
            psi.push(omega * t);
            last = out;
        }
    }
    Settled {
        out: last,
        flap,
        psi,
        inflow: rotor.inflow(&x),
    }
}

/// Average multiblade coordinates over the recorded revolution.
fn tilt(rotor: &Rotor, s: &Settled) -> (f64, f64, f64) {
    let n = s.flap.len() as f64;
    let mut acc = (0.0, 0.0, 0.0);
    for (f, &p) in s.flap.iter().zip(&s.psi) {
        let (a, b, c) = rotor.multiblade(f, p);
        acc.0 += a / n;
        acc.1 += b / n;
        acc.2 += c / n;
    }
    acc
}

#[test]
fn lock_number_and_flap_frequency_closed_forms() {
    let r = rotor(0.315, -10.0, "ccw_from_above", 0.009);
    let span = 6.3 - 0.315;
    assert_relative_eq!(
        r.flap_inertia_kg_m2,
        55.0 * span * span / 3.0,
        max_relative = 1e-12
    );
    // The default aircraft's blade (`sim/aircraft/x3.toml`, `blade_mass_kg`: "gives Iβ about
    // 657 kg m2 and Lock number about 6.6"): γ = ρ a c R⁴ / Iβ = 1.225 · 5.9 · 0.38 · 6.3⁴ / 656.7.
    assert!((640.0..670.0).contains(&r.flap_inertia_kg_m2));
    let gamma = r.lock_number(RHO, 5.9);
    assert!((6.4..6.9).contains(&gamma), "γ = {gamma}");
    // Articulated: λβ² = 1 + (3/2) e/(R−e) for a uniform blade, 1.079 at e/R = 0.05.
    let l2 = r.flap_frequency_ratio_sq(33.3);
    assert_relative_eq!(l2, 1.0 + 1.5 * 0.315 / span, max_relative = 1e-12);
}

#[test]
fn flap_natural_frequency_in_vacuum() {
    // In a vacuum (ρ → 0) a flap disturbance oscillates at λβ Ω in the rotating frame.
    let r = rotor(0.315, -10.0, "ccw_from_above", 0.009);
    let omega: f64 = 33.3;
    let air = AirData {
        density_kg_m3: 1e-9,
        ..AirData::sea_level(Vector3::zeros(), Vector3::zeros())
    };
    let nb = r.blades;
    let mut flap = vec![0.0; nb];
    let rate = vec![0.0; nb];
    let h = 1e-6;
    flap[0] = h;
    let input = RotorInput {
        drivetrain_speed_rad_s: omega,
        ..input(&air, &flap, &rate)
    };
    let mut out = RotorOutput::default();
    r.evaluate(&input, &mut out);
    let stiffness = -out.flap_free[0] / h;
    assert_relative_eq!(
        f64::sqrt(stiffness) / omega,
        r.flap_frequency_ratio_sq(omega).sqrt(),
        max_relative = 1e-4
    );
}

#[test]
fn hover_thrust_inflow_and_power_follow_momentum_theory() {
    let r = rotor(0.315, -10.0, "ccw_from_above", 0.009);
    let theta0 = 18f64.to_radians();
    let s = settle(&r, theta0, Vector3::zeros(), Vector3::zeros());
    let t = s.out.thrust_n;
    let area = r.disc_area_m2();
    let omega_r = 33.3 * 6.3;
    let ct = t / (RHO * area * omega_r * omega_r);
    assert!(t > 30_000.0, "thrust {t}");
    // Steady uniform inflow is momentum theory's.
    assert_relative_eq!(s.inflow[0], (ct / 2.0).sqrt(), max_relative = 0.01);
    let vi = s.inflow[0] * omega_r;
    let vi_mt = (t / (2.0 * RHO * area)).sqrt();
    assert_relative_eq!(vi, vi_mt, max_relative = 0.01);
    // Power: ideal induced power plus profile power σ Cd0/8 ρA(ΩR)³ (the blade root cut-out
    // removes (r_c/R)^4 of it).
    let sigma = r.solidity();
    let p0 = sigma * 0.009 / 8.0 * RHO * area * omega_r.powi(3) * (1.0 - 0.2f64.powi(4));
    let p_ideal = t * vi;
    let p = s.out.power_w;
    assert_relative_eq!(p, p_ideal + p0, max_relative = 0.04);
    // Profile power scales with Cd0: doubling Cd0 adds p0 (at slightly different thrust).
    let r2 = rotor(0.315, -10.0, "ccw_from_above", 0.018);
    let s2 = settle(&r2, theta0, Vector3::zeros(), Vector3::zeros());
    let vi2 = s2.inflow[0] * omega_r;
    let dp = (s2.out.power_w - s2.out.thrust_n * vi2) - (p - p_ideal);
    assert_relative_eq!(dp, p0, max_relative = 0.1);
}

#[test]
fn steady_rates_tilt_the_disc_as_the_textbook_says() {
    // e = 0, no spring, uniform inflow, incompressible (the textbook assumptions; the
    // Prandtl–Glauert factor at a tip Mach of 0.6 would stiffen the damping by ~13 %): on-axis
    // tilt (16/γ)(rate/Ω) opposing the motion (aerodynamic damping), cross-axis tilt rate/Ω
    // (gyroscopic).
    for rotation in ["ccw_from_above", "cw_from_above"] {
        let r = rotor(0.0, 0.0, rotation, 0.0);
        let gamma = r.lock_number(RHO, 5.9);
        let omega: f64 = 33.3;
        let q = 0.1;
        let theta0 = 8f64.to_radians();
        let run = |w: Vector3<f64>, uniform| {
            tilt(
                &r,
                &settle_with(&r, theta0, w, Vector3::zeros(), uniform, 1e9),
            )
        };
        let base = run(Vector3::zeros(), true);
        let pitch = run(Vector3::new(0.0, q, 0.0), true);
        let roll = run(Vector3::new(q, 0.0, 0.0), true);
        // Flap at the front minus flap at the back is −2 β1c; at ψ = 90° (advancing side) is β1s.
        let on_pitch = pitch.1 - base.1;
        let cross_pitch = pitch.2 - base.2;
        let expected_on = 16.0 / gamma * q / omega;
        let expected_cross = q / omega;
        // Nose-up rate: the disc lags, i.e. tilts forward relative to the shaft: the aft blade
        // (ψ = 0) flaps up, β1c > 0.
        assert!(on_pitch > 0.0, "{rotation}: β1c {on_pitch}");
        assert_relative_eq!(on_pitch.abs(), expected_on, max_relative = 0.1);
        assert_relative_eq!(cross_pitch.abs(), expected_cross, max_relative = 0.1);
        // Roll rate: same magnitudes on the lateral axis.
        let on_roll = roll.2 - base.2;
        let cross_roll = roll.1 - base.1;
        assert_relative_eq!(on_roll.abs(), expected_on, max_relative = 0.1);
        assert_relative_eq!(cross_roll.abs(), expected_cross, max_relative = 0.1);
        // The cross-coupling reverses with the sense of rotation. For a nose-up rate the front of
        // the disc rises through the air and loses lift; the blade answers 90° later, so the
        // disc drops on the retreating side: β1s > 0 (advancing side up) for either sense.
        assert!(cross_pitch > 0.0, "{rotation}: β1s {cross_pitch}");
        // With Pitt–Peters harmonic inflow the aerodynamic moment draws cyclic inflow that
        // softens the damping, so the lagging tilt is larger (Padfield §3.2: effective Lock
        // number in hover below γ).
        let dynamic = run(Vector3::new(0.0, q, 0.0), false).1 - run(Vector3::zeros(), false).1;
        assert!(dynamic > 1.1 * on_pitch, "{dynamic} vs {on_pitch}");
    }
}

#[test]
fn bad_rotor_values_are_refused_naming_the_key() {
    let mut raw = raw_rotor(0.315, -10.0, "cw_from_above");
    raw.radius_m = -6.3;
    let e = Rotor::from_raw("rotor[0]", &raw, aerofoil(0.009)).unwrap_err();
    assert_eq!(e.key(), Some("rotor[0].radius_m"));
    raw.radius_m = 6.3;
    raw.elements = 4;
    let e = Rotor::from_raw("rotor[0]", &raw, aerofoil(0.009)).unwrap_err();
    assert_eq!(e.key(), Some("rotor[0].elements"));
    assert!(e.to_string().contains("10 to 100"));
    raw.elements = 12;
    raw.chord_m = f64::NAN;
    let e = Rotor::from_raw("rotor[0]", &raw, aerofoil(0.009)).unwrap_err();
    assert_eq!(e.key(), Some("rotor[0].chord_m"));
}

#[test]
fn tip_loss_removes_lift_outboard_of_b_r() {
    let mut raw = raw_rotor(0.0, 0.0, "ccw_from_above");
    (raw.radius_m, raw.root_cutout_m, raw.elements) = (5.0, 1.0, 10);
    raw.tip_loss_factor = 0.97;
    let r = Rotor::from_raw("rotor[0]", &raw, aerofoil(0.009)).unwrap();
    // Elements 0.4 m wide from 1 m: the last spans 4.6–5.0 m and lifts inboard of 4.85 m only.
    let lifting_span: f64 = r.elements.lift().iter().sum::<f64>() * r.element_width_m;
    assert_relative_eq!(lifting_span, 0.97 * 5.0 - 1.0, max_relative = 1e-12);
    assert_relative_eq!(r.elements.lift()[9], 0.625, max_relative = 1e-12);
    raw.tip_loss_factor = 1.0;
    let r = Rotor::from_raw("rotor[0]", &raw, aerofoil(0.009)).unwrap();
    assert!(r.elements.lift().iter().all(|&f| (f - 1.0).abs() < 1e-12));
}

#[test]
fn ground_effect_reduces_the_induced_velocity_the_blades_see() {
    // Near the ground the blades see k·λ: the loads at hub height z with inflow λ are the loads
    // in free air with inflow k·λ, k of Cheeseman–Bennett (hover: k = 1 − (R/4z)²).
    let r = rotor(0.315, -10.0, "ccw_from_above", 0.009);
    let omega = 33.3;
    let air = AirData::sea_level(Vector3::zeros(), Vector3::zeros());
    let nb = r.blades;
    let (flap, rate) = (vec![0.02; nb], vec![0.0; nb]);
    let loads = |inflow: [f64; 3], hub_height_m: f64| {
        let input = RotorInput {
            drivetrain_speed_rad_s: omega,
            theta0_rad: 0.2,
            inflow,
            hub_height_m,
            ..input(&air, &flap, &rate)
        };
        let mut out = RotorOutput::default();
        r.evaluate(&input, &mut out);
        out
    };
    let z = 0.75 * r.radius_m;
    let k = 1.0 - (1.0_f64 / (4.0 * 0.75)).powi(2);
    let lambda = [0.06, 0.004, -0.003];
    let near = loads(lambda, z);
    let free = loads(lambda.map(|l| k * l), f64::INFINITY);
    assert_relative_eq!(near.thrust_n, free.thrust_n, max_relative = 1e-12);
    assert_relative_eq!(near.torque_n_m, free.torque_n_m, max_relative = 1e-12);
    // More thrust than with the same wake in free air.
    assert!(near.thrust_n > loads(lambda, f64::INFINITY).thrust_n);
}
