use super::*;
use crate::aircraft::Aircraft;
use crate::grid::Grid;
use crate::ground::GROUND_STEP_CLEARANCE_M;
use crate::integrator::{Exact, Propagator, Rk4};
use crate::linearize::central_differences;
use crate::lpv::row_relative_difference;
use crate::lpv::{Provenance, dynamic};
use crate::nonlinear::NonlinearPlant;
use crate::stitching::gravity_kinematic_jacobian;
use std::sync::OnceLock;

/// A small real model: the default aircraft at 20 and 40 m/s, two rotor speeds.
fn model() -> &'static LpvPlant {
    static M: OnceLock<LpvPlant> = OnceLock::new();
    M.get_or_init(|| {
        let plant = NonlinearPlant::new(Aircraft::default_aircraft());
        let full = Grid::default_for(&plant.aircraft.drivetrain);
        let grid = Grid {
            airspeed_m_s: vec![20.0, 40.0],
            rotor_speed_rad_s: full.rotor_speed_rad_s.clone(),
        };
        let m = LpvModel::build(
            &plant,
            &grid,
            Provenance::new("x3", "", "2024-01-01"),
            2,
            &|| {},
        )
        .expect("the default aircraft trims at 20 and 40 m/s");
        LpvPlant::new(m, plant.aircraft)
    })
}

/// The same model flown on its 9-state tables (the flap tables stripped).
fn model9() -> &'static LpvPlant {
    static M: OnceLock<LpvPlant> = OnceLock::new();
    M.get_or_init(|| {
        let p = model();
        let mut m = p.model.clone();
        m.nodes.iter_mut().for_each(|n| n.flap = None);
        LpvPlant::new(m, p.aircraft.clone())
    })
}

fn env_at(omega: f64) -> Environment {
    Environment {
        rotor_speed_reference_rad_s: Some(omega),
        ..Environment::free_air()
    }
}

const STEPS: [f64; STATES] = [1e-5; STATES];

#[test]
fn every_node_is_an_equilibrium_whose_jacobian_is_the_point_model() {
    let p = model9();
    for n in &p.model.nodes {
        let env = env_at(n.rotor_speed_rad_s);
        let rho = Schedule {
            airspeed_m_s: n.airspeed_m_s,
            rotor_speed_rad_s: n.rotor_speed_rad_s,
        };
        let own = point_derivative(p, n.x0.as_slice(), n.u0.as_slice(), &env, None);
        assert!(
            own[..6].iter().all(|d| d.abs() < 1e-6),
            "V {}: {own:?}",
            n.airspeed_m_s
        );
        let (a, b) = central_differences(
            |z, u| point_derivative(p, z, u, &env, Some(&rho)),
            n.x0.as_slice(),
            n.u0.as_slice(),
            &STEPS,
            &[1e-5; INPUTS],
        )
        .unwrap();
        let err = row_relative_difference(&dynamic(&n.a), &dynamic(&n.b), &a, &b);
        assert!(err < 1e-6, "V {}: [A B] differs by {err}", n.airspeed_m_s);
    }
}

#[test]
fn heading_and_wind_leave_the_trim_alone() {
    let p = model9();
    let n = &p.model.nodes[0];
    let mut env = env_at(n.rotor_speed_rad_s);
    env.wind_ned = Vector3::new(6.0, -4.0, 0.0);
    let controls = Controls::from_array(n.u0.into());
    let trim = PointState::from(n.x0);
    let heading = 2.5;
    let mut rb = RigidBodyState {
        ned_from_body: rigid_body::ned_from_body_euler(trim.roll_rad, trim.pitch_rad, heading),
        ..Default::default()
    };
    // Earth-relative velocity = air-relative trim velocity + the wind in body axes.
    rb.vel_body = trim.velocity() + env.wind_body(&rb);
    let mut x = vec![0.0; STATE_LEN];
    rb.write(&mut x);
    x[ACTUATORS..].copy_from_slice(&controls.to_array());
    let mut rk4 = Rk4::new(STATE_LEN);
    for _ in 0..5000 {
        rk4.step(p, &mut x, &controls, &env, 0.002);
    }
    let s = p.schedule(&x, &env);
    assert!((s.airspeed_m_s - n.airspeed_m_s).abs() < 1e-6, "{s:?}");
    let (phi, theta, psi) = p.rigid_body(&x).euler_rad();
    assert!((psi - heading).abs() < 1e-9 && (phi - trim.roll_rad).abs() < 1e-9);
    assert!((theta - trim.pitch_rad).abs() < 1e-9);
    // Ten seconds flown over the ground: air velocity plus wind.
    let pos = p.rigid_body(&x).pos_ned;
    let vel_ned = p.rigid_body(&x).vel_ned();
    assert!((pos - vel_ned * 10.0).norm() < 1e-6, "{pos:?}");
}

#[test]
fn climbs_and_descents_schedule_on_the_horizontal_air_speed() {
    let p = model9();
    let env = env_at(p.model.rotor_speed_rad_s[0]);
    let mut x = vec![0.0; STATE_LEN];
    // Hover sinking at 2 m/s, nose 4° up: the hover tables.
    let mut rb = RigidBodyState {
        ned_from_body: rigid_body::ned_from_body_euler(0.0, 4f64.to_radians(), 1.0),
        ..Default::default()
    };
    rb.vel_body = rb
        .ned_from_body
        .inverse_transform_vector(&Vector3::new(0.0, 0.0, 2.0));
    rb.write(&mut x);
    assert!(p.schedule(&x, &env).airspeed_m_s.abs() < 1e-12);
    // 20 m/s over the ground on heading 1 rad, climbing at 3 m/s into a 5 m/s headwind:
    // 25 m/s of horizontal air speed.
    let heading = Vector3::new(1f64.cos(), 1f64.sin(), 0.0);
    let env = Environment {
        wind_ned: -5.0 * heading,
        ..env
    };
    rb.vel_body = rb
        .ned_from_body
        .inverse_transform_vector(&(20.0 * heading - Vector3::new(0.0, 0.0, 3.0)));
    rb.write(&mut x);
    assert!((p.schedule(&x, &env).airspeed_m_s - 25.0).abs() < 1e-12);
    // Flying tail first: negative.
    rb.vel_body = rb.ned_from_body.inverse_transform_vector(&(-8.0 * heading));
    rb.write(&mut x);
    let env = Environment {
        wind_ned: Vector3::zeros(),
        ..env
    };
    assert!((p.schedule(&x, &env).airspeed_m_s + 8.0).abs() < 1e-12);
}

#[test]
fn a_bank_change_is_exact_gravity_not_its_linearisation() {
    let p = model9();
    let n = &p.model.nodes[1];
    let env = env_at(n.rotor_speed_rad_s);
    let bank = 1.2;
    let mut z = n.x0.as_slice().to_vec();
    z[6] += bank;
    let d = point_derivative(p, &z, n.u0.as_slice(), &env, None);
    let node_a = &n.a;
    // The tabulated aerodynamic part of the φ column, then exact gravity.
    let g = STANDARD_GRAVITY_M_S2;
    let x0 = n.x0;
    let res = |r: usize| (node_a[(r, 6)] - gravity_kinematic_jacobian(&x0)[(r, 6)]) * bank;
    let (ct, phi0) = (n.x0[7].cos(), n.x0[6]);
    let v_dot = res(1) + g * ct * ((phi0 + bank).sin() - phi0.sin());
    let w_dot = res(2) + g * ct * ((phi0 + bank).cos() - phi0.cos());
    assert!(
        (d[1] - v_dot).abs() < 1e-9 && (d[2] - w_dot).abs() < 1e-9,
        "{d:?}"
    );
    // The linearised gravity would have been far off at 1.2 rad.
    assert!((g * ct * phi0.cos() * bank - (v_dot - res(1))).abs() > 1.0);
}

/// The flown step holds ρ and the interpolated tables over each step; from an off-grid
/// state accelerating through the cell it stays within a small fraction of the exact
/// RK4 of the derivative with ρ following every stage, and it is not that RK4.
#[test]
fn holding_rho_over_a_step_stays_with_the_exact_derivative() {
    let p = model();
    let m = &p.model;
    let omega = m.rotor_speed_rad_s[1];
    let env = env_at(omega);
    let rho = Schedule {
        airspeed_m_s: 25.0,
        rotor_speed_rad_s: omega,
    };
    let i = m
        .interpolate(rho.airspeed_m_s, omega, EdgePolicy::Refuse)
        .unwrap();
    let z: Vec<f64> = i.x0.iter().copied().collect();
    let mut u: Vec<f64> = i.u0.iter().copied().collect();
    u[4] += 3f64.to_radians(); // Pa: accelerate, so that V moves through the cell
    let controls = Controls::from_array(u.clone().try_into().unwrap());
    let start = p.state_from_point(&z, &Controls::from_array(i.u0.into()), &rho);
    let (mut held, mut exact) = (start.clone(), start);
    let (mut rk_a, mut rk_b) = (Rk4::new(held.len()), Rk4::new(held.len()));
    for _ in 0..300 {
        rk_a.step(p, &mut held, &controls, &env, AIR_STEP_S);
        let f = Exact {
            plant: p,
            u: &controls,
            env: &env,
        };
        rk_b.propagate(&f, &mut exact, AIR_STEP_S);
    }
    let (a, b) = (p.rigid_body(&held), p.rigid_body(&exact));
    let gained = p.schedule(&exact, &env).airspeed_m_s - rho.airspeed_m_s;
    // A quarter of the 24-26 m/s cell at least (the scheduling speed is along the heading, and
    // the aircraft, flown open loop, also sideslips).
    assert!(gained > 0.5, "speed gained {gained} m/s");
    let dv = (a.vel_body - b.vel_body).norm();
    let dw = (a.omega_body - b.omega_body).norm();
    assert!(
        dv > 1e-6 && dv < 5e-3 * gained,
        "velocity apart by {dv} m/s (gained {gained})"
    );
    // Within 0.2 % of the rates the open-loop aircraft has reached (0.15 rad/s).
    let w = b.omega_body.norm();
    assert!(dw < 2e-3 * w, "rates apart by {dw} rad/s of {w} rad/s");
}

/// A built node's one-sided trim slopes predict fresh trims 1 m/s either side (to the trims'
/// curvature), and the forward velocity's is cos α of the trim.
#[test]
fn built_trim_slopes_predict_the_neighbouring_trims() {
    let p = model();
    let plant = NonlinearPlant::new(Aircraft::default_aircraft());
    let n = &p.model.nodes[1];
    for dv in [-1.0, 1.0] {
        let cond = crate::trim::TrimCondition::level_at(n.airspeed_m_s + dv, n.rotor_speed_rad_s);
        let t = crate::trim::trim(&plant, &cond, None).unwrap();
        let z = crate::linearize::rigid_body_point(&plant, &t.state);
        let slope = n.x0_per_m_s.as_ref().unwrap().side(dv > 0.0);
        for i in [0, 2, 7] {
            let predicted = n.x0[i] + slope[i] * dv;
            assert!(
                (z[i] - predicted).abs() < 2e-3,
                "state {i}: {} vs {predicted}",
                z[i]
            );
        }
        let u = t.controls.to_array();
        let slope = n.u0_per_m_s.as_ref().unwrap().side(dv > 0.0);
        for c in 0..INPUTS {
            let predicted = n.u0[c] + slope[c] * dv;
            assert!(
                (u[c] - predicted).abs() < 2e-3,
                "control {c}: {} vs {predicted}",
                u[c]
            );
        }
    }
    let alpha = n.x0[2].atan2(n.x0[0]);
    assert!((n.x0_per_m_s.unwrap().above[0] - alpha.cos()).abs() < 1e-2);
    assert!(n.flap.as_ref().is_some_and(|f| f.x0_per_m_s.is_some()));
}

#[test]
fn an_off_grid_point_interpolates_between_its_neighbours() {
    let p = model9();
    let m = &p.model;
    let omega = 0.5 * (m.rotor_speed_rad_s[0] + m.rotor_speed_rad_s[m.rotor_speed_rad_s.len() - 1]);
    let v = 30.0;
    let i = m.interpolate(v, omega, EdgePolicy::Refuse).unwrap();
    assert!(!i.outside);
    let env = env_at(omega);
    let rho = Schedule {
        airspeed_m_s: v,
        rotor_speed_rad_s: omega,
    };
    let (x0, u0): (Vec<f64>, Vec<f64>) = (
        i.x0.iter().copied().collect(),
        i.u0.iter().copied().collect(),
    );
    // At the interpolated trim and its ρ the derivative is zero; with ρ from the state it
    // is nearly so (the interpolated velocity components need not have norm V exactly).
    let d = point_derivative(p, &x0, &u0, &env, Some(&rho));
    assert!(d[..6].iter().all(|v| v.abs() < 1e-9), "{d:?}");
    let d = point_derivative(p, &x0, &u0, &env, None);
    assert!(d[..6].iter().all(|v| v.abs() < 1e-3), "{d:?}");
    let (a, b) = central_differences(
        |z, u| point_derivative(p, z, u, &env, Some(&rho)),
        &x0,
        &u0,
        &STEPS,
        &[1e-5; INPUTS],
    )
    .unwrap();
    // The mean of the four corner nodes (the centre of the cell).
    let mean = |cols: usize, entry: &dyn Fn(&crate::lpv::Node, usize, usize) -> f64| {
        (0..STATES)
            .map(|r| {
                (0..cols)
                    .map(|c| m.nodes.iter().map(|n| entry(n, r, c)).sum::<f64>() / 4.0)
                    .collect::<Vec<f64>>()
            })
            .collect::<Vec<_>>()
    };
    // The stitching form: the mean of the corners' A − G(X0), plus G at the interpolated
    // trim (the gravity and kinematic terms are exact there).
    let g = |x0: &[f64]| gravity_kinematic_jacobian(&SVector::from_column_slice(x0));
    let g_here = g(&x0);
    let mean_a: Vec<Vec<f64>> = mean(STATES, &|n, r, c| n.a[(r, c)] - g(n.x0.as_slice())[(r, c)])
        .into_iter()
        .enumerate()
        .map(|(r, row)| {
            row.iter()
                .enumerate()
                .map(|(c, v)| v + g_here[(r, c)])
                .collect()
        })
        .collect();
    let mean_b = mean(INPUTS, &|n, r, c| n.b[(r, c)]);
    // The body accelerations' rows (the attitude rows are the exact Euler kinematics at the
    // interpolated attitude).
    let rows = |m: &[Vec<f64>]| DMatrix::from_fn(6, m[0].len(), |r, c| m[r][c]);
    let err = row_relative_difference(&rows(&mean_a), &rows(&mean_b), &a, &b);
    assert!(err < 1e-6, "{err}");
    for r in 3..STATES {
        for c in 0..INPUTS {
            assert!((mean_b[r][c] - b[(r, c)]).abs() < 1e-6 * mean_b[r][c].abs().max(1.0));
        }
    }
    // Off the node, the answer differs from both neighbours.
    assert!((a[(2, 0)] - m.nodes[0].a[(2, 0)]).abs() > 1e-6);
}

#[test]
fn the_air_step_flies_like_the_ground_step_and_the_ground_takes_the_short_one() {
    let p = model();
    let n = &p.model.nodes[1];
    let env = env_at(n.rotor_speed_rad_s);
    let mut z = [0.0; STATES];
    z.copy_from_slice(n.x0.as_slice());
    let mut u = [0.0; INPUTS];
    u.copy_from_slice(n.u0.as_slice());
    // Off trim in every rate so that the unstable open-loop airframe moves.
    z[3] += 0.05;
    z[4] -= 0.03;
    z[5] += 0.04;
    let controls = Controls::from_array(u);
    let rho = Schedule {
        airspeed_m_s: n.airspeed_m_s,
        rotor_speed_rad_s: n.rotor_speed_rad_s,
    };
    let start = p.state_from_point(&z, &controls, &rho);
    assert_eq!(p.step_s(&start, &env), AIR_STEP_S);
    let fly = |h: f64| {
        let mut x = start.clone();
        let mut rk = Rk4::new(p.state_len());
        for _ in 0..(3.0 / h).round() as usize {
            rk.step(p, &mut x, &controls, &env, h);
        }
        x
    };
    let (coarse, fine) = (fly(AIR_STEP_S), fly(GROUND_STEP_S));
    // Velocities within 3e-3 m/s and rates within 1e-4 rad/s after 3 s of the unstable
    // airframe's departure (measured: 1.2e-3 and 5e-5, the tables being held over each
    // step; with ρ following every RK4 stage the two steps agreed to 1e-8 and 1e-10).
    for i in 3..6 {
        assert!(
            (coarse[i] - fine[i]).abs() < 3e-3,
            "state {i}: {coarse:?} {fine:?}"
        );
    }
    for i in 10..13 {
        assert!(
            (coarse[i] - fine[i]).abs() < 1e-4,
            "state {i}: {coarse:?} {fine:?}"
        );
    }
    // The flight moved well beyond those tolerances.
    assert!((fine[10] - start[10]).abs() > 0.01);

    // With a leg within the clearance of the ground, the short step.
    let mut low = start.clone();
    let ground = Environment {
        ground_down_m: 0.0,
        ..env
    };
    let reach = p
        .aircraft
        .gear
        .iter()
        .map(|l| l.contact_body.z)
        .fold(0.0, f64::max);
    low[2] = -(reach + 0.5 * GROUND_STEP_CLEARANCE_M);
    assert_eq!(p.step_s(&low, &ground), GROUND_STEP_S);
    low[2] = -(reach + 2.0 * GROUND_STEP_CLEARANCE_M);
    assert_eq!(p.step_s(&low, &ground), AIR_STEP_S);
}

#[test]
fn with_flap_every_node_is_an_equilibrium_whose_jacobian_is_the_flap_model() {
    let p = model();
    assert!(p.form() == Form::Flap && p.state_len() == STATE_LEN + flap_model::ROTOR_STATES);
    for k in 0..p.model.nodes.len() {
        let n = &p.model.nodes[k];
        let (x0, ta, tb) = p.node_tables(k);
        assert_eq!(x0.len(), FLAP_POINT_STATES);
        let env = env_at(n.rotor_speed_rad_s);
        let rho = Schedule {
            airspeed_m_s: n.airspeed_m_s,
            rotor_speed_rad_s: n.rotor_speed_rad_s,
        };
        let own = point_derivative(p, &x0, n.u0.as_slice(), &env, Some(&rho));
        assert_eq!(own.len(), FLAP_POINT_STATES);
        assert!(
            own[..6].iter().chain(&own[9..]).all(|d| d.abs() < 1e-6),
            "V {}: {own:?}",
            n.airspeed_m_s
        );
        let (a, b) = central_differences(
            |z, u| point_derivative(p, z, u, &env, Some(&rho)),
            &x0,
            n.u0.as_slice(),
            &[1e-5; FLAP_POINT_STATES],
            &[1e-5; INPUTS],
        )
        .unwrap();
        let worst = row_relative_difference(&ta, &tb, &a, &b);
        assert!(
            worst < 1e-6,
            "V {}: [A B] differs by {worst}",
            n.airspeed_m_s
        );
    }
}

/// The air step keeps RK4 within its stability on every node's modes but the stiff rotor
/// decays, which the exponential step integrates exactly (none on the default aircraft
/// since the inflow has Peters' stable skew coupling: its fastest mode at speed is below
/// 100 1/s). At and above 30 m/s the step is the air cap, and a collective doublet flown at
/// it follows the one flown at a step twenty times shorter within 1e-3 of the heave peak.
#[test]
fn the_air_step_resolves_every_nodes_modes_but_the_stiff_decays() {
    let p = model();
    for (k, n) in p.model.nodes.iter().enumerate() {
        let (_, a, _) = p.node_tables(k);
        let rho = Schedule {
            airspeed_m_s: n.airspeed_m_s,
            rotor_speed_rad_s: n.rotor_speed_rad_s,
        };
        let (x, trim) = p.trim_at(&rho, EdgePolicy::Refuse).unwrap();
        let env = env_at(n.rotor_speed_rad_s);
        let h = p.step_s(&x, &env);
        let rest = fastest_mode(&a, true);
        assert!(
            h <= AIR_STEP_S && h * rest <= STABLE_LAMBDA_H + 1e-9,
            "V {}: h {h}, |λ| {rest}",
            n.airspeed_m_s
        );
        if n.airspeed_m_s < 30.0 {
            continue;
        }
        assert_eq!(h, AIR_STEP_S, "V {}", n.airspeed_m_s);
        let doublet = |h: f64| {
            let mut x = x.clone();
            let mut rk = Rk4::new(x.len());
            let steps = (3.0 / h).round() as usize;
            let every = (0.25 / h).round() as usize;
            let mut w = Vec::new();
            for i in 0..steps {
                let t = i as f64 * h;
                let mut u = trim.to_array();
                u[3] += 1f64.to_radians()
                    * if t < 1.0 {
                        1.0
                    } else if t < 2.0 {
                        -1.0
                    } else {
                        0.0
                    };
                rk.step(p, &mut x, &Controls::from_array(u), &env, h);
                if (i + 1) % every == 0 {
                    w.push(p.rigid_body(&x).vel_body.z);
                }
            }
            w
        };
        let (coarse, fine) = (doublet(AIR_STEP_S), doublet(AIR_STEP_S / 20.0));
        let peak = fine.iter().map(|w| (w - x[5]).abs()).fold(0.0, f64::max);
        let err = coarse
            .iter()
            .zip(&fine)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            peak > 0.5 && err < 1e-3 * peak,
            "V {}: heave peak {peak} m/s, error {err}",
            n.airspeed_m_s
        );
    }
}
