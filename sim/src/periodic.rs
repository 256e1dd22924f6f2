//! The rotor's periodic steady state for a frozen flight condition: the body held at its
//! attitude, velocity and rates, the rotor speed and controls held, while blade flap, inflow
//! and propeller inflow run until they repeat every revolution. Loads averaged over the last
//! revolution are what trim balances and what the `loads` command prints.
//!
//! At the start of every revolution the engine torque and governor state are reset to balance
//! the current load at the held rotor speed, so that the airframe feels the engine's reaction
//! of a rotor in steady rotation (no spurious spin-down torque); with
//! [`PeriodicOptions::balance_drivetrain`] off they are held instead, for callers (the full-order
//! linearisation) that keep the rotor speed as a state of its own.

use crate::controls::Controls;
use crate::integrator::Rk4;
use crate::nonlinear::{NonlinearPlant, Report};
use crate::plant::{Environment, Plant};
use crate::rigid_body::RIGID_BODY_STATES;
use std::f64::consts::PI;

/// How to converge: step size and how many revolutions to run before averaging.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicOptions {
    pub dt_s: f64,
    /// Revolutions run before the averaging revolution.
    pub settle_revolutions: usize,
    /// Reset engine torque and governor to balance the load at the start of every revolution
    /// (see the module documentation). When false they keep the values of the initial state,
    /// so that the mean rotor-speed derivative shows any torque imbalance.
    pub balance_drivetrain: bool,
}

/// The default step (4 ms, 47 steps per revolution at full rotor speed): periodic solutions
/// agree with a 2 ms step to within 0.01° in every trimmed control over the speed envelope, at
/// half the cost.
impl Default for PeriodicOptions {
    fn default() -> Self {
        Self {
            dt_s: 0.004,
            settle_revolutions: 12,
            balance_drivetrain: true,
        }
    }
}

/// The converged state and the derivative averaged over one revolution.
#[derive(Debug, Clone)]
pub struct PeriodicSolution {
    /// State at the end of the averaging revolution.
    pub state: Vec<f64>,
    /// Mean of ẋ over the averaging revolution (all states, frozen ones included).
    pub mean_derivative: Vec<f64>,
    /// Reports sampled at every step of the averaging revolution (when asked for).
    pub reports: Vec<Report>,
    /// Largest change of any flap angle between the last two revolutions at the same azimuth
    /// (rad): how periodic the solution is.
    pub flap_repeat_error_rad: f64,
}

/// Which states are frozen: rigid body, rotor speed, engine, governor, actuators.
pub fn frozen_mask(plant: &NonlinearPlant) -> Vec<bool> {
    let lay = &plant.layout;
    let mut m = vec![false; lay.len];
    m[..RIGID_BODY_STATES].fill(true);
    m[lay.drivetrain_state()].fill(true);
    m[lay.actuators..].fill(true);
    m
}

/// Runs the rotor states of `x` to their periodic solution with the actuators at `controls`.
pub fn converge(
    plant: &NonlinearPlant,
    x: &[f64],
    controls: &Controls,
    env: &Environment,
    opts: &PeriodicOptions,
    with_reports: bool,
) -> PeriodicSolution {
    converge_masked(
        plant,
        x,
        controls,
        env,
        opts,
        &frozen_mask(plant),
        with_reports,
    )
}

/// As [`converge`] with the caller's frozen states: `frozen` (one entry per state) should hold
/// at least those of [`frozen_mask`], and may add e.g. the inflow states, which then keep the
/// values of `x` while the others settle.
pub fn converge_masked(
    plant: &NonlinearPlant,
    x: &[f64],
    controls: &Controls,
    env: &Environment,
    opts: &PeriodicOptions,
    frozen: &[bool],
    with_reports: bool,
) -> PeriodicSolution {
    let mut x = x.to_vec();
    plant.set_actuator_positions(&mut x, controls);
    let mask = frozen;
    let mut rk = Rk4::new(x.len());
    let omega = plant.drivetrain_state(&x).rotor_speed_rad_s.max(1.0);
    let steps_per_rev = ((2.0 * PI / omega) / opts.dt_s).round().max(8.0) as usize;
    // Make one revolution an integer number of steps.
    let dt = 2.0 * PI / omega / steps_per_rev as f64;
    let balance_drivetrain = |x: &mut Vec<f64>| {
        if !opts.balance_drivetrain {
            return;
        }
        let mut dx = vec![0.0; x.len()];
        let mut r = Report::default();
        plant.evaluate(x, controls, env, &mut dx, Some(&mut r));
        let omega = plant.drivetrain_state(x).rotor_speed_rad_s;
        let balanced = plant
            .aircraft
            .drivetrain
            .trimmed_state(omega, r.drivetrain.load_torque_n_m);
        plant.set_drivetrain_state(x, &balanced);
    };
    for _ in 0..opts.settle_revolutions {
        balance_drivetrain(&mut x);
        for _ in 0..steps_per_rev {
            rk.step_masked(plant, &mut x, controls, env, dt, mask);
        }
    }
    balance_drivetrain(&mut x);
    let flap_ranges: Vec<(usize, usize)> = plant
        .aircraft
        .rotors
        .iter()
        .zip(&plant.layout.rotors)
        .map(|(r, &s)| (s, s + r.blades))
        .collect();
    let before: Vec<f64> = flap_ranges
        .iter()
        .flat_map(|&(a, b)| x[a..b].to_vec())
        .collect();
    let mut mean = vec![0.0; x.len()];
    let mut dx = vec![0.0; x.len()];
    let mut reports = Vec::new();
    for _ in 0..steps_per_rev {
        rk.step_masked(plant, &mut x, controls, env, dt, mask);
        if with_reports {
            let mut r = Report::default();
            plant.evaluate(&x, controls, env, &mut dx, Some(&mut r));
            reports.push(r);
        } else {
            plant.derivative(&x, controls, env, &mut dx);
        }
        for (m, d) in mean.iter_mut().zip(&dx) {
            *m += d / steps_per_rev as f64;
        }
    }
    let after: Vec<f64> = flap_ranges
        .iter()
        .flat_map(|&(a, b)| x[a..b].to_vec())
        .collect();
    let flap_repeat_error_rad = before
        .iter()
        .zip(&after)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    PeriodicSolution {
        state: x,
        mean_derivative: mean,
        reports,
        flap_repeat_error_rad,
    }
}
