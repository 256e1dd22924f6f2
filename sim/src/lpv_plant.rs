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
//! [`Plant::advance`] holds ρ and the tables interpolated there over each RK4 step (10 ms in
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

use crate::aircraft::Aircraft;
use crate::controls::Controls;
use crate::failures::{EngineFailure, Failures};
use crate::flap_model;
use crate::ground;
use crate::integrator::Rk4;
use crate::loads::Loads;
use crate::lpv::{EdgePolicy, INPUTS, LpvModel, Node, STATES, dynamic};
use crate::plant::{Environment, Plant, Schedule, TrimFailure};
use crate::rigid_body::{self, RIGID_BODY_STATES, RigidBodyState, STANDARD_GRAVITY_M_S2};
use crate::stitching::{
    ATTITUDE, BODY_ROWS, FLAP_ANGLES, gravity_kinematic, less_gravity, tabulated_rows,
};
use nalgebra::{DMatrix, SMatrixView, SVector, SVectorView, Vector3};

/// Index of the first actuator position in the state.
pub const ACTUATORS: usize = RIGID_BODY_STATES;
/// Length of the LPV plant's state.
pub const STATE_LEN: usize = RIGID_BODY_STATES + Controls::COUNT;

/// Longest integration step in the air (s), the autopilot's control period: the actuators
/// (τ = 0.05 s) and the body modes leave RK4 accurate there. A rotor state whose own decay is
/// faster than RK4 can follow (the inflow harmonic λ1s at speed, ≈ −400 1/s at 68 m/s; see
/// [`EXPONENTIAL_MIN_DECAY`]) is integrated exactly ([`Rk4::step_exponential`]); a node whose
/// other modes are faster gets a shorter step, [`STABLE_LAMBDA_H`] / |λ|max (none on the default
/// grid).
pub const AIR_STEP_S: f64 = 0.01;
/// |λ| h kept by the step of a node's fastest mode: within RK4's stability bound (2.78 on the
/// real axis, 2.83 on the imaginary) with margin for its accuracy.
pub const STABLE_LAMBDA_H: f64 = 2.0;
/// −h d beyond which a rotor state's own decay d (its diagonal entry of A, d < 0) is
/// integrated exactly ([`Rk4::step_exponential`]) rather than by RK4.
pub const EXPONENTIAL_MIN_DECAY: f64 = 1.0;
/// Integration step near the ground (s): gear friction, μ·N·tanh(|v|/v_ε), makes the lateral and
/// roll contact motion a stiff mode (a few hundred 1/s) that a 10 ms step would not resolve.
pub const GROUND_STEP_S: f64 = 0.002;
/// Gear clearance (m) below which the ground step is used: no leg reaches the ground within one
/// air step at a sink rate under 50 m/s.
pub const GROUND_STEP_CLEARANCE_M: f64 = 0.5;

/// Point states of the flap tables: the nine body states, β0, β1c, β1s with their rates, and the
/// inflow λ0, λ1s, λ1c.
pub const FLAP_POINT_STATES: usize = flap_model::STATES;
/// Index of β0 in the state of a plant with flap (the nine rotor states follow the actuators).
pub const FLAP: usize = STATE_LEN;
const FLAP_ROWS: usize = BODY_ROWS + flap_model::ROTOR_STATES - FLAP_ANGLES;
/// Largest interpolated table: with flap.
const MAX_TABLE_LEN: usize = table_len(FLAP_POINT_STATES, FLAP_ROWS);

/// Whether a diagonal entry d (1/s) of A is a decay too fast for RK4 at step `h_s`.
fn is_stiff(d: f64, h_s: f64) -> bool {
    d * h_s < -EXPONENTIAL_MIN_DECAY
}

/// |λ|max (1/s) of a point model's A, or with `without_stiff` of A less the stiff diagonal
/// entries of its rotor rows (those [`Plant::advance`] integrates exactly at the air step).
fn fastest_mode(a: &DMatrix<f64>, without_stiff: bool) -> f64 {
    let n = a.nrows();
    let stiff = |r: usize, c: usize| {
        without_stiff && r == c && r >= STATES + FLAP_ANGLES && is_stiff(a[(r, r)], AIR_STEP_S)
    };
    DMatrix::from_fn(n, n, |r, c| if stiff(r, c) { 0.0 } else { a[(r, c)] })
        .complex_eigenvalues()
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max)
}

/// Length of a node's tables for `n` point states and `rows` used rows: X0 (n), U0 (6), then
/// the used rows of A − G(X0) (rows × [`columns`]: its attitude columns, zero, are left out)
/// and of B (rows × 6), column-major. A node's flat data ([`PlantNode`]) follows them with the
/// trim slopes ∂X0/∂V (n) and ∂U0/∂V (6) above the node and below it (zero when the model has
/// none).
const fn table_len(n: usize, rows: usize) -> usize {
    trim_len(n) + rows * (columns(n) + INPUTS)
}

/// Columns of A − G the plant keeps for `n` point states: all but the attitude's.
const fn columns(n: usize) -> usize {
    n - (ATTITUDE.end - ATTITUDE.start)
}

/// Length of a node's trim, X0 and U0, for `n` point states.
const fn trim_len(n: usize) -> usize {
    n + INPUTS
}

/// One node with the gravity/kinematic Jacobian removed from its A, flat so that the weighted
/// sum of the nodes (made once a step, [`Plant::advance`]) is one vectorised loop.
#[derive(Debug, Clone)]
struct PlantNode {
    data: Vec<f64>,
}

impl PlantNode {
    /// From a node's 9-state tables, or its 18-state flap tables when `flap`.
    fn new(node: &Node, flap: bool) -> Self {
        let (x0, a, b) = flown_tables(node, flap);
        let n = x0.len();
        let residual = less_gravity(&a, &x0);
        let rows: Vec<usize> = tabulated_rows(n).collect();
        let mut data = Vec::with_capacity(table_len(n, rows.len()) + 2 * trim_len(n));
        data.extend_from_slice(&x0);
        data.extend_from_slice(node.u0.as_slice());
        for (c, col) in residual.column_iter().enumerate() {
            if !ATTITUDE.contains(&c) {
                data.extend(rows.iter().map(|&r| col[r]));
            }
        }
        for col in b.column_iter() {
            data.extend(rows.iter().map(|&r| col[r]));
        }
        for above in [true, false] {
            let slopes = trim_slopes(node, flap, above);
            if slopes.is_empty() {
                data.extend(std::iter::repeat_n(0.0, trim_len(n)));
            } else {
                data.extend(slopes);
            }
        }
        Self { data }
    }
}

/// The node tables interpolated at one ρ (as [`table_len`]) and the trim's gravity and
/// kinematic term g(X0), both fixed while ρ is.
struct Interpolated {
    data: [f64; MAX_TABLE_LEN],
    g0: Vector3<f64>,
}

impl Interpolated {
    fn new() -> Self {
        Self {
            data: [0.0; MAX_TABLE_LEN],
            g0: Vector3::zeros(),
        }
    }
}

/// The trim slopes above and below (`above`) of the tables a node is flown with, in the order
/// of its trim (empty when the model has none).
fn trim_slopes(node: &Node, flap: bool, above: bool) -> Vec<f64> {
    let (Some(x0), Some(u0)) = (&node.x0_per_m_s, &node.u0_per_m_s) else {
        return Vec::new();
    };
    let mut s = x0.side(above).to_vec();
    if let (Some(f), true) = (&node.flap, flap) {
        s.extend_from_slice(f.x0_per_m_s.as_ref().map_or(&[], |r| r.side(above)));
    }
    s.extend_from_slice(u0.side(above));
    s
}

/// The point model a node is flown with: trim state, A and B — its flap tables when `flap`
/// (and it has them), else its 9-state ones.
fn flown_tables(node: &Node, flap: bool) -> (Vec<f64>, DMatrix<f64>, DMatrix<f64>) {
    match (&node.flap, flap) {
        (Some(f), true) => (f.point_trim(node), dynamic(&f.a), dynamic(&f.b)),
        _ => (
            node.x0.as_slice().to_vec(),
            dynamic(&node.a),
            dynamic(&node.b),
        ),
    }
}

/// rows-vector A·dz + B·du of a flat node's matrices (R rows, C kept columns, see
/// [`table_len`]), which start at `at`.
fn affine<const R: usize, const C: usize>(
    node: &[f64],
    at: usize,
    dz: &[f64],
    du: &[f64],
) -> [f64; FLAP_ROWS] {
    let a = SMatrixView::<f64, R, C>::from_slice(&node[at..at + R * C]);
    let b = SMatrixView::<f64, R, INPUTS>::from_slice(&node[at + R * C..at + R * (C + INPUTS)]);
    let acc = a * SVectorView::<f64, C>::from_slice(&dz[..C])
        + b * SVectorView::<f64, INPUTS>::from_slice(du);
    let mut out = [0.0; FLAP_ROWS];
    out[..R].copy_from_slice(acc.as_slice());
    out
}

/// The qLPV plant.
#[derive(Debug, Clone)]
pub struct LpvPlant {
    pub model: LpvModel,
    pub aircraft: Aircraft,
    nodes: Vec<PlantNode>,
    /// Whether the plant flies the flap tables (the model has them).
    flap: bool,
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
        let flap = model.has_flap();
        let nodes = model
            .nodes
            .iter()
            .map(|n| PlantNode::new(n, flap))
            .collect();
        let node_step_s = model
            .nodes
            .iter()
            .map(|node| {
                let (_, a, _) = flown_tables(node, flap);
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
            flap,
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
        let at = trim_len(n);
        let acc = if self.flap {
            affine::<FLAP_ROWS, { columns(FLAP_POINT_STATES) }>(node, at, &dz, &du)
        } else {
            affine::<BODY_ROWS, { columns(STATES) }>(node, at, &dz, &du)
        };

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
        dx[3..6].copy_from_slice(v_dot.as_slice());
        dx[10..13].copy_from_slice(w_dot.as_slice());
        let act_dot = self.aircraft.actuators.derivative(
            &Controls::from_array(act),
            u,
            &env.failures.actuators,
        );
        dx[ACTUATORS..STATE_LEN].copy_from_slice(&act_dot.to_array());
        if self.flap {
            // dβ/dt = β̇ (the trim's rates are zero), then the tabulated rotor rows.
            for i in 0..FLAP_ANGLES {
                dx[FLAP + i] = x[FLAP + FLAP_ANGLES + i];
            }
            dx[FLAP + FLAP_ANGLES..FLAP + flap_model::ROTOR_STATES]
                .copy_from_slice(&acc[BODY_ROWS..FLAP_ROWS]);
        }
    }

    /// Point states of the tables the plant flies: 9, or 18 with flap.
    pub fn point_states(&self) -> usize {
        if self.flap { FLAP_POINT_STATES } else { STATES }
    }

    /// Whether the plant flies the flap tables.
    pub fn has_flap(&self) -> bool {
        self.flap
    }

    /// The point model the plant flies at node `k`: trim state, A and B (9 or 18 states).
    pub fn node_tables(&self, k: usize) -> (Vec<f64>, DMatrix<f64>, DMatrix<f64>) {
        flown_tables(&self.model.nodes[k], self.flap)
    }

    /// Sets the flap states of `x` (when the plant has them) to their trim at ρ.
    pub fn set_flap_trim(&self, x: &mut [f64], rho: &Schedule) {
        if !self.flap {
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
        let rb = RigidBodyState {
            vel_body: Vector3::new(z[0], z[1], z[2]),
            omega_body: Vector3::new(z[3], z[4], z[5]),
            ned_from_body: rigid_body::ned_from_body_euler(z[6], z[7], z[8]),
            ..Default::default()
        };
        rb.write(&mut x);
        x[ACTUATORS..STATE_LEN].copy_from_slice(&controls.to_array());
        x
    }

    /// The rotor states of `x`: those of `z` when it has them, else their trim at ρ.
    fn set_rotor_from_point(&self, x: &mut [f64], z: &[f64], rho: &Schedule) {
        if self.flap && z.len() >= FLAP_POINT_STATES {
            x[FLAP..FLAP + flap_model::ROTOR_STATES].copy_from_slice(&z[STATES..FLAP_POINT_STATES]);
        } else {
            self.set_flap_trim(x, rho);
        }
    }
}

impl Plant for LpvPlant {
    fn state_len(&self) -> usize {
        if self.flap {
            STATE_LEN + flap_model::ROTOR_STATES
        } else {
            STATE_LEN
        }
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
        if self.flap {
            n.extend(flap_model::ROTOR_STATE_NAMES.iter().map(|s| s.to_string()));
        }
        n
    }

    fn derivative(&self, x: &[f64], u: &Controls, env: &Environment, dx: &mut [f64]) {
        self.derivative_at(x, u, env, &self.schedule_of(x, env), dx);
    }

    fn rigid_body(&self, x: &[f64]) -> RigidBodyState {
        RigidBodyState::from_slice(x)
    }

    fn set_rigid_body(&self, x: &mut [f64], rb: &RigidBodyState) {
        rb.write(x);
    }

    fn actuator_positions(&self, x: &[f64]) -> Controls {
        let mut arr = [0.0; Controls::COUNT];
        arr.copy_from_slice(&x[ACTUATORS..STATE_LEN]);
        Controls::from_array(arr)
    }

    fn set_actuator_positions(&self, x: &mut [f64], controls: &Controls) {
        x[ACTUATORS..STATE_LEN].copy_from_slice(&controls.to_array());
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
        let clearance = ground::gear_height_m(
            &self.aircraft.gear,
            &rb.pos_ned,
            &rb.ned_from_body,
            env.ground_down_m,
        );
        if clearance < GROUND_STEP_CLEARANCE_M {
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

    /// RK4 with ρ and the interpolated tables held at the step's start: the scheduling
    /// follows the state step by step (10 ms in the air), the tables are summed once a step
    /// instead of at each of its four stages.
    fn advance(&self, rk4: &mut Rk4, x: &mut [f64], u: &Controls, env: &Environment, dt_s: f64) {
        let mut node = Interpolated::new();
        if !self.interpolate_into(&self.schedule_of(x, env), &mut node) {
            x.fill(f64::NAN);
            return;
        }
        let f = |x: &[f64], dx: &mut [f64]| self.derivative_from(x, u, env, &node, dx);
        let mut diag = [0.0; STATE_LEN + flap_model::ROTOR_STATES];
        let mut any = false;
        if self.flap {
            let n = FLAP_POINT_STATES;
            let at = trim_len(n);
            for (k, p) in (STATES + FLAP_ANGLES..n).enumerate() {
                // Row p (after the body rows) of kept column p of the flat A − G.
                let d = node.data[at + columns(p) * FLAP_ROWS + BODY_ROWS + k];
                if is_stiff(d, dt_s) {
                    diag[FLAP + p - STATES] = d;
                    any = true;
                }
            }
        }
        if any {
            rk4.step_exponential(f, &diag[..x.len()], x, dt_s);
        } else {
            rk4.step_with(f, x, dt_s);
        }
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
    let mut uu = [0.0; INPUTS];
    uu.copy_from_slice(&u[..INPUTS]);
    let controls = Controls::from_array(uu);
    let mut x = plant.body_state_from_point(z, &controls);
    let rho_z = rho.copied().unwrap_or_else(|| plant.schedule_of(&x, env));
    plant.set_rotor_from_point(&mut x, z, &rho_z);
    let mut dx = vec![0.0; plant.state_len()];
    match rho {
        Some(r) => plant.derivative_at(&x, &controls, env, r, &mut dx),
        None => plant.derivative(&x, &controls, env, &mut dx),
    }
    let mut out = Vec::with_capacity(plant.point_states());
    out.extend_from_slice(&dx[3..6]);
    out.extend_from_slice(&dx[10..13]);
    out.extend(crate::linearize::euler_rates(z[3], z[4], z[5], z[6], z[7]));
    if plant.flap {
        out.extend_from_slice(&dx[FLAP..FLAP + flap_model::ROTOR_STATES]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aircraft::Aircraft;
    use crate::grid::Grid;
    use crate::integrator::Rk4;
    use crate::linearize::central_differences;
    use crate::lpv::Provenance;
    use crate::lpv::row_relative_difference;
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
        let controls = Controls::from_array([n.u0[0], n.u0[1], n.u0[2], n.u0[3], n.u0[4], n.u0[5]]);
        let heading = 2.5;
        let mut rb = RigidBodyState {
            ned_from_body: rigid_body::ned_from_body_euler(n.x0[6], n.x0[7], heading),
            ..Default::default()
        };
        // Earth-relative velocity = air-relative trim velocity + the wind in body axes.
        rb.vel_body = Vector3::new(n.x0[0], n.x0[1], n.x0[2]) + env.wind_body(&rb);
        let mut x = vec![0.0; STATE_LEN];
        rb.write(&mut x);
        x[ACTUATORS..].copy_from_slice(&controls.to_array());
        let mut rk4 = Rk4::new(STATE_LEN);
        for _ in 0..5000 {
            p.advance(&mut rk4, &mut x, &controls, &env, 0.002);
        }
        let s = p.schedule(&x, &env);
        assert!((s.airspeed_m_s - n.airspeed_m_s).abs() < 1e-6, "{s:?}");
        let (phi, theta, psi) = p.rigid_body(&x).euler_rad();
        assert!((psi - heading).abs() < 1e-9 && (phi - n.x0[6]).abs() < 1e-9);
        assert!((theta - n.x0[7]).abs() < 1e-9);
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
        u[4] += 3f64.to_radians(); // Pa: accelerate, so that V sweeps the cell
        let controls = Controls::from_array(u.clone().try_into().unwrap());
        let start = p.state_from_point(&z, &Controls::from_array(i.u0.into()), &rho);
        let (mut held, mut exact) = (start.clone(), start);
        let (mut rk_a, mut rk_b) = (Rk4::new(held.len()), Rk4::new(held.len()));
        for _ in 0..300 {
            p.advance(&mut rk_a, &mut held, &controls, &env, AIR_STEP_S);
            rk_b.step(p, &mut exact, &controls, &env, AIR_STEP_S);
        }
        let (a, b) = (p.rigid_body(&held), p.rigid_body(&exact));
        let gained = p.schedule(&exact, &env).airspeed_m_s - rho.airspeed_m_s;
        assert!(gained > 1.0, "speed gained {gained} m/s");
        let dv = (a.vel_body - b.vel_body).norm();
        let dw = (a.omega_body - b.omega_body).norm();
        assert!(
            dv > 1e-6 && dv < 5e-3 * gained,
            "velocity apart by {dv} m/s (gained {gained})"
        );
        assert!(dw < 1e-4, "rates apart by {dw} rad/s");
    }

    /// A built node's one-sided trim slopes predict fresh trims 1 m/s either side (to the trims'
    /// curvature), and the forward velocity's is cos α of the trim.
    #[test]
    fn built_trim_slopes_predict_the_neighbouring_trims() {
        let p = model();
        let plant = NonlinearPlant::new(Aircraft::default_aircraft());
        let n = &p.model.nodes[1];
        for dv in [-1.0, 1.0] {
            let cond = crate::trim::TrimCondition {
                rotor_speed_rad_s: Some(n.rotor_speed_rad_s),
                ..crate::trim::TrimCondition::level(n.airspeed_m_s + dv)
            };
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
        let omega =
            0.5 * (m.rotor_speed_rad_s[0] + m.rotor_speed_rad_s[m.rotor_speed_rad_s.len() - 1]);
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
        let mean_a: Vec<Vec<f64>> =
            mean(STATES, &|n, r, c| n.a[(r, c)] - g(n.x0.as_slice())[(r, c)])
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
                p.advance(&mut rk, &mut x, &controls, &env, h);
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
        assert!(p.has_flap() && p.state_len() == STATE_LEN + flap_model::ROTOR_STATES);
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
                    p.advance(&mut rk, &mut x, &Controls::from_array(u), &env, h);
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
}
