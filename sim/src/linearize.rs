//! Linear point models ẋ = A x + B u of the nonlinear plant about a trim, by central
//! differences: the paper's 9-state model (Nie et al., ICMCE 2024, Eqs. 7–8) with
//! x = [u, v, w, p, q, r, φ, θ, ψ] and u = [A1, B1, Pd, θ0, Pa, δr], y = x.
//!
//! # Rotor reduction
//! The perturbation method and the quasi-static treatment of the rotor follow Padfield,
//! *Helicopter Flight Dynamics*, ch. 4 (§4.2: derivatives by perturbing each state and control
//! in turn about trim, rotor states eliminated as fast modes). For every perturbed (x, u):
//!
//! - the actuators are bypassed: their positions are set to the perturbed controls;
//! - the body velocity, rates and attitude are set (the attitude quaternion is rebuilt from the
//!   perturbed Euler angles) and frozen, with rotor speed and engine held at trim and the
//!   governor balanced every revolution exactly as [`periodic::converge`] does;
//! - blade flap, rotor inflow and propeller inflow (the periodic states: every unfrozen state
//!   but the azimuth) are put at their periodic state by one Newton step on the rotor's
//!   one-revolution map Φ, then run for one averaging revolution (after
//!   [`LinearizeOptions::settle_revolutions`], default 0). Once per linearisation, about the
//!   trim state c (already periodic: the trim's own periodic solution; settling it 6 more
//!   revolutions first leaves the residuals below unchanged to three digits), the map's
//!   Jacobian M = ∂Φ/∂x and the averaged derivative's G = ∂ẋ/∂x in the periodic states are
//!   taken by forward differences, one revolution per periodic state (blade flap angles
//!   1e-4 rad, flap rates 1e-4 rad times Ω — a once-per-revolution flap of that amplitude —,
//!   inflows 1e-5: a tenth of the periodic-state offsets the perturbed points produce, large
//!   against rounding and small against the trim values; ten times larger or smaller steps
//!   move the residuals below by at most 0.00001). Every perturbed point runs one revolution
//!   from c, x₁ = Φ(c), and starts its averaging revolution at x* = c + (I − M)⁻¹ (x₁ − c);
//!   the averaged derivative is then corrected by that revolution's own residual,
//!   ẋ + G (I − M)⁻¹ (Φ(x*) − x*), the next Newton step taken to first order at no cost.
//!   (Taking the derivative to first order from x₁ alone, without the averaging revolution,
//!   leaves errors up to 0.03 in the cross-coupling entries: the averaged derivative is not
//!   linear enough in the rotor state over the points' offsets.)
//!   Both points of a central difference are predicted from their own revolution: the Newton
//!   residuals, of second order in h, then cancel in the difference. The x − h point predicted
//!   instead from the x + h one, c + (I − M)⁻¹ (2 (Φ(c) − c) − (x₁ − c)), would save one
//!   revolution of four per variable but leaves up to 0.0006 (14 and 68 m/s).
//!
//!   The slowest rotor transient, the coupled flap–inflow response to a body rate, decays by
//!   about 0.3 per revolution: settling from the trim state alone (the earlier method: 6
//!   revolutions, the x − h point from the x + h one's state reflected about c for 2 more, 157
//!   revolutions per linearisation) left residuals of 0.0023 in hover, 0.013 at 14 m/s, 0.031
//!   at 24 m/s, 0.0010 at 40 m/s and 0.0004 at 68 m/s against 30 settle revolutions (the
//!   measure of [`step_check`]). The prediction leaves 0.000004, 0.00007, 0.00009, 0.00002 and
//!   0.00036, in 76 revolutions: one for c, one per periodic state (15 on the default aircraft:
//!   five blades' flap angles and rates, λ0 λ1s λ1c, two propellers' inflow) and two per
//!   perturbed point, 14 440 derivative evaluations in hover instead of 29 704 (−51 %);
//!   [`step_check`] measures the residual against one more revolution settled before the
//!   averaging one. The revolutions from c are independent jobs, and so are the points'
//!   averaging revolutions once M is known ([`Linearization`]'s two stages);
//! - u̇ … ṙ are the body accelerations averaged over the following revolution (the plant's
//!   [`rigid_body::VELOCITY`] and [`rigid_body::RATES`] rows), φ̇ θ̇ ψ̇ follow from p, q, r and (φ, θ) through the 3-2-1
//!   Euler kinematics (Etkin & Reid, *Dynamics of Flight*, ch. 4):
//!   φ̇ = p + (q sin φ + r cos φ) tan θ, θ̇ = q cos φ − r sin φ, ψ̇ = (q sin φ + r cos φ) / cos θ.
//!
//! [`ModelOrder::Full`] keeps the main-rotor inflow λ0, λ1s, λ1c and the drivetrain — rotor
//! speed Ω with the engine torque and governor integral that govern it — as states (15 in all):
//! they are perturbed directly and held while only blade flap and propeller inflow, the
//! periodic states then, are predicted as above (97 revolutions instead of 217; residual
//! against 30 settle revolutions at most 0.0007, at 68 m/s, where settling left 0.011), with
//! no drivetrain rebalancing; their rows are the plant's own averaged derivatives. (With
//! the engine torque held instead, the Ω row would be that of an ungoverned rotor, a 1.5 s
//! mode that the governed aircraft does not have, and the heave and yaw modes would move far
//! from the quasi-static model's.) Blade flap stays quasi-static. The inflow is not slow
//! against the roll subsidence (τ ≈ 0.05–0.07 s against 0.1 s in hover), so the two models'
//! roll damping differs; the slower body modes agree.
//!
//! # Steps
//! Central differences, f'(x) ≈ (f(x + h) − f(x − h)) / 2h, truncation error O(h²). The default
//! steps ([`LinearizeOptions::default`]) are small against the trim (0.05 m/s, 0.005 rad/s,
//! 0.002 rad for attitudes and controls) but give difference signals far above the periodic
//! solution's residual; [`step_check`] verifies both by halving every step and by settling one
//! more revolution before the averaging one, against [`STEP_CHECK_TOLERANCE`]. (Halving
//! changes the model by 0.002 in hover, 0.027 at 14 m/s, 0.003 at 24 m/s, 0.008 at 40 m/s and
//! 0.026 at 68 m/s — small cross-coupling entries, ∂ṙ/∂Pa and ∂u̇/∂δr, in the worst cases —,
//! as it did with the settled points: a property of the plant, not of the rotor reduction.)

use crate::controls::Controls;
use crate::drivetrain::DrivetrainState;
use crate::lpv::STATES;
use crate::nonlinear::NonlinearPlant;
use crate::parallel;
use crate::periodic::{self, PeriodicOptions};
use crate::plant::{Environment, Plant};
use crate::point_state::PointState;
use crate::rigid_body;
use crate::trim::Trim;
use nalgebra::{Complex, DMatrix, DVector, SVector, Schur};
use serde::Serialize;
use std::ops::Range;
use thiserror::Error;

/// The states of the 9-state rigid-body model, with units, in the order of the model.
pub const RIGID_BODY_STATE_NAMES: [&str; 9] = [
    "u_m_s",
    "v_m_s",
    "w_m_s",
    "p_rad_s",
    "q_rad_s",
    "r_rad_s",
    "phi_rad",
    "theta_rad",
    "psi_rad",
];

/// The extra states of [`ModelOrder::Full`] (inflow non-dimensional by ΩR), in the plant's
/// order of the drivetrain states.
pub const FULL_EXTRA_STATE_NAMES: [&str; 6] = [
    "lambda0",
    "lambda1s",
    "lambda1c",
    "rotor_speed_rad_s",
    "engine_torque_n_m",
    "governor_integral_rad",
];

/// Largest change of any derivative (in the measure of [`step_check`]) accepted when the steps
/// are halved or the periodic solutions settled further.
pub const STEP_CHECK_TOLERANCE: f64 = 0.01;

/// The full model's inflow λ0, λ1s, λ1c in its state (after the nine point states).
pub const FULL_INFLOW: Range<usize> = STATES..STATES + 3;
/// The full model's rotor speed, engine torque and governor integral in its state (after the
/// inflow).
pub const FULL_DRIVETRAIN: Range<usize> = FULL_INFLOW.end..FULL_INFLOW.end + DrivetrainState::LEN;

/// Which states the model keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ModelOrder {
    /// The 9-state quasi-static model of the paper.
    RigidBody,
    /// The 9 states plus main-rotor inflow λ0, λ1s, λ1c, rotor speed Ω and the governed
    /// engine (torque, governor integral); blade flap quasi-static.
    Full,
}

impl ModelOrder {
    /// Number of states of the model.
    pub fn state_count(self) -> usize {
        match self {
            Self::RigidBody => STATES,
            Self::Full => FULL_DRIVETRAIN.end,
        }
    }

    /// State names with units.
    pub fn state_names(self) -> Vec<String> {
        let extra: &[&str] = match self {
            Self::RigidBody => &[],
            Self::Full => &FULL_EXTRA_STATE_NAMES,
        };
        RIGID_BODY_STATE_NAMES
            .iter()
            .chain(extra)
            .map(|s| s.to_string())
            .collect()
    }
}

/// Eigenvalues of a square matrix from its real Schur form (`None` if the iteration does not
/// converge).
pub fn eigenvalues(a: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    let schur = Schur::try_new(a.clone(), f64::EPSILON, 10_000)?;
    Some(schur.complex_eigenvalues().iter().copied().collect())
}

/// Step sizes and settling of a linearisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearizeOptions {
    /// Steps of u, v, w (m/s), p, q, r (rad/s), φ, θ, ψ (rad).
    pub state_step: [f64; 9],
    /// Step of every control (rad).
    pub input_step_rad: f64,
    /// Revolutions run from every perturbed point's predicted periodic state before its
    /// averaging revolution (see the module documentation).
    pub settle_revolutions: usize,
    pub order: ModelOrder,
    /// Step of λ0, λ1s, λ1c ([`ModelOrder::Full`] only).
    pub inflow_step: f64,
    /// Step of the rotor speed (rad/s, [`ModelOrder::Full`] only).
    pub rotor_speed_step_rad_s: f64,
    /// Step of the engine torque (N m, [`ModelOrder::Full`] only).
    pub engine_torque_step_n_m: f64,
    /// Step of the governor integral (rad, [`ModelOrder::Full`] only).
    pub governor_integral_step_rad: f64,
}

impl Default for LinearizeOptions {
    fn default() -> Self {
        Self {
            state_step: [0.05, 0.05, 0.05, 0.005, 0.005, 0.005, 0.002, 0.002, 0.002],
            input_step_rad: 0.002,
            settle_revolutions: 0,
            order: ModelOrder::RigidBody,
            inflow_step: 1e-4,
            rotor_speed_step_rad_s: 0.05,
            engine_torque_step_n_m: 50.0,
            governor_integral_step_rad: 1e-3,
        }
    }
}

impl LinearizeOptions {
    /// The same options with every step halved.
    pub fn halved(&self) -> Self {
        Self {
            state_step: self.state_step.map(|h| 0.5 * h),
            input_step_rad: 0.5 * self.input_step_rad,
            inflow_step: 0.5 * self.inflow_step,
            rotor_speed_step_rad_s: 0.5 * self.rotor_speed_step_rad_s,
            engine_torque_step_n_m: 0.5 * self.engine_torque_step_n_m,
            governor_integral_step_rad: 0.5 * self.governor_integral_step_rad,
            ..*self
        }
    }

    /// The state steps in model order.
    fn state_steps(&self) -> Vec<f64> {
        let mut s = self.state_step.to_vec();
        if self.order == ModelOrder::Full {
            s.extend([
                self.inflow_step,
                self.inflow_step,
                self.inflow_step,
                self.rotor_speed_step_rad_s,
                self.engine_torque_step_n_m,
                self.governor_integral_step_rad,
            ]);
        }
        s
    }
}

/// A linear model with the names of its states and inputs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinearModel {
    /// ∂ẋ/∂x (state_names × state_names).
    pub a: DMatrix<f64>,
    /// ∂ẋ/∂u (state_names × input_names).
    pub b: DMatrix<f64>,
    pub state_names: Vec<String>,
    pub input_names: Vec<String>,
    /// The trim point, in the order of `state_names`.
    pub x0: Vec<f64>,
    /// The trim controls.
    pub u0: Controls,
    pub order: ModelOrder,
}

impl LinearModel {
    fn index(names: &[String], name: &str) -> Option<usize> {
        names.iter().position(|n| n == name)
    }

    /// The A entry ∂(d row/dt)/∂col by state names (`"w_m_s"`, `"theta_rad"`).
    pub fn a_entry(&self, row: &str, col: &str) -> Option<f64> {
        let i = Self::index(&self.state_names, row)?;
        let j = Self::index(&self.state_names, col)?;
        Some(self.a[(i, j)])
    }

    /// The B entry ∂(d row/dt)/∂input by names (`"w_m_s"`, `"theta0_rad"`).
    pub fn b_entry(&self, row: &str, input: &str) -> Option<f64> {
        let i = Self::index(&self.state_names, row)?;
        let j = Self::index(&self.input_names, input)?;
        Some(self.b[(i, j)])
    }

    /// Eigenvalues of A (real Schur form); `None` if the decomposition does not converge.
    pub fn eigenvalues(&self) -> Option<Vec<Complex<f64>>> {
        eigenvalues(&self.a)
    }

    /// [A B] as CSV: a header `state,<state names>,<input names>`, then one row per state
    /// derivative, named by its state.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("state");
        for n in self.state_names.iter().chain(&self.input_names) {
            s.push(',');
            s.push_str(n);
        }
        s.push('\n');
        for (i, name) in self.state_names.iter().enumerate() {
            s.push_str(name);
            for v in self.a.row(i).iter().chain(self.b.row(i).iter()) {
                s.push_str(&format!(",{v}"));
            }
            s.push('\n');
        }
        s
    }
}

/// How much the derivatives change when every step is halved, and when one more revolution is
/// settled before every averaging one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepCheck {
    /// Largest change of an [A B] entry between the default and halved steps, in the measure
    /// described at [`step_check`].
    pub max_relative_change: f64,
    /// (state derivative, perturbed state or input) of that entry.
    pub worst: (String, String),
    /// The same measure between the given settle revolutions and one more: the periodic
    /// solution's residual relative to the difference signal.
    pub max_settle_change: f64,
    pub worst_settle: (String, String),
}

impl StepCheck {
    /// Whether both changes are within [`STEP_CHECK_TOLERANCE`].
    pub fn passes(&self) -> bool {
        self.max_relative_change <= STEP_CHECK_TOLERANCE
            && self.max_settle_change <= STEP_CHECK_TOLERANCE
    }
}

/// Why a linearisation failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LinearizeError {
    #[error("linearisation option `{name}` = {value} must be finite and positive")]
    BadOption { name: &'static str, value: f64 },
    #[error("the trim state has {found} entries, the plant {expected}")]
    StateLength { expected: usize, found: usize },
    #[error("the trim pitch attitude {pitch_rad} rad is at the Euler-angle singularity")]
    EulerSingularity { pitch_rad: f64 },
    #[error("the derivative is not finite when `{perturbed}` is perturbed")]
    NonFinite { perturbed: String },
    #[error("the rotor's one-revolution map has an eigenvalue 1: no isolated periodic solution")]
    NotContracting,
    #[error("the derivative function returned {found} values for {expected} states")]
    OutputLength { expected: usize, found: usize },
}

/// The perturbed points of central differences about (x0, u0), one step per state and per
/// input, and the Jacobians A = ∂f/∂x, B = ∂f/∂u from the derivatives f(x, u) at them. The
/// points are independent, to be evaluated in any order or in parallel; the Jacobians are
/// assembled in the points' order, so that the result does not depend on how they were run.
#[derive(Debug, Clone, Copy)]
pub struct CentralDifferences<'a> {
    pub x0: &'a [f64],
    pub u0: &'a [f64],
    pub x_step: &'a [f64],
    pub u_step: &'a [f64],
}

impl CentralDifferences<'_> {
    /// Number of perturbed points: two per state and per input.
    pub fn len(&self) -> usize {
        2 * (self.x0.len() + self.u0.len())
    }

    /// Whether there is nothing to perturb.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Which variable point `k` perturbs (`x[j]` or `u[j]`), its step and sign: points
    /// 2j, 2j + 1 are x[j] + h, x[j] − h, then the inputs' likewise.
    fn variable(&self, k: usize) -> (bool, usize, f64, f64) {
        let (j, sign) = (k / 2, if k.is_multiple_of(2) { 1.0 } else { -1.0 });
        let n = self.x0.len();
        if j < n {
            (true, j, self.x_step[j], sign)
        } else {
            (false, j - n, self.u_step[j - n], sign)
        }
    }

    /// The perturbed (x, u) of point `k` (`k < len()`).
    pub fn point(&self, k: usize) -> (Vec<f64>, Vec<f64>) {
        let (is_x, j, h, sign) = self.variable(k);
        let mut xp = self.x0.to_vec();
        let mut up = self.u0.to_vec();
        if is_x {
            xp[j] += sign * h;
        } else {
            up[j] += sign * h;
        }
        (xp, up)
    }

    /// A and B from the derivatives at the points in their order, taken until the first that
    /// has the wrong length or is not finite, which is reported (the perturbed variable as
    /// `x[j]` or `u[j]`).
    pub fn jacobians(
        &self,
        derivatives: impl IntoIterator<Item = Vec<f64>>,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>), LinearizeError> {
        let n = self.x0.len();
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, self.u0.len());
        let mut plus = Vec::new();
        for (k, d) in derivatives.into_iter().enumerate().take(self.len()) {
            let (is_x, j, h, _) = self.variable(k);
            if d.len() != n {
                return Err(LinearizeError::OutputLength {
                    expected: n,
                    found: d.len(),
                });
            }
            if !d.iter().all(|v| v.is_finite()) {
                return Err(LinearizeError::NonFinite {
                    perturbed: if is_x {
                        format!("x[{j}]")
                    } else {
                        format!("u[{j}]")
                    },
                });
            }
            if k.is_multiple_of(2) {
                plus = d;
                continue;
            }
            let mut column = if is_x {
                a.column_mut(j)
            } else {
                b.column_mut(j)
            };
            for ((c, p), q) in column.iter_mut().zip(&plus).zip(&d) {
                *c = (p - q) / (2.0 * h);
            }
        }
        Ok((a, b))
    }
}

/// Central-difference Jacobians A = ∂f/∂x, B = ∂f/∂u of `f(x, u) -> ẋ` about (x0, u0), with one
/// step per state and per input ([`CentralDifferences`], evaluated in order on this thread).
/// `f` must return `x0.len()` values. A non-finite derivative is reported with the perturbed
/// variable as `x[j]` or `u[j]`.
pub fn central_differences<F>(
    mut f: F,
    x0: &[f64],
    u0: &[f64],
    x_step: &[f64],
    u_step: &[f64],
) -> Result<(DMatrix<f64>, DMatrix<f64>), LinearizeError>
where
    F: FnMut(&[f64], &[f64]) -> Vec<f64>,
{
    let cd = CentralDifferences {
        x0,
        u0,
        x_step,
        u_step,
    };
    cd.jacobians((0..cd.len()).map(|k| {
        let (x, u) = cd.point(k);
        f(&x, &u)
    }))
}

/// 3-2-1 Euler-angle rates (φ̇, θ̇, ψ̇) from body rates and (φ, θ).
pub fn euler_rates(p: f64, q: f64, r: f64, phi: f64, theta: f64) -> [f64; 3] {
    let (s, c) = phi.sin_cos();
    let a = q * s + r * c;
    [p + a * theta.tan(), q * c - r * s, a / theta.cos()]
}

/// Step of a blade's flap angle in the one-revolution map's Jacobian (rad).
const MONODROMY_FLAP_STEP_RAD: f64 = 1e-4;
/// Step of an inflow state (main-rotor λ0, λ1s, λ1c, propeller λi, non-dimensional) and of any
/// other periodic state in the one-revolution map's Jacobian.
const MONODROMY_INFLOW_STEP: f64 = 1e-5;

/// One revolution of the rotor from a start of [`Linearization`]'s: the periodic states at its
/// end and the model's ẋ averaged over it. The result of one job ([`Linearization::revolve`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Revolution {
    /// The periodic states (see the module documentation) at the end of the revolution.
    periodic: Vec<f64>,
    /// The model's ẋ averaged over the revolution.
    derivative: Vec<f64>,
}

/// The plant, the periodic states and the center the perturbed points start from.
struct Problem<'a> {
    plant: &'a NonlinearPlant,
    env: Environment,
    periodic_options: PeriodicOptions,
    frozen: Vec<bool>,
    /// The periodic states: the unfrozen ones but the azimuth (blade flap angles and rates,
    /// the main rotor's inflow in [`ModelOrder::RigidBody`], propeller inflow).
    periodic: Vec<usize>,
    /// Their steps in the one-revolution map's Jacobian.
    periodic_step: Vec<f64>,
    /// The trim state, with the actuators at the trim controls: every run starts from it.
    center: Vec<f64>,
    order: ModelOrder,
    /// The main rotor's inflow λ0, λ1s, λ1c in the plant state.
    inflow: Range<usize>,
    /// The rotor speed, engine torque and governor integral in the plant state.
    drivetrain: Range<usize>,
}

impl<'a> Problem<'a> {
    fn new(plant: &'a NonlinearPlant, trim: &Trim, opts: &LinearizeOptions) -> Self {
        let inflow = plant.rotor_inflow(0);
        let drivetrain = plant.layout.drivetrain_state();
        let mut frozen = periodic::frozen_mask(plant);
        if opts.order == ModelOrder::Full {
            frozen[inflow.clone()].fill(true);
            frozen[drivetrain.clone()].fill(true);
        }
        let azimuth = plant.layout.azimuth();
        let periodic: Vec<usize> = (0..frozen.len())
            .filter(|&i| !frozen[i] && i != azimuth)
            .collect();
        // Flap rates by the flap step at the rotor's angular rate: a once-per-revolution flap
        // of the flap step's amplitude.
        let omega = plant
            .drivetrain_state(&trim.state)
            .rotor_speed_rad_s
            .abs()
            .max(1.0);
        let mut step = vec![MONODROMY_INFLOW_STEP; frozen.len()];
        for (rotor, &start) in plant.aircraft.rotors.iter().zip(&plant.layout.rotors) {
            let flap = rotor.flap_states();
            let rates = rotor.flap_rate_states();
            step[start + flap.start..start + flap.end].fill(MONODROMY_FLAP_STEP_RAD);
            step[start + rates.start..start + rates.end].fill(MONODROMY_FLAP_STEP_RAD * omega);
        }
        let periodic_step = periodic.iter().map(|&i| step[i]).collect();
        let periodic_options = PeriodicOptions {
            settle_revolutions: 0,
            balance_drivetrain: opts.order == ModelOrder::RigidBody,
            ..PeriodicOptions::default()
        };
        let mut center = trim.state.clone();
        plant.set_actuator_positions(&mut center, &trim.controls);
        Self {
            plant,
            env: trim.environment,
            periodic_options,
            frozen,
            periodic,
            periodic_step,
            center,
            order: opts.order,
            inflow,
            drivetrain,
        }
    }

    /// The model's state vector at the center.
    fn x0(&self) -> Vec<f64> {
        let mut x = rigid_body_point(self.plant, &self.center).to_vec();
        if self.order == ModelOrder::Full {
            x.extend_from_slice(&self.center[self.inflow.clone()]);
            x.extend_from_slice(&self.center[self.drivetrain.clone()]);
        }
        x
    }

    /// The center with the model state `z` set: the start of the perturbed point at `z`.
    fn start(&self, z: &[f64]) -> Vec<f64> {
        let plant = self.plant;
        let mut x = self.center.clone();
        let mut rb = plant.rigid_body(&x);
        PointState::from_slice(z).apply_to(&mut rb);
        plant.set_rigid_body(&mut x, &rb);
        if self.order == ModelOrder::Full {
            x[self.inflow.clone()].copy_from_slice(&z[FULL_INFLOW]);
            x[self.drivetrain.clone()].copy_from_slice(&z[FULL_DRIVETRAIN]);
        }
        x
    }

    /// The periodic states of `x`.
    fn periodic_of(&self, x: &[f64]) -> Vec<f64> {
        self.periodic.iter().map(|&i| x[i]).collect()
    }

    /// `x` after `settle` revolutions at controls `u`.
    fn settled(&self, x: &[f64], u: &[f64], settle: usize) -> Vec<f64> {
        let opts = PeriodicOptions {
            settle_revolutions: settle.saturating_sub(1),
            ..self.periodic_options
        };
        let controls = Controls::from_slice(u);
        periodic::converge_masked(
            self.plant,
            x,
            &controls,
            &self.env,
            &opts,
            &self.frozen,
            false,
        )
        .state
    }

    /// The model's ẋ averaged over one revolution from `x` at model state `z` and controls
    /// `u`, and the periodic states at its end.
    fn run(&self, x: &[f64], z: &[f64], u: &[f64]) -> Revolution {
        let controls = Controls::from_slice(u);
        let sol = periodic::converge_masked(
            self.plant,
            x,
            &controls,
            &self.env,
            &self.periodic_options,
            &self.frozen,
            false,
        );
        let md = &sol.mean_derivative;
        let mut out = Vec::with_capacity(self.order.state_count());
        out.extend_from_slice(&md[rigid_body::VELOCITY]);
        out.extend_from_slice(&md[rigid_body::RATES]);
        out.extend(PointState::from_slice(z).euler_rates());
        if self.order == ModelOrder::Full {
            out.extend_from_slice(&md[self.inflow.clone()]);
            out.extend_from_slice(&md[self.drivetrain.clone()]);
        }
        Revolution {
            periodic: self.periodic_of(&sol.state),
            derivative: out,
        }
    }
}

fn check_options(
    plant: &NonlinearPlant,
    trim: &Trim,
    opts: &LinearizeOptions,
) -> Result<(), LinearizeError> {
    let positive = |name, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(LinearizeError::BadOption { name, value: v })
        }
    };
    for h in opts.state_step {
        positive("state_step", h)?;
    }
    positive("input_step_rad", opts.input_step_rad)?;
    if opts.order == ModelOrder::Full {
        positive("inflow_step", opts.inflow_step)?;
        positive("rotor_speed_step_rad_s", opts.rotor_speed_step_rad_s)?;
        positive("engine_torque_step_n_m", opts.engine_torque_step_n_m)?;
        positive(
            "governor_integral_step_rad",
            opts.governor_integral_step_rad,
        )?;
    }
    if trim.state.len() != plant.layout.len {
        return Err(LinearizeError::StateLength {
            expected: plant.layout.len,
            found: trim.state.len(),
        });
    }
    let (_, theta, _) = plant.rigid_body(&trim.state).euler_rad();
    // Keep θ ± step away from ±90° (cos θ > 1e-3).
    if theta.cos() - opts.state_step[PointState::PITCH] < 1e-3 {
        return Err(LinearizeError::EulerSingularity { pitch_rad: theta });
    }
    Ok(())
}

/// The nine rigid-body point states [u, v, w, p, q, r, φ, θ, ψ] of a plant state.
pub fn rigid_body_point(plant: &NonlinearPlant, state: &[f64]) -> [f64; 9] {
    SVector::from(PointState::of_rigid_body(&plant.rigid_body(state))).into()
}

/// The linear model of `plant` about `trim` (see the module documentation), its revolutions
/// on every core ([`parallel::map`]): the same numbers as on one.
pub fn linearize(
    plant: &NonlinearPlant,
    trim: &Trim,
    opts: &LinearizeOptions,
) -> Result<LinearModel, LinearizeError> {
    linearize_on(plant, trim, opts, parallel::available_threads())
}

/// [`linearize`] on `threads` threads.
fn linearize_on(
    plant: &NonlinearPlant,
    trim: &Trim,
    opts: &LinearizeOptions,
    threads: usize,
) -> Result<LinearModel, LinearizeError> {
    let l = Linearization::new(plant, trim, opts)?;
    let revolutions = parallel::map(l.revolutions(), threads, |k| l.revolve(k));
    let prediction = l.predict(revolutions)?;
    let derivatives = parallel::map(l.points(), threads, |k| l.evaluate(&prediction, k));
    l.model(derivatives)
}

/// One linearisation split into its runs, in two stages of independent jobs to be run in any
/// order, on any thread: the revolutions from the center ([`Self::revolve`]), from which
/// [`Self::predict`] takes the one-revolution map and every point's predicted periodic state,
/// then the perturbed points from those ([`Self::evaluate`]), from whose derivatives
/// [`Self::model`] assembles the model in a fixed order. [`linearize`] and the point models of
/// many conditions ([`crate::point_model`]) share it.
pub struct Linearization<'a> {
    problem: Problem<'a>,
    /// The model's state at trim.
    x0: Vec<f64>,
    u0: Controls,
    /// The trim controls as an array, in the order of [`Controls::NAMES`].
    u0_array: [f64; Controls::COUNT],
    x_step: Vec<f64>,
    u_step: [f64; Controls::COUNT],
    /// Revolutions settled from a predicted periodic state before the averaging one.
    settle: usize,
}

/// The one-revolution map about the center and the predicted periodic state of every
/// perturbed point ([`Linearization::predict`]).
#[derive(Debug, Clone)]
pub struct Prediction {
    /// LU factors of I − M, M = ∂Φ/∂x the one-revolution map's Jacobian in the periodic
    /// states.
    lu: nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
    /// G: the model's ẋ averaged over a revolution by the periodic states at its start.
    g: DMatrix<f64>,
    /// Every perturbed point's predicted periodic state, as its offset from the center's.
    offsets: Vec<DVector<f64>>,
}

impl<'a> Linearization<'a> {
    /// Checks the options and the trim against the plant.
    pub fn new(
        plant: &'a NonlinearPlant,
        trim: &Trim,
        opts: &LinearizeOptions,
    ) -> Result<Self, LinearizeError> {
        check_options(plant, trim, opts)?;
        let problem = Problem::new(plant, trim, opts);
        Ok(Self {
            x0: problem.x0(),
            u0: trim.controls,
            u0_array: trim.controls.to_array(),
            x_step: opts.state_steps(),
            u_step: [opts.input_step_rad; Controls::COUNT],
            settle: opts.settle_revolutions,
            problem,
        })
    }

    fn differences(&self) -> CentralDifferences<'_> {
        CentralDifferences {
            x0: &self.x0,
            u0: &self.u0_array,
            x_step: &self.x_step,
            u_step: &self.u_step,
        }
    }

    /// Number of first-stage jobs: the center's revolution, one per periodic state (the
    /// columns of the one-revolution map's Jacobian), then one per perturbed point.
    pub fn revolutions(&self) -> usize {
        1 + self.problem.periodic.len() + self.differences().len()
    }

    /// Revolution `k` (`k < revolutions()`): one revolution from the center, with one periodic
    /// state or one model variable perturbed (see [`Self::revolutions`]).
    pub fn revolve(&self, k: usize) -> Revolution {
        let p = &self.problem;
        let n = p.periodic.len();
        if k <= n {
            let mut x = p.start(&self.x0);
            if k > 0 {
                x[p.periodic[k - 1]] += p.periodic_step[k - 1];
            }
            p.run(&x, &self.x0, &self.u0_array)
        } else {
            let (z, u) = self.differences().point(k - 1 - n);
            p.run(&p.start(&z), &z, &u)
        }
    }

    /// The one-revolution map's Jacobian M and the mean derivative's G by forward differences
    /// of the first revolutions against the center's, and every point's periodic state
    /// predicted by one Newton step from the center, c + (I − M)⁻¹ (Φ(c) − c).
    pub fn predict(
        &self,
        revolutions: impl IntoIterator<Item = Revolution>,
    ) -> Result<Prediction, LinearizeError> {
        let p = &self.problem;
        let n = p.periodic.len();
        let revolutions: Vec<Revolution> = revolutions.into_iter().collect();
        if revolutions.len() != self.revolutions() {
            return Err(LinearizeError::OutputLength {
                expected: self.revolutions(),
                found: revolutions.len(),
            });
        }
        let base = &revolutions[0];
        let mut m = DMatrix::identity(n, n);
        let mut g = DMatrix::zeros(base.derivative.len(), n);
        for (j, r) in revolutions[..=n].iter().enumerate() {
            let finite = r
                .periodic
                .iter()
                .chain(&r.derivative)
                .all(|v| v.is_finite());
            if !finite {
                return Err(LinearizeError::NonFinite {
                    perturbed: match j {
                        0 => "none (the center)".to_string(),
                        j => format!("rotor state {}", p.periodic[j - 1]),
                    },
                });
            }
            if j == 0 {
                continue;
            }
            let h = p.periodic_step[j - 1];
            for i in 0..n {
                m[(i, j - 1)] -= (r.periodic[i] - base.periodic[i]) / h;
            }
            for i in 0..g.nrows() {
                g[(i, j - 1)] = (r.derivative[i] - base.derivative[i]) / h;
            }
        }
        let lu = m.lu();
        if !lu.is_invertible() {
            return Err(LinearizeError::NotContracting);
        }
        let center = p.periodic_of(&p.center);
        let offsets = revolutions[n + 1..]
            .iter()
            .map(|r| {
                let b =
                    DVector::from_iterator(n, r.periodic.iter().zip(&center).map(|(x, c)| x - c));
                lu.solve(&b).unwrap_or_else(|| b.map(|_| f64::NAN))
            })
            .collect();
        Ok(Prediction { lu, g, offsets })
    }

    /// Number of second-stage jobs: the perturbed points of [`CentralDifferences`].
    pub fn points(&self) -> usize {
        self.differences().len()
    }

    /// The model's ẋ at perturbed point `k` (`k < points()`, the order of
    /// [`CentralDifferences`]): averaged over one revolution from its predicted periodic state
    /// (after [`LinearizeOptions::settle_revolutions`]), corrected by that revolution's own
    /// residual, G (I − M)⁻¹ (Φ(x) − x).
    pub fn evaluate(&self, prediction: &Prediction, k: usize) -> Vec<f64> {
        let p = &self.problem;
        let (z, u) = self.differences().point(k);
        let mut x = p.start(&z);
        for (&i, o) in p.periodic.iter().zip(prediction.offsets[k].iter()) {
            x[i] += o;
        }
        if self.settle > 0 {
            x = p.settled(&x, &u, self.settle);
        }
        let r = p.run(&x, &z, &u);
        let start = p.periodic_of(&x);
        let residual = DVector::from_iterator(
            start.len(),
            r.periodic.iter().zip(&start).map(|(e, s)| e - s),
        );
        let newton = prediction
            .lu
            .solve(&residual)
            .unwrap_or_else(|| residual.map(|_| f64::NAN));
        let d = DVector::from_column_slice(&r.derivative) + &prediction.g * newton;
        d.iter().copied().collect()
    }

    /// The model from the derivatives at the perturbed points, in their order.
    pub fn model(
        &self,
        derivatives: impl IntoIterator<Item = Vec<f64>>,
    ) -> Result<LinearModel, LinearizeError> {
        let order = self.problem.order;
        let state_names = order.state_names();
        let input_names: Vec<String> = Controls::NAMES.iter().map(|n| format!("{n}_rad")).collect();
        let (a, b) = self
            .differences()
            .jacobians(derivatives)
            .map_err(|e| match e {
                LinearizeError::NonFinite { perturbed } => LinearizeError::NonFinite {
                    perturbed: rename(&perturbed, &state_names, &input_names),
                },
                e => e,
            })?;
        Ok(LinearModel {
            a,
            b,
            state_names,
            input_names,
            x0: self.x0.clone(),
            u0: self.u0,
            order,
        })
    }
}

/// `x[j]` / `u[j]` → the model's name of that variable.
fn rename(generic: &str, states: &[String], inputs: &[String]) -> String {
    let lookup = |prefix: &str, names: &[String]| {
        generic
            .strip_prefix(prefix)
            .and_then(|s| s.strip_suffix(']'))
            .and_then(|s| s.parse::<usize>().ok())
            .and_then(|j| names.get(j).cloned())
    };
    lookup("x[", states)
        .or_else(|| lookup("u[", inputs))
        .unwrap_or_else(|| generic.to_string())
}

/// Largest change between the [A B] of two models in a row-scaled relative measure: an entry's
/// change times its step h_j (the change of the difference signal) over the larger of the
/// entry's own signal |M_ij| h_j and 1 % of the row's largest signal max_k |M_ik| h_k. Entries
/// carrying at least 1 % of their row are thus compared relatively; smaller ones against 1 % of
/// the row, so that derivatives that are zero by symmetry do not count as noise.
fn compare(reference: &LinearModel, other: &LinearModel, steps: &[f64]) -> (f64, (usize, usize)) {
    let n = reference.a.nrows();
    let cols = reference.a.ncols() + reference.b.ncols();
    let entry = |m: &LinearModel, i: usize, j: usize| {
        if j < m.a.ncols() {
            m.a[(i, j)]
        } else {
            m.b[(i, j - m.a.ncols())]
        }
    };
    let mut worst = (0.0, (0, 0));
    for i in 0..n {
        let row_scale = (0..cols)
            .map(|j| (entry(reference, i, j) * steps[j]).abs())
            .fold(0.0, f64::max);
        if row_scale == 0.0 {
            continue;
        }
        for (j, &h) in steps.iter().enumerate().take(cols) {
            let own = (entry(reference, i, j) * h).abs();
            let change = ((entry(reference, i, j) - entry(other, i, j)) * h).abs()
                / own.max(0.01 * row_scale);
            if change > worst.0 {
                worst = (change, (i, j));
            }
        }
    }
    worst
}

/// Linearises with `opts`, with every step halved and with one more settle revolution, and
/// reports the largest changes (measure: see [`StepCheck`]; pass: [`StepCheck::passes`]).
pub fn step_check(
    plant: &NonlinearPlant,
    trim: &Trim,
    opts: &LinearizeOptions,
) -> Result<StepCheck, LinearizeError> {
    let reference = linearize(plant, trim, opts)?;
    let halved = linearize(plant, trim, &opts.halved())?;
    let settled = linearize(
        plant,
        trim,
        &LinearizeOptions {
            settle_revolutions: opts.settle_revolutions + 1,
            ..*opts
        },
    )?;
    let mut steps = opts.state_steps();
    steps.extend([opts.input_step_rad; Controls::COUNT]);
    let name = |(i, j): (usize, usize)| {
        let col = reference
            .state_names
            .iter()
            .chain(&reference.input_names)
            .nth(j)
            .cloned()
            .unwrap_or_default();
        (reference.state_names[i].clone(), col)
    };
    let (max_relative_change, w) = compare(&reference, &halved, &steps);
    let (max_settle_change, ws) = compare(&reference, &settled, &steps);
    Ok(StepCheck {
        max_relative_change,
        worst: name(w),
        max_settle_change,
        worst_settle: name(ws),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aircraft::Aircraft;
    use crate::rigid_body::STANDARD_GRAVITY_M_S2;
    use crate::trim::{self, TrimCondition};
    use std::sync::OnceLock;

    /// A damped pendulum on a cart-like system with product, trigonometric and exponential
    /// terms, and its exact Jacobians.
    fn analytic(x: &[f64], u: &[f64]) -> Vec<f64> {
        vec![
            x[1],
            -x[0].sin() - 0.3 * x[1] + x[0].cos() * u[0],
            x[0] * x[2] + u[1].exp() - x[1] * x[1],
        ]
    }

    fn analytic_jacobians(x: &[f64], u: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
        let a = DMatrix::from_row_slice(
            3,
            3,
            &[
                0.0,
                1.0,
                0.0,
                -x[0].cos() - x[0].sin() * u[0],
                -0.3,
                0.0,
                x[2],
                -2.0 * x[1],
                x[0],
            ],
        );
        let b = DMatrix::from_row_slice(3, 2, &[0.0, 0.0, x[0].cos(), 0.0, 0.0, u[1].exp()]);
        (a, b)
    }

    #[test]
    fn central_differences_reproduce_an_analytic_jacobian() {
        let x0 = [0.7, -0.4, 1.3];
        let u0 = [0.25, -0.6];
        let (a, b) =
            central_differences(analytic, &x0, &u0, &[1e-4; 3], &[1e-4; 2]).expect("finite");
        let (ae, be) = analytic_jacobians(&x0, &u0);
        let scale = ae.amax().max(be.amax());
        assert!((&a - &ae).amax() < 1e-8 * scale, "A {a} vs {ae}");
        assert!((&b - &be).amax() < 1e-8 * scale, "B {b} vs {be}");
    }

    #[test]
    fn central_differences_report_bad_functions() {
        let nan = |_: &[f64], u: &[f64]| vec![0.0, (u[0] - 1.0).ln()];
        let e = central_differences(nan, &[0.0, 0.0], &[1.0005], &[1e-3; 2], &[1e-3]).unwrap_err();
        assert_eq!(
            e,
            LinearizeError::NonFinite {
                perturbed: "u[0]".into()
            }
        );
        let short = |_: &[f64], _: &[f64]| vec![0.0];
        let e = central_differences(short, &[0.0, 0.0], &[], &[1e-3; 2], &[]).unwrap_err();
        assert_eq!(
            e,
            LinearizeError::OutputLength {
                expected: 2,
                found: 1
            }
        );
    }

    #[test]
    fn euler_rates_match_the_quaternion_kinematics() {
        // Differentiate the Euler angles of a quaternion advanced by the body rates.
        let (phi, theta, psi) = (0.3, -0.4, 1.1);
        let (p, q, r) = (0.2, -0.1, 0.35);
        let att = rigid_body::ned_from_body_euler(phi, theta, psi);
        let dt = 1e-6;
        let step = nalgebra::UnitQuaternion::from_scaled_axis(nalgebra::Vector3::new(p, q, r) * dt);
        let (phi2, theta2, psi2) = (att * step).euler_angles();
        let e = euler_rates(p, q, r, phi, theta);
        for (got, want) in
            e.iter()
                .zip([(phi2 - phi) / dt, (theta2 - theta) / dt, (psi2 - psi) / dt])
        {
            assert!((got - want).abs() < 1e-5, "{e:?}");
        }
    }

    /// The default aircraft trimmed in hover, shared by the tests below.
    fn hover() -> &'static (NonlinearPlant, Trim) {
        static HOVER: OnceLock<(NonlinearPlant, Trim)> = OnceLock::new();
        HOVER.get_or_init(|| {
            let plant = NonlinearPlant::new(Aircraft::default_aircraft());
            let t = trim::trim(&plant, &TrimCondition::level(0.0), None).expect("hover trims");
            (plant, t)
        })
    }

    /// The perturbed points run in parallel, in any order: the same model, bit for bit, as
    /// one thread running them in order.
    #[test]
    fn the_parallel_linearisation_equals_the_serial_one_exactly() {
        let (plant, t) = hover();
        let opts = LinearizeOptions::default();
        let l = Linearization::new(plant, t, &opts).expect("linearises");
        let prediction = l
            .predict((0..l.revolutions()).map(|k| l.revolve(k)))
            .expect("predicts");
        let serial = l
            .model((0..l.points()).map(|k| l.evaluate(&prediction, k)))
            .expect("linearises");
        for threads in [2, 3] {
            let m = linearize_on(plant, t, &opts, threads).expect("linearises");
            assert_eq!(m, serial, "{threads} threads");
        }
        assert_eq!(linearize(plant, t, &opts).expect("linearises"), serial);
    }

    /// One Newton step on the one-revolution map from the center lands on each perturbed
    /// point's periodic state (the state settled for 30 revolutions from the prediction):
    /// within 2e-3 of its offset from the center (measured: 3e-5 to 7e-4), where the first
    /// revolution's end misses it by 2.5 % to all of it.
    #[test]
    fn the_predicted_periodic_states_are_the_settled_ones() {
        let (plant, t) = hover();
        let l = Linearization::new(plant, t, &LinearizeOptions::default()).expect("linearises");
        let revolutions: Vec<Revolution> = (0..l.revolutions()).map(|k| l.revolve(k)).collect();
        let prediction = l.predict(revolutions.clone()).expect("predicts");
        let p = &l.problem;
        let first = 1 + p.periodic.len();
        let center = p.periodic_of(&p.center);
        // Each periodic state in units of its monodromy step.
        let distance = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .zip(&p.periodic_step)
                .map(|((a, b), h)| (a - b).abs() / h)
                .fold(0.0, f64::max)
        };
        let points = [
            2 * PointState::P,
            2 * PointState::W + 1,
            2 * (STATES + Controls::THETA0),
            2 * (STATES + Controls::B1) + 1,
        ];
        for k in points {
            let (z, u) = l.differences().point(k);
            let mut x = p.start(&z);
            for (&i, o) in p.periodic.iter().zip(prediction.offsets[k].iter()) {
                x[i] += o;
            }
            let predicted = p.periodic_of(&x);
            let settled = p.periodic_of(&p.settled(&x, &u, 30));
            let offset = distance(&settled, &center);
            let error = distance(&predicted, &settled);
            let unpredicted = distance(&revolutions[first + k].periodic, &settled);
            assert!(error < 2e-3 * offset, "point {k}: {error} of {offset}");
            assert!(
                unpredicted > 1e-2 * offset,
                "point {k}: {unpredicted} of {offset}"
            );
        }
    }

    #[test]
    fn bad_options_are_refused() {
        let (plant, t) = hover();
        let mut opts = LinearizeOptions::default();
        opts.state_step[PointState::W] = 0.0;
        assert!(matches!(
            linearize(plant, t, &opts),
            Err(LinearizeError::BadOption {
                name: "state_step",
                ..
            })
        ));
        let opts = LinearizeOptions {
            input_step_rad: f64::NAN,
            ..Default::default()
        };
        assert!(matches!(
            linearize(plant, t, &opts),
            Err(LinearizeError::BadOption {
                name: "input_step_rad",
                ..
            })
        ));
        let mut short = t.clone();
        short.state.pop();
        assert!(matches!(
            linearize(plant, &short, &LinearizeOptions::default()),
            Err(LinearizeError::StateLength { .. })
        ));
    }

    #[test]
    fn hover_model_of_the_default_aircraft_has_the_known_structure() {
        let (plant, t) = hover();
        let opts = LinearizeOptions::default();
        let m = linearize(plant, t, &opts).expect("linearises");
        assert_eq!(m.a.shape(), (9, 9));
        assert_eq!(m.b.shape(), (9, 6));
        let a = |r, c| m.a_entry(r, c).expect("state names");
        let b = |r, c| m.b_entry(r, c).expect("names");
        let g = STANDARD_GRAVITY_M_S2;
        let (phi0, theta0) = (m.x0[PointState::ROLL], m.x0[PointState::PITCH]);
        assert!((phi0 - t.roll_rad).abs() < 1e-9 && (theta0 - t.pitch_rad).abs() < 1e-9);
        // Gravity: ∂u̇/∂θ = −g cos θ0, ∂v̇/∂φ = g cos θ0 cos φ0 (≈ g cos θ0).
        let xt = a("u_m_s", "theta_rad");
        assert!((xt / (-g * theta0.cos()) - 1.0).abs() < 0.03, "∂u̇/∂θ {xt}");
        let yp = a("v_m_s", "phi_rad");
        assert!((yp / (g * theta0.cos()) - 1.0).abs() < 0.03, "∂v̇/∂φ {yp}");
        // Kinematics.
        assert!((a("phi_rad", "p_rad_s") - 1.0).abs() < 1e-9);
        let want = phi0.cos() / theta0.cos();
        assert!((a("psi_rad", "r_rad_s") - want).abs() < 1e-9);
        // Heave: damping Zw < 0; more collective accelerates the aircraft up (ẇ < 0).
        let zw = a("w_m_s", "w_m_s");
        assert!(zw < -0.1, "Zw {zw}");
        let z_theta0 = b("w_m_s", "theta0_rad");
        assert!(z_theta0 < -50.0, "∂ẇ/∂θ0 {z_theta0}");
        // Pd > 0 yaws the nose left.
        let n_pd = b("r_rad_s", "pd_rad");
        assert!(n_pd < 0.0, "∂ṙ/∂Pd {n_pd}");
        // Yaw angle enters nothing.
        let yaw = m.a.column(PointState::YAW);
        assert!(yaw.amax() < 1e-6, "{yaw}");
        let check = step_check(plant, t, &opts).expect("linearises");
        assert!(check.passes(), "{check:?}");
        let csv = m.to_csv();
        assert!(csv.starts_with("state,u_m_s,"), "{csv}");
        assert_eq!(csv.lines().count(), 10);
    }

    #[test]
    fn full_model_has_fast_stable_inflow_and_the_body_modes() {
        let (plant, t) = hover();
        let quasi = linearize(plant, t, &LinearizeOptions::default()).expect("linearises");
        let full = linearize(
            plant,
            t,
            &LinearizeOptions {
                order: ModelOrder::Full,
                ..Default::default()
            },
        )
        .expect("linearises");
        assert_eq!(full.a.shape(), (15, 15));
        assert_eq!(full.state_names[FULL_INFLOW.start], "lambda0");
        assert_eq!(full.state_names[FULL_DRIVETRAIN.start], "rotor_speed_rad_s");
        // Uniform inflow: τ ≈ 0.1 s in hover; the harmonics faster still.
        let l0 = full.a_entry("lambda0", "lambda0").expect("names");
        assert!((-20.0..-5.0).contains(&l0), "∂λ̇0/∂λ0 {l0}");
        for s in ["lambda1s", "lambda1c"] {
            let d = full.a_entry(s, s).expect("names");
            assert!(d < -5.0, "∂{s}/∂{s} {d}");
        }
        // The first-order engine of the aircraft file's 0.1 s lag: −1/lag, within 1 % (the
        // governor commands from rotor speed, not from the engine's own torque; the entry is
        // −10.0067 1/s).
        let q = full
            .a_entry("engine_torque_n_m", "engine_torque_n_m")
            .expect("names");
        assert!((q + 1.0 / 0.1).abs() < 0.01 / 0.1, "∂Q̇e/∂Qe {q}");
        // With the inflow a state, heave damping is the frozen-wake value, larger than the
        // quasi-static one.
        let zw_full = full.a_entry("w_m_s", "w_m_s").expect("names");
        let zw_quasi = quasi.a_entry("w_m_s", "w_m_s").expect("names");
        assert!(zw_full < 1.5 * zw_quasi, "Zw {zw_full} vs {zw_quasi}");
        // Each slow quasi-static eigenvalue — a fifth of the inflow harmonics' decay rate or
        // slower, where the quasi-static reduction holds — has a full-model eigenvalue near it.
        let harmonic_rate = ["lambda1s", "lambda1c"]
            .iter()
            .map(|s| -full.a_entry(s, s).expect("names"))
            .fold(f64::INFINITY, f64::min);
        let eq = quasi.eigenvalues().expect("Schur converges");
        let ef = full.eigenvalues().expect("Schur converges");
        let mut slow = 0;
        for e in eq.iter().filter(|e| e.norm() < 0.2 * harmonic_rate) {
            slow += 1;
            let nearest = ef.iter().map(|f| (f - e).norm()).fold(f64::MAX, f64::min);
            assert!(
                nearest < 0.02 + 0.05 * e.norm(),
                "quasi-static {e} has no full-model counterpart: {ef:?}"
            );
        }
        assert_eq!(slow, 8, "{eq:?} below {}", 0.2 * harmonic_rate);
    }
}
