//! The point model with the main rotor's blade flap in multiblade coordinates and its dynamic
//! inflow: the nine body states of the paper's model plus coning β0 and the disc tilts β1c, β1s
//! with their rates and the Pitt–Peters inflow λ0, λ1s, λ1c (18 states), for the body–rotor
//! coupling the quasi-static model drops: the roll and pitch responses of an offset-hinged rotor
//! to cyclic overshoot through the coupled body/regressing-flap mode (the 9-state model rises
//! monotonically and misses the peak), and the heave response to collective leads through the
//! inflow's lag (the quasi-static inflow gives half the initial heave acceleration).
//!
//! # Method
//! Multiblade (Coleman) coordinates and the constant-coefficient approximation: Johnson,
//! *Rotorcraft Aeromechanics* (2013), ch. 15 (multiblade transform) and ch. 16 (the averaged
//! linear model); Padfield, *Helicopter Flight Dynamics*, §3.2.1. For an N-bladed rotor
//! (N ≥ 3) blade k at azimuth ψk = ψ + 2πk/N flaps as
//! βk = β0 + Σn (βnc cos nψk + βns sin nψk) [+ βd (−1)^k for even N], an exact change of
//! coordinates q = T(ψ)⁻¹β with β̇ = T q̇ + Ω T′ q and β̈ = T q̈ + 2Ω T′ q̇ + Ω² T″ q.
//!
//! Along the trim's periodic orbit (body frozen, rotor states periodic) the plant's full
//! derivative — body free, coupled body–blade accelerations, inflow, propeller inflow and the
//! governed drivetrain — is differentiated by central differences in the coordinates
//! s = [u v w p q r φ θ ψ | q (N) | q̇ (N) | λ0 λ1s λ1c | Q_engine] at [`SAMPLES`] azimuths over
//! one revolution and averaged, with the propeller inflow settled to its equilibrium at every
//! evaluation (quasi-static, as in the 9-state model). The states kept are the body,
//! (β0, β1c, β1s) with their rates and the inflow; the higher flap harmonics are residualised,
//! s_f = −A_ff⁻¹(A_fk s_k + B_f u).
//! The rotor speed is held at trim (it is a scheduling parameter) with the engine torque
//! balancing the load, Ω̇ = 0 standing in the engine torque's row, as the 9-state model's
//! per-revolution drivetrain balance does.

use crate::controls::Controls;
use crate::integrator::Rk4;
use crate::linearize::{LinearizeError, LinearizeOptions, central_differences, rigid_body_point};
use crate::nonlinear::NonlinearPlant;
use crate::periodic;
use crate::plant::Plant;
use crate::point_state::PointState;
use crate::rigid_body;
use crate::trim::Trim;
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;
use std::ops::Range;

/// Body states kept (the paper's nine).
pub const BODY_STATES: usize = 9;
/// Rotor states kept: β0, β1c, β1s, their rates, and the inflow λ0, λ1s, λ1c.
pub const ROTOR_STATES: usize = 9;
/// States of the model.
pub const STATES: usize = BODY_STATES + ROTOR_STATES;
/// The multiblade flap angles β0, β1c, β1s (rad) in the model's state.
pub const FLAP: Range<usize> = BODY_STATES..BODY_STATES + MULTIBLADE_FLAP;
/// Their rates (rad/s).
pub const FLAP_RATES: Range<usize> = FLAP.end..FLAP.end + MULTIBLADE_FLAP;
/// The main-rotor inflow λ0, λ1s, λ1c (non-dimensional by ΩR) in the model's state.
pub const INFLOW: Range<usize> = FLAP_RATES.end..STATES;
/// The multiblade flap coordinates kept: β0, β1c, β1s.
const MULTIBLADE_FLAP: usize = 3;
/// Names of the rotor states, with units (inflow non-dimensional by ΩR), in model order after
/// the body states.
pub const ROTOR_STATE_NAMES: [&str; ROTOR_STATES] = [
    "beta0_rad",
    "beta1c_rad",
    "beta1s_rad",
    "beta0_dot_rad_s",
    "beta1c_dot_rad_s",
    "beta1s_dot_rad_s",
    "lambda0",
    "lambda1s",
    "lambda1c",
];
/// Azimuths sampled over the revolution for the average.
pub const SAMPLES: usize = 24;
/// Integration steps between samples along the orbit.
const SUBSTEPS: usize = 3;
/// Difference steps of the multiblade flap angles (rad) and rates (rad/s).
const FLAP_STEP_RAD: f64 = 1e-4;
const FLAP_RATE_STEP_RAD_S: f64 = 1e-3;

/// The 18-state model: A (18×18), B (18×6), the trim in model order (rotor states: the mean
/// over the orbit).
#[derive(Debug, Clone, PartialEq)]
pub struct FlapModel {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub x0: Vec<f64>,
}

/// The multiblade transform of an N-bladed rotor at one azimuth.
#[derive(Debug, Clone)]
struct Multiblade {
    /// β = T q (N×N), and T′ = dT/dψ, T″ = d²T/dψ².
    t: DMatrix<f64>,
    t1: DMatrix<f64>,
    t2: DMatrix<f64>,
    t_inv: DMatrix<f64>,
}

impl Multiblade {
    /// Columns: 1, then cos nψk, sin nψk for n = 1 … ⌊(N−1)/2⌋, then (−1)^k for even N.
    fn new(blades: usize, psi: f64) -> Option<Self> {
        let n = blades;
        let mut t = DMatrix::zeros(n, n);
        let mut t1 = DMatrix::zeros(n, n);
        let mut t2 = DMatrix::zeros(n, n);
        for k in 0..n {
            let psi_k = psi + 2.0 * PI * k as f64 / n as f64;
            t[(k, 0)] = 1.0;
            for h in 1..=(n - 1) / 2 {
                let hf = h as f64;
                let (s, c) = (hf * psi_k).sin_cos();
                let (ci, si) = (2 * h - 1, 2 * h);
                t[(k, ci)] = c;
                t[(k, si)] = s;
                t1[(k, ci)] = -hf * s;
                t1[(k, si)] = hf * c;
                t2[(k, ci)] = -hf * hf * c;
                t2[(k, si)] = -hf * hf * s;
            }
            if n.is_multiple_of(2) {
                t[(k, n - 1)] = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
            }
        }
        let t_inv = t.clone().try_inverse()?;
        Some(Self { t, t1, t2, t_inv })
    }
}

/// Where the model's coordinates live in the plant's state.
struct Layout {
    blades: usize,
    flap: usize,
    /// Plant indices of the non-flap variables: main-rotor inflow, and last the engine torque,
    /// whose equation is Ω̇ = 0 (see [`Layout::new`]); the propeller inflow is settled at every
    /// evaluation ([`settle_propeller_inflow`]).
    others: Vec<usize>,
    azimuth: usize,
    rotor_speed: usize,
    actuators: Range<usize>,
    gear_ratio: f64,
}

impl Layout {
    fn new(plant: &NonlinearPlant) -> Self {
        let lay = &plant.layout;
        let rotor = &plant.aircraft.rotors[0];
        // Ω is a scheduling parameter of the LPV model, held at trim as in the 9-state model;
        // the engine torque balances the rotor's load at it (Ω̇ = 0), so the airframe feels no
        // spurious spin-up reaction, and the governor integral does not enter.
        let mut others: Vec<usize> = plant.rotor_inflow(0).collect();
        others.push(lay.engine_torque());
        Self {
            blades: rotor.blades,
            flap: lay.rotors[0],
            others,
            azimuth: lay.azimuth(),
            rotor_speed: lay.rotor_speed(),
            actuators: lay.actuator_states(),
            gear_ratio: rotor.gear_ratio,
        }
    }

    /// The blades' flap angles β_k (rad) in the plant state.
    fn beta(&self) -> Range<usize> {
        self.flap..self.flap + self.blades
    }

    /// Their rates (rad/s) in the plant state.
    fn beta_dot(&self) -> Range<usize> {
        self.beta().end..self.beta().end + self.blades
    }

    /// The multiblade flap coordinates q in s.
    fn q(&self) -> Range<usize> {
        BODY_STATES..BODY_STATES + self.blades
    }

    /// Their rates q̇ in s.
    fn q_dot(&self) -> Range<usize> {
        self.q().end..self.q().end + self.blades
    }

    /// The non-flap variables ([`Layout::others`]) in s.
    fn others_in_s(&self) -> Range<usize> {
        self.q_dot().end..self.q_dot().end + self.others.len()
    }

    /// Length of the full coordinate vector s.
    fn len(&self) -> usize {
        self.others_in_s().end
    }

    /// Indices in s of the model's coordinates: the body, β0, β1c, β1s, their rates and the
    /// inflow λ0, λ1s, λ1c.
    fn kept(&self) -> Vec<usize> {
        let (q, q_dot, inflow) = (self.q().start, self.q_dot().start, self.others_in_s().start);
        (0..BODY_STATES)
            .chain(q..q + FLAP.len())
            .chain(q_dot..q_dot + FLAP_RATES.len())
            .chain(inflow..inflow + INFLOW.len())
            .collect()
    }
}

/// The full coordinates s of plant state `x` at its azimuth.
fn coordinates(plant: &NonlinearPlant, lay: &Layout, mb: &Multiblade, x: &[f64]) -> Vec<f64> {
    let mut s = rigid_body_point(plant, x).to_vec();
    let omega = lay.gear_ratio * x[lay.rotor_speed];
    let beta = DVector::from_column_slice(&x[lay.beta()]);
    let beta_dot = DVector::from_column_slice(&x[lay.beta_dot()]);
    let q = &mb.t_inv * &beta;
    let q_dot = &mb.t_inv * (beta_dot - &mb.t1 * &q * omega);
    s.extend(q.iter());
    s.extend(q_dot.iter());
    s.extend(lay.others.iter().map(|&i| x[i]));
    s
}

/// Newton iterations of each propeller's inflow to its equilibrium at the rest of state `x`.
const PROPELLER_NEWTON_ITERATIONS: usize = 4;

/// Puts every propeller's inflow of `x` at its equilibrium (dλi/dt = 0) by Newton iteration,
/// with `dx` the derivative at `x` in and out. The propeller inflow is eliminated nonlinearly
/// rather than residualised: its linearisation about the trim orbit misses most of the yaw
/// damping in hover (Nr −0.05 against −0.28 1/s of the settled nonlinear plant, which this
/// reproduces).
fn settle_propeller_inflow(
    plant: &NonlinearPlant,
    env: &crate::plant::Environment,
    x: &mut [f64],
    dx: &mut [f64],
) {
    const STEP: f64 = 1e-6;
    let mut probe = vec![0.0; x.len()];
    for _ in 0..PROPELLER_NEWTON_ITERATIONS {
        for &i in &plant.layout.propellers {
            let rate = dx[i];
            x[i] += STEP;
            plant.derivative(x, &Controls::default(), env, &mut probe);
            x[i] -= STEP;
            let slope = (probe[i] - rate) / STEP;
            if slope != 0.0 && slope.is_finite() {
                x[i] -= rate / slope;
            }
            plant.derivative(x, &Controls::default(), env, dx);
        }
    }
}

/// ṡ at coordinates `s`, controls `u` (actuators bypassed), with the rest of the plant state
/// (azimuth, position) from `base`.
fn derivative(
    plant: &NonlinearPlant,
    lay: &Layout,
    mb: &Multiblade,
    base: &[f64],
    env: &crate::plant::Environment,
    s: &[f64],
    u: &[f64],
) -> Vec<f64> {
    let mut x = base.to_vec();
    let mut rb = plant.rigid_body(&x);
    let point = PointState::from_slice(s);
    point.apply_to(&mut rb);
    plant.set_rigid_body(&mut x, &rb);
    for (&i, &v) in lay.others.iter().zip(&s[lay.others_in_s()]) {
        x[i] = v;
    }
    let omega = lay.gear_ratio * x[lay.rotor_speed];
    let q = DVector::from_column_slice(&s[lay.q()]);
    let q_dot = DVector::from_column_slice(&s[lay.q_dot()]);
    let beta = &mb.t * &q;
    let beta_dot = &mb.t * &q_dot + &mb.t1 * &q * omega;
    x[lay.beta()].copy_from_slice(beta.as_slice());
    x[lay.beta_dot()].copy_from_slice(beta_dot.as_slice());
    x[lay.actuators.clone()].copy_from_slice(&u[..Controls::COUNT]);
    let mut dx = vec![0.0; x.len()];
    plant.derivative(&x, &Controls::default(), env, &mut dx); // actuator rows unused
    settle_propeller_inflow(plant, env, &mut x, &mut dx);
    let beta_ddot = DVector::from_column_slice(&dx[lay.beta_dot()]);
    let q_ddot =
        &mb.t_inv * (beta_ddot - &mb.t1 * &q_dot * (2.0 * omega) - &mb.t2 * &q * (omega * omega));
    let mut out = Vec::with_capacity(s.len());
    out.extend_from_slice(&dx[rigid_body::VELOCITY]);
    out.extend_from_slice(&dx[rigid_body::RATES]);
    out.extend(point.euler_rates());
    out.extend(q_dot.iter());
    out.extend(q_ddot.iter());
    let torque = lay.others.len() - 1;
    out.extend(lay.others[..torque].iter().map(|&i| dx[i]));
    out.push(dx[lay.rotor_speed]);
    out
}

/// The trim in model order from the orbit's mean coordinates. The body is frozen along the
/// orbit: its mean is the trim's. The flap rates' mean over a periodic orbit is zero (the
/// samples give it to about 1e-6 rad/s).
fn trim_of(mean: &[f64], kept: &[usize]) -> Vec<f64> {
    let mut x0: Vec<f64> = kept.iter().map(|&i| mean[i]).collect();
    x0[FLAP_RATES].fill(0.0);
    x0
}

/// Walks the trim's periodic orbit (one revolution from the trim state, body and drivetrain
/// frozen), calling `visit(transform, state, coordinates)` at each of the [`SAMPLES`]
/// azimuths; returns the mean coordinates.
fn along_orbit(
    plant: &NonlinearPlant,
    lay: &Layout,
    trim: &Trim,
    mut visit: impl FnMut(&Multiblade, &[f64], &[f64]) -> Result<(), LinearizeError>,
) -> Result<Vec<f64>, LinearizeError> {
    let frozen = periodic::frozen_mask(plant);
    let omega_rotor = lay.gear_ratio * trim.state[lay.rotor_speed];
    let h = 2.0 * PI / omega_rotor.abs() / (SAMPLES * SUBSTEPS) as f64;
    let mut x = trim.state.clone();
    let mut rk = Rk4::new(x.len());
    let mut mean = vec![0.0; lay.len()];
    for _ in 0..SAMPLES {
        for _ in 0..SUBSTEPS {
            rk.step_masked(plant, &mut x, &trim.controls, &trim.environment, h, &frozen);
        }
        let psi = lay.gear_ratio * x[lay.azimuth];
        let mb = Multiblade::new(lay.blades, psi).ok_or(LinearizeError::BadOption {
            name: "multiblade transform is singular at blade count",
            value: lay.blades as f64,
        })?;
        let s0 = coordinates(plant, lay, &mb, &x);
        visit(&mb, &x, &s0)?;
        for (m, v) in mean.iter_mut().zip(&s0) {
            *m += v / SAMPLES as f64;
        }
    }
    Ok(mean)
}

/// The trim of the nine rotor states (β0, β1c, β1s, their rates, λ0, λ1s, λ1c) of a trimmed
/// plant: the means over its periodic orbit, as in [`flap_model`]'s x0.
pub fn rotor_trim(plant: &NonlinearPlant, trim: &Trim) -> Result<Vec<f64>, LinearizeError> {
    let lay = Layout::new(plant);
    if lay.blades < 3 {
        return Err(LinearizeError::BadOption {
            name: "multiblade coordinates need at least three blades",
            value: lay.blades as f64,
        });
    }
    let mean = along_orbit(plant, &lay, trim, |_, _, _| Ok(()))?;
    Ok(trim_of(&mean, &lay.kept())[BODY_STATES..].to_vec())
}

/// The 18-state model of `plant` about `trim` (see the module documentation). Body and
/// control steps are those of `opts`.
pub fn flap_model(
    plant: &NonlinearPlant,
    trim: &Trim,
    opts: &LinearizeOptions,
) -> Result<FlapModel, LinearizeError> {
    let lay = Layout::new(plant);
    if lay.blades < 3 {
        return Err(LinearizeError::BadOption {
            name: "multiblade coordinates need at least three blades",
            value: lay.blades as f64,
        });
    }
    let env = trim.environment;
    let n = lay.blades;
    let len = lay.len();
    // Steps of the full coordinates.
    let mut steps: Vec<f64> = opts.state_step.to_vec();
    steps.extend(std::iter::repeat_n(FLAP_STEP_RAD, n));
    steps.extend(std::iter::repeat_n(FLAP_RATE_STEP_RAD_S, n));
    steps.extend(std::iter::repeat_n(opts.inflow_step, lay.others.len() - 1));
    steps.push(opts.engine_torque_step_n_m);
    let u0 = trim.controls.to_array();
    let mut a = DMatrix::zeros(len, len);
    let mut b = DMatrix::zeros(len, Controls::COUNT);
    let mean = along_orbit(plant, &lay, trim, |mb, x, s0| {
        let (ak, bk) = central_differences(
            |s, u| derivative(plant, &lay, mb, x, &env, s, u),
            s0,
            &u0,
            &steps,
            &[opts.input_step_rad; Controls::COUNT],
        )?;
        a += ak;
        b += bk;
        Ok(())
    })?;
    let scale = 1.0 / SAMPLES as f64;
    a *= scale;
    b *= scale;

    // Kept: body, then β0, β1c, β1s, their rates and the inflow; the rest residualised.
    let kept = lay.kept();
    let fast: Vec<usize> = (0..len).filter(|i| !kept.contains(i)).collect();
    let sub = |m: &DMatrix<f64>, rows: &[usize], cols: &[usize]| {
        DMatrix::from_fn(rows.len(), cols.len(), |r, c| m[(rows[r], cols[c])])
    };
    let all_inputs: Vec<usize> = (0..Controls::COUNT).collect();
    let a_ff = sub(&a, &fast, &fast);
    let a_ff_inv = a_ff.try_inverse().ok_or(LinearizeError::NonFinite {
        perturbed: "the residualised states (their block of A is singular)".into(),
    })?;
    let a_kf = sub(&a, &kept, &fast);
    let a_red = sub(&a, &kept, &kept) - &a_kf * &a_ff_inv * sub(&a, &fast, &kept);
    let b_red = sub(&b, &kept, &all_inputs) - &a_kf * &a_ff_inv * sub(&b, &fast, &all_inputs);
    let x0 = trim_of(&mean, &kept);
    if a_red.iter().chain(b_red.iter()).any(|v| !v.is_finite()) {
        return Err(LinearizeError::NonFinite {
            perturbed: "the multiblade model".into(),
        });
    }
    Ok(FlapModel {
        a: a_red,
        b: b_red,
        x0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aircraft::Aircraft;
    use crate::linearize::linearize;
    use crate::trim::{TrimCondition, trim};

    fn model_at(v: f64) -> (NonlinearPlant, Trim, FlapModel) {
        let plant = NonlinearPlant::new(Aircraft::default_aircraft());
        let t = trim(&plant, &TrimCondition::level(v), None).unwrap();
        let m = flap_model(&plant, &t, &LinearizeOptions::default()).unwrap();
        (plant, t, m)
    }

    fn sub(
        m: &DMatrix<f64>,
        rows: std::ops::Range<usize>,
        cols: std::ops::Range<usize>,
    ) -> DMatrix<f64> {
        m.view((rows.start, cols.start), (rows.len(), cols.len()))
            .into_owned()
    }

    /// ½ ρ c Ω ∫ a r (r − e)ⁿ dr over the lifting span (root cut-out to B R), sea-level ISA, a
    /// the section's lift slope at the element's Mach number Ωr/c: the flap damping (n = 2),
    /// the hinge force per flap rate (n = 1) and the thrust per inflow velocity (n = 0) of one
    /// blade (midpoint rule, 2000 strips).
    fn span_integral(rotor: &crate::rotor::Rotor, omega: f64, power: i32) -> f64 {
        let air = crate::atmosphere::isa(0.0, 0.0);
        let e = rotor.hinge_offset_m;
        let slope = |mach: f64| rotor.aerofoil.coefficients(1e-3, mach).0 / 1e-3;
        let (r0, r1) = (rotor.root_cutout_m, rotor.tip_loss_factor * rotor.radius_m);
        let n = 2000;
        let h = (r1 - r0) / n as f64;
        let integral: f64 = (0..n)
            .map(|k| {
                let r = r0 + (k as f64 + 0.5) * h;
                slope(omega * r / air.sound_speed_m_s) * r * (r - e).powi(power) * h
            })
            .sum();
        0.5 * air.density_kg_m3 * rotor.chord_m * omega * integral
    }

    /// The hinged blades' flap modes in hover in closed form, from the blade data alone
    /// (Johnson, *Helicopter Theory*, §5.4 and §12.1; Padfield, *Helicopter Flight Dynamics*,
    /// §3.2.1), inflow held, hub held in rotation: per blade Iβ β̈ + D β̇ + νβ² Ω² Iβ β = 0 in the
    /// rotating frame, for a uniform blade of mass m hinged at e (Iβ = m (R − e)²/3,
    /// Sβ = m (R − e)/2, νβ² = 1 + e Sβ/Iβ = 1 + (3/2) e/(R − e)) with the aerodynamic flap
    /// damping D = ½ ρ c Ω ∫ a r (r − e)² dr over the lifting span (root cut-out to the
    /// tip-loss radius B R), a the section's lift slope at the element's Mach number Ωr/c (its
    /// Prandtl–Glauert factor); for e = 0, a full span and a constant slope,
    /// D / (2 Iβ) = γΩ/16. The cyclic modes (no net vertical force) are σ ± i(ωr ∓ Ω) with
    /// σ = −D / (2 Iβ) and ωr = √(νβ²Ω² − σ²). Coning moves the hub vertically against the
    /// aircraft's mass M: the blades' flap inertia and damping lose what the body carries,
    /// Iβ − N Sβ²/M and D − N Sβ F/M with F = ½ ρ c Ω ∫ a r (r − e) dr.
    /// Returns [regressing, coning, advancing], upper members (by frequency in hover).
    fn hinged_blades_in_hover(aircraft: &Aircraft, omega: f64) -> [nalgebra::Complex<f64>; 3] {
        let rotor = &aircraft.rotors[0];
        let (e, radius) = (rotor.hinge_offset_m, rotor.radius_m);
        let span = radius - e;
        let (s_beta, i_beta) = (
            rotor.blade_mass_kg * span / 2.0,
            rotor.blade_mass_kg * span * span / 3.0,
        );
        let nu_sq = 1.0 + 1.5 * e / span;
        let (damping, force) = (
            span_integral(rotor, omega, 2),
            span_integral(rotor, omega, 1),
        );
        let mode = |inertia: f64, damping: f64| {
            let sigma = -damping / (2.0 * inertia);
            let omega_r = (nu_sq * omega * omega * i_beta / inertia - sigma * sigma).sqrt();
            (sigma, omega_r)
        };
        let carried = rotor.blades as f64 * s_beta / aircraft.total_mass_kg();
        let (sigma0, omega0) = mode(i_beta - carried * s_beta, damping - carried * force);
        let (sigma, omega_r) = mode(i_beta, damping);
        [
            nalgebra::Complex::new(sigma, (omega_r - omega).abs()),
            nalgebra::Complex::new(sigma0, omega0),
            nalgebra::Complex::new(sigma, omega_r + omega),
        ]
    }

    /// The flap modes of a 6×6 multiblade flap block (β0, β1c, β1s and rates), upper members,
    /// by frequency: regressing, coning and advancing in hover.
    fn flap_modes(block: &DMatrix<f64>) -> Vec<nalgebra::Complex<f64>> {
        let mut eig: Vec<_> = block
            .complex_eigenvalues()
            .iter()
            .filter(|c| c.im >= 0.0)
            .copied()
            .collect();
        eig.sort_by(|a, b| a.im.total_cmp(&b.im));
        eig
    }

    #[test]
    fn the_flap_modes_in_hover_are_those_of_a_hinged_blade_in_multiblade_coordinates() {
        // The hub held in rotation, as the closed form's is: the airframe's inertia ×10⁴ (the
        // hover trim has no rates and does not depend on it). With the default airframe the
        // blades' cyclic flap accelerations roll and pitch the body (the blades' share of the
        // roll inertia is about 0.4, of the pitch inertia 0.1), which splits the regressing
        // pair into two real roots (−12.25 and −11.68 1/s with the inflow held).
        let mut aircraft = Aircraft::default_aircraft();
        aircraft.mass.inertia_body *= 1e4;
        let plant = NonlinearPlant::new(aircraft);
        let t = trim(&plant, &TrimCondition::level(0.0), None).unwrap();
        let m = flap_model(&plant, &t, &LinearizeOptions::default()).unwrap();
        let omega = plant.aircraft.rotors[0].gear_ratio
            * t.environment.rotor_speed_reference_rad_s.unwrap();
        let expected = hinged_blades_in_hover(&plant.aircraft, omega);
        // Inflow held (the closed form's condition): the flap block alone.
        let (fl, inflow) = (FLAP.start..FLAP_RATES.end, INFLOW);
        let held = flap_modes(&sub(&m.a, fl.clone(), fl.clone()));
        // The inflow's quasi-static response residualised.
        let block = sub(&m.a, fl.clone(), fl.clone())
            - sub(&m.a, fl.clone(), inflow.clone())
                * sub(&m.a, inflow.clone(), inflow.clone())
                    .try_inverse()
                    .unwrap()
                * sub(&m.a, inflow, fl);
        let settled = flap_modes(&block);
        assert_eq!((held.len(), settled.len()), (3, 3), "{held:?} {settled:?}");
        // Measured: −12.09 ± 0.883i, −12.14 ± 33.14i, −12.09 ± 65.72i against the closed form's
        // −12.15 ± 0.914i, −12.19 ± 33.12i, −12.15 ± 65.69i (damping 0.5 %, the regressing
        // frequency, a small difference of two large ones, 3 % of itself).
        for (i, (got, want)) in held.iter().zip(&expected).enumerate() {
            assert!(
                (got.re - want.re).abs() < 0.02 * want.re.abs(),
                "mode {i}: {held:?} against {expected:?}"
            );
            let tolerance = if i == 0 {
                0.1 * want.im
            } else {
                0.01 * want.im
            };
            assert!(
                (got.im - want.im).abs() < tolerance,
                "mode {i}: {held:?} against {expected:?}"
            );
        }
        // With the inflow's quasi-static response the coning mode's damping is the Lock number
        // reduced by momentum theory's inflow: a thrust change δT moves λ0 by δT / (4 λ0 ρA(ΩR)²)
        // (λ0 = √(CT/2), CT from the weight), which gives back part of the flap damping:
        // D* = D − N ΩR k F² / (1 + N G ΩR k), k = 1 / (4 λ0 ρA(ΩR)²), G = ½ρcΩ∫a r dr.
        // Measured −8.24 1/s against −8.12.
        let rotor = &plant.aircraft.rotors[0];
        let air = crate::atmosphere::isa(0.0, 0.0);
        let tip_speed = omega * rotor.radius_m;
        let area = rotor.disc_area_m2();
        let ct = plant.aircraft.total_mass_kg() * 9.80665
            / (air.density_kg_m3 * area * tip_speed.powi(2));
        let k = 1.0 / (4.0 * (ct / 2.0).sqrt() * air.density_kg_m3 * area * tip_speed.powi(2));
        let nb = rotor.blades as f64;
        let (d, f, g) = (
            span_integral(rotor, omega, 2),
            span_integral(rotor, omega, 1),
            span_integral(rotor, omega, 0),
        );
        let i_beta = rotor.blade_mass_kg * (rotor.radius_m - rotor.hinge_offset_m).powi(2) / 3.0;
        let d_settled = d - nb * tip_speed * k * f * f / (1.0 + nb * g * tip_speed * k);
        let sigma0 = -d_settled / (2.0 * i_beta);
        assert!(
            (settled[1].re - sigma0).abs() < 0.03 * sigma0.abs(),
            "coning {:?} against σ = {sigma0}",
            settled[1]
        );
        // The cyclic pair keeps the multiblade structure: one damping, frequencies ωr ∓ Ω and
        // ωr + Ω of one rotating frequency, whose sum or difference is 2Ω (0.335 and 66.94 rad/s
        // now that the reduced damping puts ωr above Ω).
        let (reg, adv) = (settled[0], settled[2]);
        assert!((reg.re - adv.re).abs() < 0.01 * adv.re.abs(), "{settled:?}");
        assert!(
            ((adv.im - reg.im) - 2.0 * omega).abs() < 1e-3 * omega
                || ((adv.im + reg.im) - 2.0 * omega).abs() < 1e-3 * omega,
            "{settled:?} against 2Ω = {}",
            2.0 * omega
        );
        // The cyclic inflow's response takes a fifth or more of their flap damping as well
        // (−7.73 1/s against −12.15 held).
        assert!(
            reg.re > 0.8 * expected[1].re,
            "{settled:?} against {expected:?}"
        );
    }

    #[test]
    fn with_the_flap_residualised_it_is_the_quasi_static_nine_state_model() {
        let (plant, t, m) = model_at(30.0);
        let qs = linearize(&plant, &t, &LinearizeOptions::default()).unwrap();
        let (k, f) = (0..BODY_STATES, BODY_STATES..STATES);
        let a_ff_inv = sub(&m.a, f.clone(), f.clone()).try_inverse().unwrap();
        let a_kf = sub(&m.a, k.clone(), f.clone());
        let a9 =
            sub(&m.a, k.clone(), k.clone()) - &a_kf * &a_ff_inv * sub(&m.a, f.clone(), k.clone());
        let b9 = sub(&m.b, k.clone(), 0..Controls::COUNT)
            - &a_kf * &a_ff_inv * sub(&m.b, f, 0..Controls::COUNT);
        // Row-relative: two independent reductions (periodic settling of the nonlinear rotor
        // against multiblade Jacobians averaged over azimuth) agree to 0.3 % at 30 m/s.
        for r in 0..BODY_STATES {
            let scale =
                qs.a.row(r)
                    .iter()
                    .chain(qs.b.row(r).iter())
                    .fold(1.0f64, |s, v| s.max(v.abs()));
            for c in 0..BODY_STATES {
                assert!(
                    (a9[(r, c)] - qs.a[(r, c)]).abs() < 0.01 * scale,
                    "A[{r},{c}] {} {}",
                    a9[(r, c)],
                    qs.a[(r, c)]
                );
            }
            for c in 0..Controls::COUNT {
                assert!(
                    (b9[(r, c)] - qs.b[(r, c)]).abs() < 0.01 * scale,
                    "B[{r},{c}] {} {}",
                    b9[(r, c)],
                    qs.b[(r, c)]
                );
            }
        }
        // The trim: the body's, and a forward disc tilt in forward flight.
        for (a, b) in m.x0[..BODY_STATES].iter().zip(&qs.x0) {
            assert!((a - b).abs() < 1e-12, "{:?} {:?}", m.x0, qs.x0);
        }
        let (beta1c, beta0_dot) = (m.x0[FLAP][1], m.x0[FLAP_RATES][0]);
        assert!(beta1c.is_finite() && beta0_dot.abs() < 1e-3);
    }

    #[test]
    fn the_hover_yaw_damping_is_that_of_the_settled_propellers() {
        let (plant, t, m) = model_at(0.0);
        let qs = linearize(&plant, &t, &LinearizeOptions::default()).unwrap();
        let (k, f) = (0..BODY_STATES, BODY_STATES..STATES);
        let a9 = sub(&m.a, k.clone(), k.clone())
            - sub(&m.a, k.clone(), f.clone())
                * sub(&m.a, f.clone(), f.clone()).try_inverse().unwrap()
                * sub(&m.a, f, k);
        // Nr: −0.268 against the quasi-static model's −0.279 1/s; with the propeller inflow
        // residualised linearly it was −0.05.
        let r = PointState::R;
        let (nr, nr_qs) = (a9[(r, r)], qs.a[(r, r)]);
        assert!(
            (nr - nr_qs).abs() < 0.1 * nr_qs.abs(),
            "Nr {nr} against {nr_qs}"
        );
    }
}
