//! The quasi-LPV plant: the tabulated LPV model ([`LpvModel`]) flown as a [`Plant`] with the
//! same rigid-body state, actuators and ground contact as the nonlinear plant, so that every
//! user of a plant (integrator, runner, bench) can fly either.
//!
//! # State vector
//! `[ rigid body (13): NED position, body velocity, quaternion, rates | actuator positions (6) ]`,
//! then, when the model has flap tables, `[ β0, β1c, β1s (rad), β̇0, β̇1c, β̇1s (rad/s) ]` of the
//! main rotor in multiblade coordinates and its inflow λ0, λ1s, λ1c, whose rows come from the
//! 18-state tables as the body
//! accelerations do (their trim is the orbit's mean; they carry the body–flap coupling).
//! Ω is not a state: it is a scheduling parameter, the environment's rotor-speed reference when
//! set, else the aircraft's governor schedule at the true airspeed (as the nonlinear plant's
//! governor reads it).
//!
//! # Stitching form
//! The body accelerations are those of the point models, ẋ = A(ρ)(x − X0(ρ)) + B(ρ)(u − U0(ρ)),
//! but with the gravity and kinematic terms taken out of the tables and computed exactly, as in
//! the model-stitching architecture of Tobias & Tischler (“A Model Stitching Architecture for
//! Continuous Full Flight-Envelope Simulation of Fixed-Wing Aircraft and Rotorcraft from
//! Discrete Point Linear Models”, US Army AMRDEC SR-16-001, 2016; the terms and their Jacobian
//! are in [`crate::stitching`], shared with the builder). For the translational rows
//! g(x) = [−g sin θ − (qw − rv), g cos θ sin φ − (ru − pw), g cos θ cos φ − (pv − qu)]; at build
//! time its Jacobian G(X0) is subtracted from every node's A, and at run time
//!
//! - u̇, v̇, ẇ = (A − G)(x − X0) + B(u − U0) + g(x) − g(X0), with g(x) from the quaternion
//!   (exact at any attitude) and the earth-relative velocity,
//! - ṗ, q̇, ṙ = A(x − X0) + B(u − U0),
//!
//! which is zero at (X0, U0): the trim's force balance (aerodynamic forces = −m g(X0)) is
//! implied, not tabulated noise. In x − X0 the velocities are air-relative (wind and gust
//! enter there). The attitude is not perturbed either: in free air the loads do not depend on
//! φ, θ or ψ but through gravity, so the tables' attitude columns are G(X0)'s
//! ([`crate::stitching::attitude_columns`]; the build writes them so, a file where they differ
//! is refused) and the plant needs no Euler angles; any heading flies the same. Position and quaternion
//! kinematics are exact ([`rigid_body::kinematics`]); gear loads ([`ground::gear_loads`]) are
//! added divided by mass and inertia; actuators are those of the aircraft. Outside the grid the
//! tables are clamped ([`LpvPlant::outside`] says when).
//!
//! # Integration
//! [`Plant::step_equations`] holds ρ and the tables interpolated there over each RK4 step (10 ms in
//! the air, the control period, or shorter, see [`AIR_STEP_S`]), so that the weighted sum of
//! the nodes, most of a derivative's cost, is made once a step instead of at each of its four
//! stages; the attitude, gravity and kinematics still follow every stage. The scheduling thus
//! lags the state by at most one step: from 25 m/s accelerating by 1.8 m/s in 3 s the held
//! tables end 0.3 % of that change (5.8 mm/s) from RK4 with ρ following every stage, and the
//! `lpv check` doublets are the same to the 0.1 % printed. A rotor row whose diagonal entry
//! decays faster than RK4 at the step can follow (h d < −[`EXPONENTIAL_MIN_DECAY`]; above
//! ≈ 30 m/s the inflow's λ1s, whose Pitt–Peters gain vanishes as the wake flattens) takes the
//! exponential step (ETDRK4), exact on that decay: the step stays 10 ms at 68 m/s, where RK4
//! needed 5 ms, and a doublet there follows one flown at 0.5 ms within 3e-4 of its peak (at
//! hover RK4 at 10 ms is within 3e-3, mostly the lag of ρ). [`Plant::derivative`] itself is the
//! exact function (ρ from its state) that linearisation and the checks differentiate.
//!
//! ρ = [V, Ω] with V the scheduling speed of [`crate::schedule`] (the horizontal air speed
//! along the heading; negative airspeeds fly backwards), Ω as above.

mod form;
mod tables;

pub use form::Form;

use crate::aircraft::Aircraft;
use crate::controls::Controls;
use crate::failures::{EngineFailure, Failures};
use crate::flap_model;
use crate::ground::{self, GROUND_STEP_S};
use crate::integrator::Equations;
use crate::loads::Loads;
use crate::lpv::{EdgePolicy, INPUTS, LpvModel, STATES};
use crate::plant::{Environment, Plant, Schedule, TrimFailure};
use crate::point_state::PointState;
use crate::rigid_body::{self, RIGID_BODY_STATES, RigidBodyState, STANDARD_GRAVITY_M_S2};
use crate::stitching::{ATTITUDE, gravity_kinematic};
use nalgebra::{DMatrix, SVector, Vector3};
use tables::{Interpolated, PlantNode, columns, fastest_mode, flown_tables, trim_len};

/// Index of the first actuator position in the state.
pub const ACTUATORS: usize = RIGID_BODY_STATES;
/// Length of the LPV plant's state.
pub const STATE_LEN: usize = RIGID_BODY_STATES + Controls::COUNT;
/// The actuator positions in the state, in the order of [`Controls::to_array`] (rad).
pub const ACTUATOR_POSITIONS: std::ops::Range<usize> = ACTUATORS..STATE_LEN;

/// Longest integration step in the air (s), the autopilot's control period: the actuators
/// (τ = 0.05 s) and the body modes leave RK4 accurate there. A rotor state whose own decay is
/// faster than RK4 can follow (the inflow harmonic λ1s at speed, ≈ −400 1/s at 68 m/s; see
/// [`EXPONENTIAL_MIN_DECAY`]) is integrated exactly ([`crate::integrator::Rk4::step_exponential`]); a node whose
/// other modes are faster gets a shorter step, [`STABLE_LAMBDA_H`] / |λ|max (none on the default
/// grid).
pub const AIR_STEP_S: f64 = 0.01;
/// |λ| h kept by the step of a node's fastest mode: within RK4's stability bound (2.78 on the
/// real axis, 2.83 on the imaginary) with margin for its accuracy.
pub const STABLE_LAMBDA_H: f64 = 2.0;
/// −h d beyond which a rotor state's own decay d (its diagonal entry of A, d < 0) is
/// integrated exactly ([`crate::integrator::Rk4::step_exponential`]) rather than by RK4.
pub const EXPONENTIAL_MIN_DECAY: f64 = 1.0;

/// Point states of the flap tables: the nine body states, β0, β1c, β1s with their rates, and the
/// inflow λ0, λ1s, λ1c.
pub const FLAP_POINT_STATES: usize = flap_model::STATES;
/// Index of β0 in the state of a plant with flap (the nine rotor states follow the actuators).
pub const FLAP: usize = STATE_LEN;

/// The qLPV plant.
#[derive(Debug, Clone)]
pub struct LpvPlant {
    pub model: LpvModel,
    pub aircraft: Aircraft,
    nodes: Vec<PlantNode>,
    /// The tables the plant flies: with flap when the model has them.
    form: Form,
    /// Inverse of the whole aircraft's body inertia, blades at rest (1/(kg m²)), and its
    /// total mass (kg), for the gear reaction.
    inverse_inertia: nalgebra::Matrix3<f64>,
    total_mass_kg: f64,
    /// Distance of the farthest gear contact point from the CG (m).
    gear_reach_m: f64,
    /// Per node, the air step its fastest mode allows (s).
    node_step_s: Vec<f64>,
}

impl LpvPlant {
    /// The plant of a model for an aircraft (its mass, gear, actuators and governor schedule).
    pub fn new(model: LpvModel, aircraft: Aircraft) -> Self {
        let form = Form::of(model.has_flap());
        let nodes = model
            .nodes
            .iter()
            .map(|n| PlantNode::new(n, form))
            .collect();
        let node_step_s = model
            .nodes
            .iter()
            .map(|node| {
                let (_, a, _) = flown_tables(node, form);
                (STABLE_LAMBDA_H / fastest_mode(&a, true)).min(AIR_STEP_S)
            })
            .collect();
        let rigid = aircraft.rigid_mass_at_rest();
        let inverse_inertia = rigid
            .inertia_body
            .try_inverse()
            .unwrap_or_else(nalgebra::Matrix3::zeros);
        let gear_reach_m = aircraft
            .gear
            .iter()
            .map(|leg| leg.contact_body.norm())
            .fold(0.0, f64::max);
        Self {
            model,
            aircraft,
            nodes,
            form,
            inverse_inertia,
            total_mass_kg: rigid.mass_kg,
            gear_reach_m,
            node_step_s,
        }
    }

    /// The scheduling parameters of a state: V of [`crate::schedule`], Ω the reference (or
    /// the governor's schedule at the true airspeed, as the nonlinear plant's governor).
    pub fn schedule_of(&self, x: &[f64], env: &Environment) -> Schedule {
        let rb = RigidBodyState::from_slice(x);
        let true_airspeed_m_s = (rb.vel_body - env.wind_body(&rb)).norm();
        Schedule {
            airspeed_m_s: crate::schedule::of_state(&rb, env),
            rotor_speed_rad_s: env
                .rotor_speed_reference_rad_s
                .unwrap_or_else(|| self.aircraft.drivetrain.reference_rad_s(true_airspeed_m_s)),
        }
    }

    /// Whether the state's ρ lies outside the grid (the tables are then clamped).
    pub fn outside(&self, x: &[f64], env: &Environment) -> bool {
        let s = self.schedule_of(x, env);
        self.model
            .weights(s.airspeed_m_s, s.rotor_speed_rad_s, EdgePolicy::Clamp)
            .map(|w| w.outside)
            .unwrap_or(true)
    }

    /// The derivative at a given ρ (instead of the state's own): the plant's equations with
    /// the scheduling frozen, for linearisation about a node.
    pub fn derivative_at(
        &self,
        x: &[f64],
        u: &Controls,
        env: &Environment,
        rho: &Schedule,
        dx: &mut [f64],
    ) {
        let mut node = Interpolated::new();
        if self.interpolate_into(rho, &mut node) {
            self.derivative_from(x, u, env, &node, dx);
        } else {
            dx.fill(f64::NAN);
        }
    }

    /// Writes the node data (X0, U0 and the used rows of A − G and B, as [`PlantNode`])
    /// interpolated at ρ, and g(X0), into `out`; false for a non-finite ρ (a diverged state).
    fn interpolate_into(&self, rho: &Schedule, out: &mut Interpolated) -> bool {
        let Ok(w) = self
            .model
            .weights(rho.airspeed_m_s, rho.rotor_speed_rad_s, EdgePolicy::Clamp)
        else {
            return false;
        };
        // The matrices: Σ w_k·node_k over the nodes of nonzero weight (one at a node, two along
        // an edge; `out` starts at zero); the trim by the model's trim interpolation (Hermite
        // in V with slopes).
        let len = self.nodes[0].data.len();
        let trim = trim_len(self.point_states());
        let matrices = trim..len - 2 * trim;
        let sum = &mut out.data[..len - 2 * trim];
        for &(k, wk) in w.nodes.iter().filter(|(_, wk)| *wk != 0.0) {
            for (s, v) in sum[matrices.clone()]
                .iter_mut()
                .zip(&self.nodes[k].data[matrices.clone()])
            {
                *s += wk * v;
            }
        }
        let data = |k: usize| &self.nodes[k].data[..];
        self.model.interpolate_trim(
            &w,
            |k| &data(k)[..trim],
            |k, above| {
                let at = if above { len - 2 * trim } else { len - trim };
                &data(k)[at..at + trim]
            },
            &mut sum[..trim],
        );
        out.g0 = gravity_kinematic(&SVector::from_column_slice(&sum[..STATES]));
        true
    }

    /// The derivative of state `x` with the node data `interpolated` (from
    /// [`LpvPlant::interpolate_into`]).
    fn derivative_from(
        &self,
        x: &[f64],
        u: &Controls,
        env: &Environment,
        interpolated: &Interpolated,
        dx: &mut [f64],
    ) {
        let rb = RigidBodyState::from_slice(x);
        let vel_air = rb.vel_body - env.wind_body(&rb);
        let node = &interpolated.data[..];
        let gravity = rb.gravity_body(STANDARD_GRAVITY_M_S2);
        let act = self.actuator_positions(x);
        let n = self.point_states();
        let w = rb.omega_body;
        // The perturbation of the kept columns: the attitude's are zero in A − G (see
        // `attitude_columns`), so the attitude needs no Euler angles.
        let body = [vel_air.x, vel_air.y, vel_air.z, w.x, w.y, w.z];
        let mut dz = [0.0; columns(FLAP_POINT_STATES)];
        for i in 0..ATTITUDE.start {
            dz[i] = body[i] - node[i];
        }
        for i in STATES..n {
            dz[columns(i)] = x[FLAP + i - STATES] - node[i];
        }
        let act = act.to_array();
        let mut du = [0.0; INPUTS];
        for i in 0..INPUTS {
            du[i] = act[i] - node[n + i];
        }
        let acc = self.form.tabulated(node, &dz, &du);

        let exact = gravity - w.cross(&rb.vel_body);
        // No leg reaches the ground from higher than the farthest contact point.
        let gear = if env.ground_down_m - rb.pos_ned.z > self.gear_reach_m {
            Loads::default()
        } else {
            ground::gear_loads(
                &self.aircraft.gear,
                &rb.pos_ned,
                &rb.ned_from_body,
                &rb.vel_body,
                &w,
                env.ground_down_m,
            )
            .0
        };
        let v_dot = Vector3::new(acc[0], acc[1], acc[2]) + exact - interpolated.g0
            + gear.force_body / self.total_mass_kg;
        let w_dot = Vector3::new(acc[3], acc[4], acc[5]) + self.inverse_inertia * gear.moment_body;

        rigid_body::kinematics(x, &rb, dx);
        rigid_body::write_accelerations(&v_dot, &w_dot, dx);
        let act_dot = self.aircraft.actuators.derivative(
            &Controls::from_array(act),
            u,
            &env.failures.actuators,
        );
        dx[ACTUATOR_POSITIONS].copy_from_slice(&act_dot.to_array());
        self.form.rotor_derivative(x, &acc, dx);
    }

    /// Point states of the tables the plant flies: 9, or 18 with flap.
    pub fn point_states(&self) -> usize {
        self.form.point_states()
    }

    /// The tables the plant flies.
    pub fn form(&self) -> Form {
        self.form
    }

    /// The point model the plant flies at node `k`: trim state, A and B (9 or 18 states).
    pub fn node_tables(&self, k: usize) -> (Vec<f64>, DMatrix<f64>, DMatrix<f64>) {
        flown_tables(&self.model.nodes[k], self.form)
    }

    /// Sets the flap states of `x` (when the plant has them) to their trim at ρ.
    pub fn set_flap_trim(&self, x: &mut [f64], rho: &Schedule) {
        if self.form == Form::Body {
            return;
        }
        if let Ok(w) =
            self.model
                .weights(rho.airspeed_m_s, rho.rotor_speed_rad_s, EdgePolicy::Clamp)
        {
            let flap = |k: usize| self.model.nodes[k].flap.as_ref();
            self.model.interpolate_trim(
                &w,
                |k| flap(k).map_or(&[], |f| f.x0.as_slice()),
                |k, above| {
                    flap(k)
                        .and_then(|f| f.x0_per_m_s.as_ref())
                        .map_or(&[], |s| s.side(above))
                },
                &mut x[FLAP..FLAP + flap_model::ROTOR_STATES],
            );
        }
    }

    /// The state flying point state `z` (the nine body states [u, v, w, p, q, r, φ, θ, ψ],
    /// air-relative velocity in still air, then with flap the nine rotor states; rotor states not
    /// given are set to their trim at ρ) with actuators at `controls`, at the NED origin.
    pub fn state_from_point(&self, z: &[f64], controls: &Controls, rho: &Schedule) -> Vec<f64> {
        let mut x = self.body_state_from_point(z, controls);
        self.set_rotor_from_point(&mut x, z, rho);
        x
    }

    /// The state at the model's trim at ρ (interpolated, rotor states at their trim, at the
    /// NED origin) and the trim controls.
    pub fn trim_at(
        &self,
        rho: &Schedule,
        policy: EdgePolicy,
    ) -> Result<(Vec<f64>, Controls), crate::lpv::LpvError> {
        let i = self
            .model
            .interpolate(rho.airspeed_m_s, rho.rotor_speed_rad_s, policy)?;
        let controls = Controls::from_array(i.u0.into());
        Ok((
            self.state_from_point(i.x0.as_slice(), &controls, rho),
            controls,
        ))
    }

    /// [`LpvPlant::state_from_point`] without the rotor states (left at zero).
    fn body_state_from_point(&self, z: &[f64], controls: &Controls) -> Vec<f64> {
        let mut x = vec![0.0; self.state_len()];
        let mut rb = RigidBodyState::default();
        PointState::from_slice(z).apply_to(&mut rb);
        rb.write(&mut x);
        self.set_actuator_positions(&mut x, controls);
        x
    }

    /// The rotor states of `x`: those of `z` when it has them, else their trim at ρ.
    fn set_rotor_from_point(&self, x: &mut [f64], z: &[f64], rho: &Schedule) {
        let n = self.form.point_states();
        if z.len() >= n {
            x[FLAP..FLAP + self.form.rotor_states()].copy_from_slice(&z[STATES..n]);
        } else {
            self.set_flap_trim(x, rho);
        }
    }
}

impl Plant for LpvPlant {
    fn state_len(&self) -> usize {
        self.form.state_len()
    }

    fn state_names(&self) -> Vec<String> {
        let mut n: Vec<String> = [
            "north_m", "east_m", "down_m", "u_m_s", "v_m_s", "w_m_s", "q_w", "q_x", "q_y", "q_z",
            "p_rad_s", "q_rad_s", "r_rad_s",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        n.extend(Controls::NAMES.iter().map(|c| format!("{c}_position_rad")));
        n.extend(
            flap_model::ROTOR_STATE_NAMES[..self.form.rotor_states()]
                .iter()
                .map(|s| s.to_string()),
        );
        n
    }

    fn derivative(&self, x: &[f64], u: &Controls, env: &Environment, dx: &mut [f64]) {
        self.derivative_at(x, u, env, &self.schedule_of(x, env), dx);
    }

    fn actuator_positions(&self, x: &[f64]) -> Controls {
        Controls::from_slice(&x[ACTUATOR_POSITIONS])
    }

    fn set_actuator_positions(&self, x: &mut [f64], controls: &Controls) {
        x[ACTUATOR_POSITIONS].copy_from_slice(&controls.to_array());
    }

    /// The rotor states (with flap) at their trim at the state's ρ: they settle at the
    /// controls at once.
    fn initial_state(
        &self,
        rb: &RigidBodyState,
        controls: &Controls,
        env: &Environment,
    ) -> Vec<f64> {
        let mut x = vec![0.0; self.state_len()];
        rb.write(&mut x);
        self.set_actuator_positions(&mut x, controls);
        let rho = self.schedule_of(&x, env);
        self.set_flap_trim(&mut x, &rho);
        x
    }

    /// The interpolated trim ([`LpvPlant::trim_at`]) at the governor's rotor speed for the
    /// airspeed; refused outside the grid.
    fn level_trim(&self, airspeed_m_s: f64) -> Result<(Vec<f64>, Controls), TrimFailure> {
        let rho = Schedule {
            airspeed_m_s,
            rotor_speed_rad_s: self.aircraft.drivetrain.reference_rad_s(airspeed_m_s),
        };
        Ok(self.trim_at(&rho, EdgePolicy::Refuse)?)
    }

    /// None: the LPV model has no drivetrain states.
    fn power_fraction(&self, _x: &[f64]) -> Option<f64> {
        None
    }

    fn schedule(&self, x: &[f64], env: &Environment) -> Schedule {
        self.schedule_of(x, env)
    }

    /// The LPV plant holds the rotor speed at its scheduled value and has no propeller of its
    /// own (their loads are in the tables): it flies actuator faults only.
    fn unmodelled_failure(&self, failures: &Failures) -> Option<&'static str> {
        if failures.engine != EngineFailure::None {
            Some(
                "the LPV plant has no engine or rotor-speed dynamics: fly engine failures on the nonlinear plant",
            )
        } else if failures.lost_propellers != 0 {
            Some(
                "the LPV plant's propeller loads are tabulated, not modelled: fly a lost propeller on the nonlinear plant",
            )
        } else {
            None
        }
    }

    fn step_s(&self, x: &[f64], env: &Environment) -> f64 {
        let rb = RigidBodyState::from_slice(x);
        if ground::near_ground(&self.aircraft.gear, &rb, env.ground_down_m) {
            return GROUND_STEP_S;
        }
        // The shortest step of the nodes interpolated at this ρ.
        let rho = self.schedule_of(x, env);
        match self
            .model
            .weights(rho.airspeed_m_s, rho.rotor_speed_rad_s, EdgePolicy::Clamp)
        {
            Ok(w) => w
                .nodes
                .iter()
                .filter(|(_, wk)| *wk != 0.0)
                .map(|&(k, _)| self.node_step_s[k])
                .fold(AIR_STEP_S, f64::min),
            Err(_) => GROUND_STEP_S,
        }
    }

    /// ρ and the interpolated tables held at the step's start ([`Held`]): the scheduling
    /// follows the state step by step (10 ms in the air), the tables are summed once a step
    /// instead of at each of its four stages. A non-finite ρ (a diverged state) sets `x` to NaN.
    fn step_equations(
        &self,
        x: &mut [f64],
        u: &Controls,
        env: &Environment,
        dt_s: f64,
        propagate: &mut dyn FnMut(&dyn Equations, &mut [f64]),
    ) {
        let mut held = Held {
            plant: self,
            u,
            env,
            node: Interpolated::new(),
            diag: [0.0; FLAP + flap_model::ROTOR_STATES],
            stiff: false,
        };
        if !self.interpolate_into(&self.schedule_of(x, env), &mut held.node) {
            x.fill(f64::NAN);
            return;
        }
        held.stiff = self
            .form
            .stiff_rotor_diagonal(&held.node.data, dt_s, &mut held.diag);
        propagate(&held, x);
    }
}

/// The LPV plant's equations over one step: its tables interpolated at the step's start, and
/// the diagonal of the rotor rows whose decay is too fast for RK4 at the step (indexed by the
/// plant's state, zero elsewhere).
struct Held<'a> {
    plant: &'a LpvPlant,
    u: &'a Controls,
    env: &'a Environment,
    node: Interpolated,
    diag: [f64; FLAP + flap_model::ROTOR_STATES],
    /// Whether a rotor row is stiff at the step.
    stiff: bool,
}

impl Equations for Held<'_> {
    fn derivative(&self, x: &[f64], dx: &mut [f64]) {
        self.plant
            .derivative_from(x, self.u, self.env, &self.node, dx);
    }

    fn stiff_diagonal(&self) -> Option<&[f64]> {
        self.stiff
            .then(|| &self.diag[..self.plant.form.state_len()])
    }
}

/// The point-state derivatives of the LPV plant ([u̇, v̇, ẇ, ṗ, q̇, ṙ, φ̇, θ̇, ψ̇], then with flap
/// the nine rotor-state derivatives) at point state `z` (as [`LpvPlant::state_from_point`]) and
/// controls `u` (actuators at the controls), at ρ when given, else the state's own: the
/// function whose Jacobian is the plant's point model.
pub fn point_derivative(
    plant: &LpvPlant,
    z: &[f64],
    u: &[f64],
    env: &Environment,
    rho: Option<&Schedule>,
) -> Vec<f64> {
    let controls = Controls::from_slice(u);
    let mut x = plant.body_state_from_point(z, &controls);
    let rho_z = rho.copied().unwrap_or_else(|| plant.schedule_of(&x, env));
    plant.set_rotor_from_point(&mut x, z, &rho_z);
    let mut dx = vec![0.0; plant.state_len()];
    match rho {
        Some(r) => plant.derivative_at(&x, &controls, env, r, &mut dx),
        None => plant.derivative(&x, &controls, env, &mut dx),
    }
    let mut out = Vec::with_capacity(plant.point_states());
    out.extend_from_slice(&dx[rigid_body::VELOCITY]);
    out.extend_from_slice(&dx[rigid_body::RATES]);
    out.extend(PointState::from_slice(z).euler_rates());
    out.extend_from_slice(&dx[FLAP..FLAP + plant.form.rotor_states()]);
    out
}

#[cfg(test)]
mod tests;
