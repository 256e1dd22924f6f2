//! The plant interface shared by the nonlinear model and the LPV model: a state vector, its
//! time derivative as a pure function of state, commands and environment, and what a runner
//! needs of a plant (rigid-body state and actuator positions read and written, scheduling
//! parameters, a state at rest and a level trim to start from, the measured power, its step,
//! and the equations it holds over one step).
//!
//! The plant is the equations of motion only; how they are integrated is a propagator's
//! ([`crate::integrator::Propagator`], RK4 with its scratch buffers): a runner calls
//! `propagator.step(&plant, ...)`, which takes the plant's equations for the step
//! ([`Plant::step_equations`]: by default the exact [`Plant::derivative`], the LPV plant's
//! with ρ and its interpolated tables held and its stiff rotor diagonal named) and integrates
//! them over the step the runner chose ([`Plant::step_s`] of the state).
//!
//! Generic over the plant (written once against this trait, flying either plant through one
//! `dyn Plant`): the propagators, the flight runner with its scenarios and the MAVLink vehicle,
//! the bench's LPV timing and the doublets of `lpv check`. Not generic (they take the
//! [`crate::nonlinear::NonlinearPlant`], whose rotor orbit and drivetrain they balance or
//! differentiate): trim ([`crate::trim`]), the periodic solution ([`crate::periodic`]),
//! linearisation ([`crate::linearize`]), the flap model ([`crate::flap_model`]), the point
//! models ([`crate::point_model`]) and the LPV build; the nonlinear bench. The LPV plant has
//! its trims from its tables ([`crate::lpv_plant::LpvPlant::trim_at`]) and its Jacobian from
//! [`crate::lpv_plant::point_derivative`].

use crate::controls::Controls;
use crate::failures::Failures;
use crate::integrator::{Equations, Exact};
use crate::rigid_body::RigidBodyState;
use nalgebra::Vector3;

/// What the world supplies to the plant at one instant (held constant over a step), and the
/// failures done to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Environment {
    /// Steady wind: velocity of the air mass in NED (m/s).
    pub wind_ned: Vector3<f64>,
    /// Turbulence velocity along body axes (m/s).
    pub gust_body: Vector3<f64>,
    /// NED down coordinate of the (flat) ground plane (m); 0 puts it at the origin.
    pub ground_down_m: f64,
    /// Geometric altitude of the NED origin above mean sea level (m).
    pub origin_altitude_m: f64,
    /// ISA temperature offset (K).
    pub temperature_offset_k: f64,
    /// When set, the governor holds this rotor speed instead of its airspeed schedule (rad/s).
    pub rotor_speed_reference_rad_s: Option<f64>,
    /// Failures injected into the aircraft ([`Failures::NONE`]: healthy).
    pub failures: Failures,
}

impl Default for Environment {
    fn default() -> Self {
        Self {
            wind_ned: Vector3::zeros(),
            gust_body: Vector3::zeros(),
            ground_down_m: 0.0,
            origin_altitude_m: 0.0,
            temperature_offset_k: 0.0,
            rotor_speed_reference_rad_s: None,
            failures: Failures::NONE,
        }
    }
}

impl Environment {
    /// Environment far above the ground (for trim and linearisation).
    pub fn free_air() -> Self {
        Self {
            ground_down_m: 1e9,
            ..Self::default()
        }
    }

    /// Wind velocity (steady and gust) in body axes for an attitude.
    pub fn wind_body(&self, rb: &RigidBodyState) -> Vector3<f64> {
        rb.ned_from_body.inverse_transform_vector(&self.wind_ned) + self.gust_body
    }
}

/// The scheduling parameters ρ = [V, Ω] of the paper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    /// The scheduling speed V of [`crate::schedule`] (m/s): horizontal air speed along the
    /// heading, negative backwards.
    pub airspeed_m_s: f64,
    /// Main-rotor speed (rad/s): each plant's (see [`crate::schedule`]).
    pub rotor_speed_rad_s: f64,
}

/// Why a plant has no level trim at a speed (the nonlinear plant's trim did not converge, the
/// LPV plant's speed is outside its grid).
pub type TrimFailure = Box<dyn std::error::Error + Send + Sync + 'static>;

/// A flight-dynamics plant.
pub trait Plant {
    /// Length of the state vector.
    fn state_len(&self) -> usize;
    /// Name of every state, with its unit (`u_m_s`, `beta_3_rad`).
    fn state_names(&self) -> Vec<String>;
    /// Writes ẋ = f(x, u, env) into `dx`. Pure: no hidden state.
    fn derivative(&self, x: &[f64], u: &Controls, env: &Environment, dx: &mut [f64]);
    /// The rigid-body part of a state (by default its first
    /// [`crate::rigid_body::RIGID_BODY_STATES`], in the ranges of [`crate::rigid_body`], as
    /// both plants keep it).
    fn rigid_body(&self, x: &[f64]) -> RigidBodyState {
        RigidBodyState::from_slice(x)
    }
    /// Overwrites the rigid-body part of a state (by default its first
    /// [`crate::rigid_body::RIGID_BODY_STATES`]).
    fn set_rigid_body(&self, x: &mut [f64], rb: &RigidBodyState) {
        rb.write(x);
    }
    /// Actuator positions (the controls actually applied) of a state.
    fn actuator_positions(&self, x: &[f64]) -> Controls;
    /// Overwrites the actuator positions of a state (rad).
    fn set_actuator_positions(&self, x: &mut [f64], controls: &Controls);
    /// A state with rigid body `rb`, actuators at `controls`, and the plant's other states
    /// where it starts them in `env` (see each plant).
    fn initial_state(
        &self,
        rb: &RigidBodyState,
        controls: &Controls,
        env: &Environment,
    ) -> Vec<f64>;
    /// Trimmed level flight north at `airspeed_m_s` in still air, at the NED origin, on the
    /// rotor-speed schedule, and its controls.
    fn level_trim(&self, airspeed_m_s: f64) -> Result<(Vec<f64>, Controls), TrimFailure>;
    /// Engine power over its maximum of a state (fraction); None for a plant without a
    /// drivetrain.
    fn power_fraction(&self, x: &[f64]) -> Option<f64>;
    /// Scheduling parameters of a state: V by [`crate::schedule::of_state`], Ω the plant's.
    fn schedule(&self, x: &[f64], env: &Environment) -> Schedule;
    /// The largest fixed RK4 step (s) that integrates this plant accurately from this state:
    /// its fastest dynamics there (blade azimuth, gear contact) set it.
    fn step_s(&self, x: &[f64], env: &Environment) -> f64;
    /// Why this plant cannot fly `failures`, if it cannot: a plant models only the failures
    /// its equations hold (the default: every one).
    fn unmodelled_failure(&self, failures: &Failures) -> Option<&'static str> {
        let _ = failures;
        None
    }
    /// The equations of motion over one step of `dt_s` (s) from `x`, commands and environment
    /// held, handed with `x` to `propagate` (from a propagator's
    /// [`crate::integrator::Propagator::step`], which integrates them). By default
    /// [`Plant::derivative`] itself ([`Exact`]); a plant may also hold its slowly varying data
    /// over the step and name a stiff diagonal (the LPV plant holds ρ and its interpolated
    /// tables). A plant whose equations are not defined at `x` (a diverged state) may set `x`
    /// to NaN instead of calling `propagate`.
    fn step_equations(
        &self,
        x: &mut [f64],
        u: &Controls,
        env: &Environment,
        dt_s: f64,
        propagate: &mut dyn FnMut(&dyn Equations, &mut [f64]),
    ) {
        let _ = dt_s;
        propagate(
            &Exact {
                plant: self,
                u,
                env,
            },
            x,
        );
    }
}
