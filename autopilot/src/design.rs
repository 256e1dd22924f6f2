//! Gain design from the LPV model's point models: one linear-quadratic regulator per grid node,
//! with the SCAS's loop structure built into the design model.
//!
//! # Design model (per node, 19 states, 5 inputs)
//! - the coupled 9-state point model δẋ = A δx + B δa (u v w p q r φ θ ψ; A1 B1 Pd θ0 Pa δr);
//! - the six first-order actuators δȧ = (δa_cmd − δa)/τ of the aircraft file, so that the
//!   design sees the lags the aircraft has and the loops break where the margins are checked;
//! - the SCAS's five command channels ([`CHANNELS`](crate::gains::CHANNELS)): A1, B1, θ0, Pa directly and the yaw
//!   command c split into Pd = k_pd(V)·c, δr = k_r(V)·c by the aircraft's `[trim]` factors
//!   (the paper's allocation: Pd in hover, the rudder at speed);
//! - four integrators of the tracked outputs ([`TRACKED`](crate::gains::TRACKED)): heading-frame forward and lateral
//!   ground speed, climb rate and heading, linearised about the trim.
//!
//! # Why LQR on the coupled model
//! The paper's Fig. 5 assigns the loops (θ and q through B1, speed through Pa, heave through
//! θ0; p, φ and lateral speed onto A1; r and ψ onto the Pd/rudder yaw command) and so does this
//! design: the channels, the pitch-attitude target θ_trim(V), the yaw split and the integrated
//! outputs are those of the figure. Which gains close those loops is left to an LQR on the
//! coupled model: in hover the rotor couples pitch and roll (a cyclic input tilts the disc on
//! both axes, a body rate flaps it on both) and the propellers couple yaw and speed, so gains
//! designed per decoupled subsystem carry no guarantee once the coupling is back. The LQR with
//! a diagonal R does: at each design point the loop broken at any one channel's actuator input
//! has at least 60° of phase margin and a gain margin from −6 dB to infinity (the Kalman
//! return-difference inequality), and the closed loop is stable. `scas check` measures what is
//! left of that between the nodes and on fresh nonlinear linearisations.
//!
//! Weights are by Bryson's rule: each state, integrated error and command is weighted by
//! 1/(largest acceptable value)² (Bryson & Ho, *Applied Optimal Control*, 1975); actuator
//! positions are not weighted (their commands are). The numbers are [`default_weights`] and
//! are written into the file's provenance. The Riccati equation is solved by [`crate::care`].

use crate::care::{self, CareError};
use crate::closed_loop::{self, Thresholds};
use crate::gains::{
    A1, B1, CHANNEL_COUNT, CLIMB_RATE, DesignWeights, FEEDBACK, FORWARD_SPEED, GainNode,
    GainSchedule, GainsError, GainsProvenance, HEADING, LATERAL_SPEED, NodeLaw, PA, Reallocation,
    THETA0, TRACKED_COUNT, YAW,
};
use crate::held_trim;
use nalgebra::{DMatrix, SMatrix, SVector};
use sim::aircraft::Aircraft;
use sim::controls::Controls;
use sim::lpv::{EdgePolicy, INPUTS, LpvModel, STATES};
use sim::point_state::PointState;
use sim::trim::TrimSchedule;
use thiserror::Error;

/// States of the design model: point states, actuator positions, integrators.
pub const DESIGN_STATES: usize = FEEDBACK + TRACKED_COUNT;
/// The longitudinal controls B1, θ0, Pa ([`Controls::NAMES`] order).
const LONGITUDINAL_INPUTS: [usize; 3] = [Controls::B1, Controls::THETA0, Controls::PA];

/// The method as written into the file.
pub const METHOD: &str = "LQR per grid node on the coupled 9-state point model with first-order \
    actuators, the Pd/rudder yaw split and integrators of forward, lateral and climb speed and \
    heading; Bryson's-rule weights; without Pd, half of Pa's yaw moment; CARE by matrix sign \
    function with Newton-Kleinman refinement";

/// Why a gain design failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DesignError {
    #[error("design at V = {airspeed_m_s} m/s, Ω = {rotor_speed_rad_s} rad/s: {source}")]
    Care {
        airspeed_m_s: f64,
        rotor_speed_rad_s: f64,
        source: CareError,
    },
    #[error(transparent)]
    Gains(#[from] GainsError),
    #[error(
        "the schedule without {lost} fails the frozen-point check at V = {airspeed_m_s} m/s: \
         {what}"
    )]
    Reallocation {
        lost: &'static str,
        airspeed_m_s: f64,
        what: String,
    },
}

/// The weights of the shipped design (Bryson's rule: the largest acceptable value of each
/// quantity). Velocities to 1 m/s and angles to a few degrees keep the flight-path loops
/// tight; body rates to 10–15°/s; integrated errors of 3–5 m (position drift) and
/// 0.3 rad·s of heading; commands of 2–5° per channel (the cyclic the smallest: the rotor
/// moments are the strongest, Pa and the yaw command larger).
pub fn default_weights() -> DesignWeights {
    let deg = f64::to_radians;
    DesignWeights {
        u_max_m_s: 1.0,
        v_max_m_s: 1.0,
        w_max_m_s: 1.0,
        p_max_rad_s: deg(15.0),
        q_max_rad_s: deg(10.0),
        r_max_rad_s: deg(10.0),
        phi_max_rad: deg(3.0),
        theta_max_rad: deg(2.0),
        psi_max_rad: deg(3.0),
        forward_integral_max_m: 5.0,
        lateral_integral_max_m: 5.0,
        climb_integral_max_m: 3.0,
        heading_integral_max_rad_s: 0.3,
        a1_max_rad: deg(2.0),
        b1_max_rad: deg(2.0),
        yaw_max_rad: deg(5.0),
        theta0_max_rad: deg(2.0),
        pa_max_rad: deg(5.0),
    }
}

/// The yaw split (k_pd, k_r) of an aircraft's `[trim]` schedule at airspeed V.
pub fn yaw_split(trim: &TrimSchedule, airspeed_m_s: f64) -> (f64, f64) {
    (
        trim.yaw_pd_factor.at(airspeed_m_s),
        trim.yaw_rudder_factor.at(airspeed_m_s),
    )
}

/// Actuator commands [A1 B1 Pd θ0 Pa δr] per channel [A1 B1 c θ0 Pa] (6 × 5), with every
/// actuator or without the `lost` one (index in [`Controls::NAMES`] order: jammed or run
/// away). A lost actuator's row is zero; the yaw command then goes wholly to the yaw control
/// left (δr without Pd, Pd without δr), and a lost A1, B1, θ0 or Pa leaves its channel with no
/// actuator, so that the design carries its loops on the others.
pub fn command_mix(
    k_pd: f64,
    k_r: f64,
    lost: Option<usize>,
) -> SMatrix<f64, INPUTS, CHANNEL_COUNT> {
    let (k_pd, k_r) = match lost {
        Some(Controls::PD) => (0.0, 1.0),
        Some(Controls::DELTA_R) => (1.0, 0.0),
        _ => (k_pd, k_r),
    };
    let mut m = SMatrix::<f64, INPUTS, CHANNEL_COUNT>::zeros();
    m[(Controls::A1, A1)] = 1.0;
    m[(Controls::B1, B1)] = 1.0;
    m[(Controls::PD, YAW)] = k_pd;
    m[(Controls::THETA0, THETA0)] = 1.0;
    m[(Controls::PA, PA)] = 1.0;
    m[(Controls::DELTA_R, YAW)] = k_r;
    if let Some(i) = lost {
        m.row_mut(i).fill(0.0);
    }
    m
}

/// Heading-frame ground velocity in still air (m/s: forward, right, climb) of the point states
/// z = [u v w p q r φ θ ψ].
pub fn heading_frame_velocity(z: &SVector<f64, STATES>) -> [f64; 3] {
    let z = PointState::from(*z);
    let (u, v, w, phi, theta) = (z.u_m_s, z.v_m_s, z.w_m_s, z.roll_rad, z.pitch_rad);
    let (sp, cp) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let vz = v * sp + w * cp;
    [u * ct + vz * st, v * cp - w * sp, u * st - vz * ct]
}

/// ∂(tracked outputs)/∂(point states) at z: rows forward, lateral, climb speed and heading.
pub fn tracked_jacobian(z: &SVector<f64, STATES>) -> SMatrix<f64, TRACKED_COUNT, STATES> {
    let z = PointState::from(*z);
    let (u, v, w, phi, theta) = (z.u_m_s, z.v_m_s, z.w_m_s, z.roll_rad, z.pitch_rad);
    let (sp, cp) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let vz = v * sp + w * cp;
    let dvz_dphi = v * cp - w * sp;
    let (zu, zv, zw) = (PointState::U, PointState::V, PointState::W);
    let (zphi, ztheta) = (PointState::ROLL, PointState::PITCH);
    let mut c = SMatrix::zeros();
    // forward = u cθ + (v sφ + w cφ) sθ
    c[(FORWARD_SPEED, zu)] = ct;
    c[(FORWARD_SPEED, zv)] = sp * st;
    c[(FORWARD_SPEED, zw)] = cp * st;
    c[(FORWARD_SPEED, zphi)] = dvz_dphi * st;
    c[(FORWARD_SPEED, ztheta)] = -u * st + vz * ct;
    // lateral = v cφ − w sφ
    c[(LATERAL_SPEED, zv)] = cp;
    c[(LATERAL_SPEED, zw)] = -sp;
    c[(LATERAL_SPEED, zphi)] = -v * sp - w * cp;
    // climb = u sθ − (v sφ + w cφ) cθ
    c[(CLIMB_RATE, zu)] = st;
    c[(CLIMB_RATE, zv)] = -sp * ct;
    c[(CLIMB_RATE, zw)] = -cp * ct;
    c[(CLIMB_RATE, zphi)] = -dvz_dphi * ct;
    c[(CLIMB_RATE, ztheta)] = u * ct + vz * st;
    c[(HEADING, PointState::YAW)] = 1.0;
    c
}

/// The open-loop design model ẋ = A x + B v of one point (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct DesignModel {
    /// 19 × 19: [δx (9), δa (6), ξ (4)].
    pub a: DMatrix<f64>,
    /// 19 × 5: per channel.
    pub b: DMatrix<f64>,
    /// The scheduling speed V of the trim x0 ([`sim::schedule::of_point_trim`], m/s): where
    /// the yaw split is read and, flying this point, the SCAS looks its gains up.
    pub airspeed_m_s: f64,
}

impl DesignModel {
    /// The design model of a point model (A, B about the trim x0) of `aircraft` at the
    /// scheduling speed of x0, flown with every actuator or without the `lost` one
    /// ([`command_mix`]).
    pub fn new(
        a: &SMatrix<f64, STATES, STATES>,
        b: &SMatrix<f64, STATES, INPUTS>,
        x0: &SVector<f64, STATES>,
        aircraft: &Aircraft,
        lost: Option<usize>,
    ) -> Self {
        let airspeed_m_s = sim::schedule::of_point_trim(x0.as_slice());
        let (k_pd, k_r) = yaw_split(&aircraft.trim, airspeed_m_s);
        let mix = command_mix(k_pd, k_r, lost);
        let c = tracked_jacobian(x0);
        let mut am = DMatrix::zeros(DESIGN_STATES, DESIGN_STATES);
        let mut bm = DMatrix::zeros(DESIGN_STATES, CHANNEL_COUNT);
        am.view_mut((0, 0), (STATES, STATES)).copy_from(a);
        am.view_mut((0, STATES), (STATES, INPUTS)).copy_from(b);
        for (i, ch) in aircraft.actuators.channels.iter().enumerate() {
            let inv_tau = 1.0 / ch.time_constant_s;
            am[(STATES + i, STATES + i)] = -inv_tau;
            for j in 0..CHANNEL_COUNT {
                bm[(STATES + i, j)] = inv_tau * mix[(i, j)];
            }
        }
        am.view_mut((FEEDBACK, 0), (TRACKED_COUNT, STATES))
            .copy_from(&c);
        Self {
            a: am,
            b: bm,
            airspeed_m_s,
        }
    }

    /// The closed-loop state matrix A + B G for the command law v = G x.
    pub fn closed(&self, g: &DMatrix<f64>) -> DMatrix<f64> {
        &self.a + &self.b * g
    }
}

/// The law v = G x of a node's (or an interpolated point's) gains: G = [F H] (5 × 19).
pub fn law_matrix(
    feedback: &SMatrix<f64, CHANNEL_COUNT, FEEDBACK>,
    integral: &SMatrix<f64, CHANNEL_COUNT, TRACKED_COUNT>,
) -> DMatrix<f64> {
    let mut g = DMatrix::zeros(CHANNEL_COUNT, DESIGN_STATES);
    g.view_mut((0, 0), (CHANNEL_COUNT, FEEDBACK))
        .copy_from(feedback);
    g.view_mut((0, FEEDBACK), (CHANNEL_COUNT, TRACKED_COUNT))
        .copy_from(integral);
    g
}

/// The command increment per planned forward acceleration (rad per m/s²): the B1, θ0, Pa
/// increments whose steady effect is that horizontal acceleration along the heading with no
/// pitch or heave acceleration (u̇, ẇ, q̇ rows of B at the trim attitude); zero if the three
/// longitudinal controls cannot produce it, one of them `lost` included (without Pa the SCAS
/// feeds the acceleration forward as a pitch attitude instead; without B1 or θ0 the
/// integrators carry it alone).
fn forward_accel_gain(
    b: &SMatrix<f64, STATES, INPUTS>,
    x0: &SVector<f64, STATES>,
    lost: Option<usize>,
) -> SVector<f64, CHANNEL_COUNT> {
    let mut out = SVector::zeros();
    if lost.is_some_and(|i| LONGITUDINAL_INPUTS.contains(&i)) {
        return out;
    }
    // The u̇, ẇ and q̇ rows.
    let rows = [PointState::U, PointState::W, PointState::Q];
    let lon = nalgebra::Matrix3::from_fn(|i, j| b[(rows[i], LONGITUDINAL_INPUTS[j])]);
    let (st, ct) = x0[PointState::PITCH].sin_cos();
    // A horizontal acceleration a along the heading, in body axes: (a cθ, ·, a sθ).
    let target = nalgebra::Vector3::new(ct, st, 0.0);
    if let Some(sol) = lon.lu().solve(&target) {
        out[B1] = sol[0];
        out[THETA0] = sol[1];
        out[PA] = sol[2];
    }
    out
}

fn bryson(max: &[f64]) -> Vec<f64> {
    max.iter().map(|m| 1.0 / (m * m)).collect()
}

/// The share of the mean propeller pitch's yaw moment (the ṙ row of B at Pa) that the LQR
/// without Pd is designed with; its checks and the flight see all of it. Pa yaws the
/// aircraft only through the differential pitch Pd: the node's trim has Pd at its nominal
/// (8.7° in the hover), so the point model promises far more yaw from Pa than a Pd jammed at
/// its cruise 1.1° gives, and a law designed with all of it held the rudder's yaw in the
/// run-on with Pa: at 11.7 m/s (`jam_pd_40`, seed 9) Pa 16.8° pushed, the rotor tilted back
/// to hold the speed and the pitch attitude reached 26–27°, beyond 25° on four of 16
/// turbulence seeds. Designed with half, the rudder carries the yaw, its reserve stops the
/// landing's deceleration at a faster run-on, and the 16 seeds fly within 12.7° of pitch,
/// touching down at 0.5–2.4 m/s and 21–24.4 m/s over the ground; a quarter ran on faster,
/// to 25.2 m/s, and three quarters pitched to 22.3°.
const WITHOUT_PD_PA_YAW_FACTOR: f64 = 0.5;

/// The model the LQR of a point is designed on: its [`DesignModel`], without Pd with
/// [`WITHOUT_PD_PA_YAW_FACTOR`] of Pa's yaw moment.
fn lqr_model(
    a: &SMatrix<f64, STATES, STATES>,
    b: &SMatrix<f64, STATES, INPUTS>,
    x0: &SVector<f64, STATES>,
    aircraft: &Aircraft,
    lost: Option<usize>,
) -> DesignModel {
    let mut model = DesignModel::new(a, b, x0, aircraft, lost);
    if lost == Some(Controls::PD) {
        model.a[(PointState::R, STATES + Controls::PA)] *= WITHOUT_PD_PA_YAW_FACTOR;
    }
    model
}

/// The LQR of one node: feedback, integral and forward-acceleration gains (the node's trim is
/// the LPV model's) for the actuators of `lost` ([`command_mix`]); without Pd, designed with
/// [`WITHOUT_PD_PA_YAW_FACTOR`] of Pa's yaw moment.
fn design_node(
    n: &sim::lpv::Node,
    aircraft: &Aircraft,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    lost: Option<usize>,
) -> Result<NodeLaw, DesignError> {
    let (a, b, x0) = (n.a, n.b, n.x0);
    let model = lqr_model(&a, &b, &x0, aircraft, lost);
    let sol = care::solve(&model.a, &model.b, q, r).map_err(|source| DesignError::Care {
        airspeed_m_s: n.airspeed_m_s,
        rotor_speed_rad_s: n.rotor_speed_rad_s,
        source,
    })?;
    let rows = |cols: std::ops::Range<usize>| -> Vec<Vec<f64>> {
        (0..CHANNEL_COUNT)
            .map(|c| cols.clone().map(|j| -sol.k[(c, j)]).collect())
            .collect()
    };
    Ok(NodeLaw {
        airspeed_m_s: n.airspeed_m_s,
        rotor_speed_rad_s: n.rotor_speed_rad_s,
        feedback_gain: rows(0..FEEDBACK),
        integral_gain: rows(FEEDBACK..DESIGN_STATES),
        forward_accel_gain: forward_accel_gain(&b, &x0, lost).iter().copied().collect(),
        care_residual: sol.residual,
        closed_loop_abscissa_per_s: sol.closed_loop_abscissa,
    })
}

/// LQR gains at every node of an LPV model for `aircraft`, with the given weights: the
/// schedule with every actuator and, for each actuator, the re-allocated schedule without it
/// (the same weights and design with that actuator's commands removed, [`command_mix`]).
/// A re-allocated schedule flies from the lowest speed above which its frozen-point check
/// passes ([`Reallocation::min_airspeed_m_s`]); an actuator without which some node cannot
/// be designed, or the top speed not stabilised, gets none: the reasons are returned beside
/// the schedule, one per such actuator.
pub fn design(
    lpv: &LpvModel,
    aircraft: &Aircraft,
    weights: &DesignWeights,
) -> Result<(GainSchedule, Vec<(usize, DesignError)>), DesignError> {
    weights.validate()?;
    let (q, r) = cost_matrices(weights);
    let mut nodes = Vec::with_capacity(lpv.nodes.len());
    for n in &lpv.nodes {
        let law = design_node(n, aircraft, &q, &r, None)?;
        nodes.push(GainNode::with_law(
            n.x0.iter().copied().collect(),
            n.u0.iter().copied().collect(),
            held_trim::held_ranges(n, aircraft).to_vec(),
            law,
        ));
    }
    let nominal = GainSchedule::new(
        GainsProvenance {
            aircraft_name: lpv.provenance.aircraft_name.clone(),
            aircraft_hash: lpv.provenance.aircraft_hash.clone(),
            program_version: env!("CARGO_PKG_VERSION").to_string(),
            method: METHOD.to_string(),
        },
        *weights,
        lpv.airspeed_m_s.clone(),
        lpv.rotor_speed_rad_s.clone(),
        nodes,
    )?;
    let mut reallocations = Vec::new();
    let mut refused = Vec::new();
    for lost in 0..INPUTS {
        let own = reallocation_weights(weights, lost);
        let (q, r) = cost_matrices(&own);
        let checked = lpv
            .nodes
            .iter()
            .map(|n| design_node(n, aircraft, &q, &r, Some(lost)))
            .collect::<Result<Vec<NodeLaw>, DesignError>>()
            .and_then(|node| {
                let mut candidate = Reallocation {
                    lost: Controls::NAMES[lost].to_string(),
                    weights: (own != *weights).then_some(own),
                    min_airspeed_m_s: None,
                    node,
                };
                let single = nominal
                    .clone()
                    .with_reallocations(vec![candidate.clone()])?;
                candidate.min_airspeed_m_s = check_reallocation(lpv, aircraft, &single, lost)?;
                Ok(candidate)
            });
        match checked {
            Ok(candidate) => reallocations.push(candidate),
            Err(e) => refused.push((lost, e)),
        }
    }
    Ok((nominal.with_reallocations(reallocations)?, refused))
}

/// The LQR cost matrices (Q over the design states, R over the command channels) of Bryson's
/// rule for `weights`.
fn cost_matrices(weights: &DesignWeights) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut q_diag = vec![0.0; DESIGN_STATES];
    q_diag[..STATES].copy_from_slice(&bryson(&weights.state_max()));
    q_diag[FEEDBACK..].copy_from_slice(&bryson(&weights.integral_max()));
    let q = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(q_diag));
    let r = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(bryson(&weights.command_max())));
    (q, r)
}

/// Largest lateral speed (m/s), roll attitude (rad) and integrated lateral-speed error (m)
/// asked of the schedule re-allocated without the lateral cyclic, when the nominal weights ask
/// for less.
const WITHOUT_A1_LATERAL_MAX: (f64, f64, f64) = (3.0, 8.0_f64.to_radians(), 20.0);

/// The weights of the schedule re-allocated without `lost`: the nominal ones, except without
/// the lateral cyclic, where roll and lateral speed are held only through sideslip (the yaw
/// controls' coupling with the wing's and rotor's dihedral effect) and are asked less of
/// ([`WITHOUT_A1_LATERAL_MAX`]: v 3 m/s, φ 8°, lateral integral 20 m against the nominal 1 m/s,
/// 3°, 5 m). With the nominal weights the law held them by saturating both yaw controls in
/// light turbulence: an A1 jammed at 40 m/s then touched down at 2.4–5.4 m/s on turbulence
/// seeds 0–3 and two seeds upset on the ground; with these, at 0.7–1.2 m/s.
pub fn reallocation_weights(nominal: &DesignWeights, lost: usize) -> DesignWeights {
    let mut w = *nominal;
    if lost == Controls::A1 {
        let (v, phi, lateral) = WITHOUT_A1_LATERAL_MAX;
        w.v_max_m_s = w.v_max_m_s.max(v);
        w.phi_max_rad = w.phi_max_rad.max(phi);
        w.lateral_integral_max_m = w.lateral_integral_max_m.max(lateral);
    }
    w
}

/// The frozen-point closed loop of the schedule re-allocated without `lost`, on the LPV model
/// at every airspeed node and halfway between neighbours (at the reference rotor speed): it
/// must be stable with every oscillatory pole damped to the check's threshold
/// ([`Thresholds`]). A design stabilises its nodes' point models by construction; between
/// them, a lost control without a substitute at some speed shows as a pole on the axis.
///
/// Checked from the grid's top speed down: where a speed fails, the schedule flies from the
/// next checked speed above it (returned; `None` when every speed passes), since a substitute
/// that works through the airflow (the wing's lift, the fin's sideslip) may work only above
/// some speed. A failure at the top speed refuses the schedule.
fn check_reallocation(
    lpv: &LpvModel,
    aircraft: &Aircraft,
    gains: &GainSchedule,
    lost: usize,
) -> Result<Option<f64>, DesignError> {
    let speeds = &lpv.airspeed_m_s;
    let midpoints = speeds.windows(2).map(|w| 0.5 * (w[0] + w[1]));
    let mut checked: Vec<f64> = speeds.iter().copied().chain(midpoints).collect();
    checked.sort_by(|a, b| b.total_cmp(a));
    let min_damping = Thresholds::default().min_damping;
    let mut lowest_passed = None;
    for v in checked {
        let refuse = |what: String| DesignError::Reallocation {
            lost: Controls::NAMES[lost],
            airspeed_m_s: v,
            what,
        };
        let omega = aircraft.drivetrain.reference_rad_s(v);
        let point = lpv
            .interpolate(v, omega, EdgePolicy::Clamp)
            .map_err(|e| refuse(e.to_string()))?;
        let model = DesignModel::new(&point.a, &point.b, &point.x0, aircraft, Some(lost));
        let s = gains.at_without(Some(lost), model.airspeed_m_s, omega);
        let law = law_matrix(&s.feedback_gain, &s.integral_gain);
        let (abscissa, damping, pole) = closed_loop::poles(&model, &law)
            .ok_or_else(|| refuse("closed-loop eigenvalues not computable".into()))?;
        let failure = if abscissa.is_nan() || abscissa >= -closed_loop::ON_AXIS_PER_S {
            Some(format!(
                "not stable: max Re λ = {abscissa:.2e} 1/s (on the axis within {:.0e})",
                closed_loop::ON_AXIS_PER_S
            ))
        } else if damping.is_nan() || damping < min_damping {
            Some(format!(
                "damping ζ = {damping:.3} < {min_damping} at λ = {:.3}{:+.3}i",
                pole.re, pole.im
            ))
        } else {
            None
        };
        match (failure, lowest_passed) {
            (None, _) => lowest_passed = Some(v),
            (Some(what), None) => return Err(refuse(what)),
            (Some(_), Some(_)) => return Ok(lowest_passed),
        }
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tracked_jacobian_matches_finite_differences() {
        let z = SVector::<f64, STATES>::from_column_slice(&[
            40.0, 1.5, -3.0, 0.1, -0.05, 0.02, 0.08, -0.12, 0.3,
        ]);
        let c = tracked_jacobian(&z);
        let h = 1e-6;
        for j in 0..STATES {
            let mut zp = z;
            let mut zm = z;
            zp[j] += h;
            zm[j] -= h;
            let (fp, fm) = (heading_frame_velocity(&zp), heading_frame_velocity(&zm));
            for i in 0..3 {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                assert!(
                    (c[(i, j)] - fd).abs() < 1e-7,
                    "({i}, {j}): {} vs {fd}",
                    c[(i, j)]
                );
            }
        }
        // Level flight along the body x axis: forward speed is u.
        let level = SVector::<f64, STATES>::from_column_slice(&[
            30.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ]);
        assert_eq!(heading_frame_velocity(&level), [30.0, 0.0, 0.0]);
    }

    #[test]
    fn a_lost_actuator_gets_no_command_and_its_yaw_share_goes_to_the_other() {
        let v = SVector::<f64, CHANNEL_COUNT>::from_column_slice(&[0.1, 0.2, 1.0, 0.3, 0.4]);
        // Without Pd the whole yaw command is the rudder's; without the rudder, Pd's.
        assert_eq!(
            (command_mix(0.7, 0.3, Some(Controls::PD)) * v).as_slice(),
            &[0.1, 0.2, 0.0, 0.3, 0.4, 1.0]
        );
        assert_eq!(
            (command_mix(0.7, 0.3, Some(Controls::DELTA_R)) * v).as_slice(),
            &[0.1, 0.2, 1.0, 0.3, 0.4, 0.0]
        );
        // Without Pa its channel moves nothing; the rest is as with every actuator.
        assert_eq!(
            (command_mix(0.7, 0.3, Some(Controls::PA)) * v).as_slice(),
            &[0.1, 0.2, 0.7, 0.3, 0.0, 0.3]
        );
    }

    /// Without A1 only the lateral speed, roll and lateral-integral limits grow, to 3 m/s, 8°
    /// and 20 m; limits already looser stay; every other lost actuator keeps the weights.
    #[test]
    fn only_the_schedule_without_the_lateral_cyclic_asks_less_of_the_lateral_states() {
        let nominal = default_weights();
        let w = reallocation_weights(&nominal, Controls::A1);
        assert_eq!(w.v_max_m_s, 3.0);
        assert!((w.phi_max_rad - 8f64.to_radians()).abs() < 1e-15);
        assert_eq!(w.lateral_integral_max_m, 20.0);
        let same = |a: &DesignWeights| {
            let mut a = *a;
            a.v_max_m_s = nominal.v_max_m_s;
            a.phi_max_rad = nominal.phi_max_rad;
            a.lateral_integral_max_m = nominal.lateral_integral_max_m;
            a
        };
        assert_eq!(same(&w), nominal);
        let loose = DesignWeights {
            v_max_m_s: 4.0,
            ..nominal
        };
        assert_eq!(reallocation_weights(&loose, Controls::A1).v_max_m_s, 4.0);
        for lost in [Controls::B1, Controls::PD, Controls::THETA0, Controls::PA] {
            assert_eq!(reallocation_weights(&nominal, lost), nominal);
        }
        assert_eq!(reallocation_weights(&nominal, Controls::DELTA_R), nominal);
    }

    /// Only the LQR without Pd sees less of Pa's yaw moment, and only that entry differs from
    /// the design model its checks use.
    #[test]
    fn the_lqr_without_pd_is_designed_with_half_of_pa_yaw_moment() {
        let aircraft = Aircraft::default_aircraft();
        let a = SMatrix::<f64, STATES, STATES>::from_fn(|i, j| (i * STATES + j) as f64 * 0.01);
        let b = SMatrix::<f64, STATES, INPUTS>::from_fn(|i, j| 1.0 + (i * INPUTS + j) as f64);
        let mut x0 = SVector::<f64, STATES>::zeros();
        x0[PointState::U] = 20.0;
        let pa_yaw = (PointState::R, STATES + Controls::PA);
        for lost in [
            None,
            Some(Controls::PD),
            Some(Controls::DELTA_R),
            Some(Controls::PA),
        ] {
            let full = DesignModel::new(&a, &b, &x0, &aircraft, lost);
            let lqr = lqr_model(&a, &b, &x0, &aircraft, lost);
            let mut expected = full.a.clone();
            if lost == Some(Controls::PD) {
                expected[pa_yaw] = WITHOUT_PD_PA_YAW_FACTOR * b[(PointState::R, Controls::PA)];
                assert_ne!(lqr.a, full.a);
            }
            assert_eq!(lqr.a, expected, "{lost:?}");
            assert_eq!(lqr.b, full.b);
        }
    }

    #[test]
    fn command_mix_splits_only_the_yaw_channel() {
        let m = command_mix(0.7, 0.3, None);
        let v = SVector::<f64, CHANNEL_COUNT>::from_column_slice(&[0.1, 0.2, 1.0, 0.3, 0.4]);
        let u = m * v;
        assert_eq!(u.as_slice(), &[0.1, 0.2, 0.7, 0.3, 0.4, 0.3]);
    }
}
