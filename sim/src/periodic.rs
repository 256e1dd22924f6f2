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
use crate::integrator::{Rk4, zero_frozen};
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
    Revolutions::new(plant, x, controls, env, opts, frozen).converge(with_reports)
}

/// The integration of one periodic solution, revolution by revolution.
struct Revolutions<'a> {
    plant: &'a NonlinearPlant,
    controls: &'a Controls,
    env: &'a Environment,
    opts: &'a PeriodicOptions,
    frozen: &'a [bool],
    x: Vec<f64>,
    rk: Rk4,
    steps_per_rev: usize,
    dt_s: f64,
    /// The flap angles of every rotor in the state.
    flap_ranges: Vec<std::ops::Range<usize>>,
}

impl<'a> Revolutions<'a> {
    fn new(
        plant: &'a NonlinearPlant,
        x: &[f64],
        controls: &'a Controls,
        env: &'a Environment,
        opts: &'a PeriodicOptions,
        frozen: &'a [bool],
    ) -> Self {
        let mut x = x.to_vec();
        plant.set_actuator_positions(&mut x, controls);
        let rk = Rk4::new(x.len());
        let omega = plant.drivetrain_state(&x).rotor_speed_rad_s.max(1.0);
        let steps_per_rev = ((2.0 * PI / omega) / opts.dt_s).round().max(8.0) as usize;
        // Make one revolution an integer number of steps.
        let dt_s = 2.0 * PI / omega / steps_per_rev as f64;
        let flap_ranges = plant
            .aircraft
            .rotors
            .iter()
            .zip(&plant.layout.rotors)
            .map(|(r, &s)| {
                let flap = r.flap_states();
                s + flap.start..s + flap.end
            })
            .collect();
        Self {
            plant,
            controls,
            env,
            opts,
            frozen,
            x,
            rk,
            steps_per_rev,
            dt_s,
            flap_ranges,
        }
    }

    /// Resets engine torque and governor to balance the load (see the module documentation).
    fn balance_drivetrain(&mut self) {
        if !self.opts.balance_drivetrain {
            return;
        }
        let plant = self.plant;
        let mut dx = vec![0.0; self.x.len()];
        let mut r = Report::default();
        plant.evaluate(&self.x, self.controls, self.env, &mut dx, Some(&mut r));
        let omega = plant.drivetrain_state(&self.x).rotor_speed_rad_s;
        let balanced = plant
            .aircraft
            .drivetrain
            .trimmed_state(omega, r.drivetrain.load_torque_n_m);
        plant.set_drivetrain_state(&mut self.x, &balanced);
    }

    /// One revolution, unaveraged.
    fn settle(&mut self) {
        self.balance_drivetrain();
        let (plant, controls, env, frozen) = (self.plant, self.controls, self.env, self.frozen);
        for _ in 0..self.steps_per_rev {
            self.rk
                .step_masked(plant, &mut self.x, controls, env, self.dt_s, frozen);
        }
    }

    fn flaps(&self) -> Vec<f64> {
        self.flap_ranges
            .iter()
            .flat_map(|r| self.x[r.clone()].to_vec())
            .collect()
    }

    /// One revolution averaging ẋ at the end of every step: the mean, the reports (when
    /// asked for) and the flap repeat error. Without reports the derivative at the end of a
    /// step is the next step's first stage, taken from it rather than evaluated again.
    fn average(&mut self, with_reports: bool) -> (Vec<f64>, Vec<Report>, f64) {
        self.balance_drivetrain();
        let (plant, controls, env, frozen) = (self.plant, self.controls, self.env, self.frozen);
        let n = self.x.len();
        let steps = self.steps_per_rev;
        let before = self.flaps();
        let mut mean = vec![0.0; n];
        let mut dx = vec![0.0; n];
        let mut reports = Vec::new();
        let add = |mean: &mut Vec<f64>, d: &[f64]| {
            for (m, d) in mean.iter_mut().zip(d) {
                *m += d / steps as f64;
            }
        };
        if with_reports {
            for _ in 0..steps {
                self.rk
                    .step_masked(plant, &mut self.x, controls, env, self.dt_s, frozen);
                let mut r = Report::default();
                plant.evaluate(&self.x, controls, env, &mut dx, Some(&mut r));
                reports.push(r);
                add(&mut mean, &dx);
            }
        } else {
            // ẋ at the start of the current step (unmasked), recorded by its first stage.
            let mut start = vec![0.0; n];
            for s in 0..steps {
                let mut stage = 0;
                self.rk.step_with(
                    |x, d| {
                        plant.derivative(x, controls, env, d);
                        if stage == 0 {
                            start.copy_from_slice(d);
                        }
                        stage += 1;
                        zero_frozen(d, frozen);
                    },
                    &mut self.x,
                    self.dt_s,
                );
                if s > 0 {
                    add(&mut mean, &start);
                }
            }
            plant.derivative(&self.x, controls, env, &mut dx);
            add(&mut mean, &dx);
        }
        let flap_repeat_error_rad = before
            .iter()
            .zip(&self.flaps())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        (mean, reports, flap_repeat_error_rad)
    }

    /// [`PeriodicOptions::settle_revolutions`] revolutions and the averaging one.
    fn converge(mut self, with_reports: bool) -> PeriodicSolution {
        for _ in 0..self.opts.settle_revolutions {
            self.settle();
        }
        let (mean_derivative, reports, flap_repeat_error_rad) = self.average(with_reports);
        PeriodicSolution {
            state: self.x,
            mean_derivative,
            reports,
            flap_repeat_error_rad,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aircraft::Aircraft;
    use crate::nonlinear::evaluations;
    use crate::rigid_body::RigidBodyState;

    /// The averaging revolution takes ẋ at the end of each step from the next step's first
    /// stage: the same numbers as evaluating it again, one evaluation per step fewer.
    #[test]
    fn the_mean_reuses_the_first_stages_bit_for_bit() {
        let plant = NonlinearPlant::new(Aircraft::default_aircraft());
        let env = Environment::free_air();
        let controls = Controls {
            theta0_rad: 0.3,
            b1_rad: 0.01,
            pa_rad: 0.1,
            pd_rad: 0.05,
            ..Default::default()
        };
        let mut rb = RigidBodyState::default();
        rb.vel_body.x = 30.0;
        let x0 = plant.initial_state(&rb, &controls, &env);
        let opts = PeriodicOptions {
            settle_revolutions: 1,
            balance_drivetrain: false,
            ..Default::default()
        };
        let frozen = frozen_mask(&plant);
        let before = evaluations();
        let sol = converge(&plant, &x0, &controls, &env, &opts, false);
        let cost = evaluations() - before;
        // Each step's derivative evaluated again after it.
        let mut x = x0.clone();
        let mut rk = Rk4::new(x.len());
        let omega = plant.drivetrain_state(&x).rotor_speed_rad_s;
        let steps = ((2.0 * PI / omega) / opts.dt_s).round() as usize;
        let dt = 2.0 * PI / omega / steps as f64;
        for _ in 0..steps {
            rk.step_masked(&plant, &mut x, &controls, &env, dt, &frozen);
        }
        let mut mean = vec![0.0; x.len()];
        let mut dx = vec![0.0; x.len()];
        for _ in 0..steps {
            rk.step_masked(&plant, &mut x, &controls, &env, dt, &frozen);
            plant.derivative(&x, &controls, &env, &mut dx);
            for (m, d) in mean.iter_mut().zip(&dx) {
                *m += d / steps as f64;
            }
        }
        assert_eq!(sol.state, x);
        assert_eq!(sol.mean_derivative, mean);
        assert_eq!(cost as usize, 2 * 4 * steps + 1);
        // With reports: the same mean.
        let with = converge(&plant, &x0, &controls, &env, &opts, true);
        assert_eq!(with.mean_derivative, mean);
        assert_eq!(with.reports.len(), steps);
    }
}
