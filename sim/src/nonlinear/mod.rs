//! The nonlinear plant of the paper's section 3: every component of an [`Aircraft`] summed
//! into one 6-DOF rigid body (Eqs. 5–6), with blade flap, rotor inflow, propeller inflow,
//! rotor speed, engine and actuator states.
//!
//! # State vector
//! `[ rigid body (13) | drivetrain azimuth ψ, Ω, Q_engine, ∫e (4) | per rotor: β_k, β̇_k, λ0,
//! λ1s, λ1c | per propeller: λi | actuator positions (6) ]`; [`NonlinearPlant::state_names`]
//! names each entry with its unit.
//!
//! # Coupled body–blade accelerations
//! The aircraft file's `[mass]` is the airframe without the lifting rotors' blades (Padfield's
//! Helisim convention); the plant adds every blade as a rigid rod at its present azimuth and
//! flap (mass, first moment Sβ and second moment Iβ about its hinge), so the mass matrix M
//! about the CG is the airframe's plus the blades', with their first moment S coupling
//! translation and rotation. A blade's flap acceleration depends on the body's linear and
//! angular acceleration y = [a_cg; ω̇], and the body's acceleration on every blade's flap
//! acceleration, linearly. The rotor returns, per blade, β̈ = a + bᵀy and a reaction Iβ·b·β̈;
//! the plant then solves the 6×6 system (M − Σ Iβ b bᵀ) y = F + Σ Iβ b a exactly, so the
//! hub-motion terms enter the flap equations with no lag and no iteration. (M − Σ Iβ b bᵀ is
//! positive definite: a freely hinged blade lowers the effective mass and inertia the body shows
//! normal to it — at zero hinge offset its own in-plane inertia drops out of the roll and pitch
//! inertia entirely, leaving the airframe's plus the blades' mass at the hub height.)
//!
//! The drivetrain's reaction: what accelerates the rotor decelerates the airframe about the
//! main shaft, −J_drive Ω̇ (the aerodynamic torque reaction is already in the rotor's moment).

use crate::aircraft::Aircraft;
use crate::atmosphere::{geopotential_altitude_m, isa};
use crate::controls::Controls;
use crate::drivetrain::{DrivetrainOutput, DrivetrainState};
use crate::fuselage::FuselageOutput;
use crate::ground::{self, GroundContact};
use crate::loads::{AirData, Loads};
use crate::plant::{Environment, Plant, Schedule, TrimFailure};
use crate::rigid_body::{self, RIGID_BODY_STATES, RigidBodyState, STANDARD_GRAVITY_M_S2};
use crate::rotor::{MAX_ROTORS, RotorInput, RotorOutput};
use crate::rotor_wash::Wash;
use nalgebra::{Matrix6, Vector3, Vector6};

mod report;
pub use report::{
    ComponentReport, DrivetrainReport, GearReport, LiftShares, LoadsReport, PropellerReport,
    Report, RotorReport, SurfaceReport,
};

/// Offsets of the state groups in the flat state vector.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StateLayout {
    /// Drivetrain azimuth, then speed, engine torque, governor integral.
    pub drivetrain: usize,
    /// Start of each rotor's block (flap angles, flap rates, inflow).
    pub rotors: Vec<usize>,
    /// Index of each propeller's inflow state.
    pub propellers: Vec<usize>,
    /// Start of the six actuator positions.
    pub actuators: usize,
    pub len: usize,
}

impl StateLayout {
    /// Index of the main-rotor azimuth reference ψ (rad), the first drivetrain state.
    pub fn azimuth(&self) -> usize {
        self.drivetrain
    }

    /// Index of the main-rotor speed Ω (rad/s), the first of [`DrivetrainState`]'s states.
    pub fn rotor_speed(&self) -> usize {
        self.drivetrain + 1
    }

    /// Index of the engine torque QE (N m).
    pub fn engine_torque(&self) -> usize {
        self.rotor_speed() + 1
    }

    /// The six actuator positions (rad), in the order of [`Controls::NAMES`].
    pub fn actuator_states(&self) -> std::ops::Range<usize> {
        self.actuators..self.actuators + Controls::COUNT
    }

    /// The states of [`DrivetrainState`] (Ω, QE, governor integral), in its array's order.
    pub fn drivetrain_state(&self) -> std::ops::Range<usize> {
        self.rotor_speed()..self.rotor_speed() + DrivetrainState::LEN
    }
}

/// Integration step in the air (s), the control period: 19° of rotor azimuth at 318 rpm.
/// Chosen by the step-accuracy comparison against 0.5 ms (the binary's `step_accuracy`, the
/// bench's `--step-study`), whose thresholds are 0.05 m/s, 0.05 m and 0.1° RMS over the
/// envelope and 1 % of a 1° doublet's peak: at 10 ms the envelope stays within 0.006 m/s,
/// 0.004 m and 0.018° RMS and the doublets within 7e-4 of their peak (at 5 ms: 1e-5 m/s,
/// 2e-6 m, 3e-5° and 6e-5). The doublets grow as RK4's h⁴ (12× for twice the step); the
/// envelope's differences are not in its transients but in the slow drift of the pitch
/// attitude and Pa along the direction in which the two trade for the same longitudinal
/// force (up to 0.03° and 0.02° in the hover after the deceleration, as first measured),
/// which the SCAS's integrators settle wherever the small bias of the coarser step leaves
/// them. Over the failure campaign (13 scenarios × 48 turbulence seeds, the same gusts at
/// either step) the 10 ms plant met the criteria on 614 of 624 runs, the 5 ms plant on 611,
/// the touch-downs of the marginal runs within 0.1 m/s of each other.
pub const AIR_STEP_S: f64 = 0.01;

/// The nonlinear plant's fixed RK4 steps (s): [`Plant::step_s`] is `ground_s` where the gear is
/// near the ground ([`ground::near_ground`]), `air_s` elsewhere. [`Steps::OWN`] is the plant's
/// own; the step-accuracy comparison flies a shorter reference ([`Steps::uniform`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steps {
    /// Step with the gear clear of the ground (s).
    pub air_s: f64,
    /// Step near the ground (s).
    pub ground_s: f64,
}

impl Steps {
    /// The plant's own steps: [`AIR_STEP_S`] in the air, [`ground::GROUND_STEP_S`] near the
    /// ground.
    pub const OWN: Self = Self {
        air_s: AIR_STEP_S,
        ground_s: ground::GROUND_STEP_S,
    };

    /// The same step `step_s` (s) everywhere.
    pub fn uniform(step_s: f64) -> Self {
        Self {
            air_s: step_s,
            ground_s: step_s,
        }
    }
}

/// Drivetrain states: azimuth, then the three of [`DrivetrainState`].
pub const DRIVETRAIN_STATES: usize = 1 + DrivetrainState::LEN;

thread_local! {
    /// Derivative evaluations of any nonlinear plant on this thread (see [`evaluations`]).
    static EVALUATIONS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
    /// The rotors' outputs of an evaluation, one set per thread: made (and zeroed) once, not
    /// at every evaluation; an evaluation takes them out and puts them back. Every entry an
    /// evaluation reads (its rotors, their blades) it has written first.
    static ROTOR_OUTPUTS: std::cell::Cell<Option<Box<[RotorOutput; MAX_ROTORS]>>> =
        const { std::cell::Cell::new(None) };
}

/// How many times [`NonlinearPlant::evaluate`] has run on the calling thread: the cost
/// measure of trims, periodic solutions and linearisations (the bench reports it per trim).
pub fn evaluations() -> u64 {
    EVALUATIONS.with(|n| n.get())
}

/// The nonlinear compound-helicopter plant.
#[derive(Debug, Clone)]
pub struct NonlinearPlant {
    pub aircraft: Aircraft,
    pub layout: StateLayout,
    /// The whole aircraft's mass, airframe and blades (kg).
    total_mass_kg: f64,
    /// The airframe's first mass moment about the CG (kg m, body axes): see
    /// [`Aircraft::airframe_first_moment_body`].
    airframe_first_moment_body: Vector3<f64>,
    /// The fixed steps a flight integrates this plant at ([`Plant::step_s`]).
    steps: Steps,
}

impl NonlinearPlant {
    pub fn new(aircraft: Aircraft) -> Self {
        let mut i = RIGID_BODY_STATES;
        let drivetrain = i;
        i += DRIVETRAIN_STATES;
        let rotors = aircraft
            .rotors
            .iter()
            .map(|r| {
                let start = i;
                i += r.state_len();
                start
            })
            .collect();
        let propellers = aircraft
            .propellers
            .iter()
            .map(|_| {
                i += 1;
                i - 1
            })
            .collect();
        let actuators = i;
        i += Controls::COUNT;
        let layout = StateLayout {
            drivetrain,
            rotors,
            propellers,
            actuators,
            len: i,
        };
        Self {
            total_mass_kg: aircraft.total_mass_kg(),
            airframe_first_moment_body: aircraft.airframe_first_moment_body(),
            aircraft,
            layout,
            steps: Steps::OWN,
        }
    }

    /// The same plant integrated at `steps` instead of its own ([`Steps::OWN`]).
    pub fn with_steps(self, steps: Steps) -> Self {
        Self { steps, ..self }
    }

    /// The drivetrain states of `x`.
    pub fn drivetrain_state(&self, x: &[f64]) -> DrivetrainState {
        let mut a = [0.0; DrivetrainState::LEN];
        a.copy_from_slice(&x[self.layout.drivetrain_state()]);
        DrivetrainState::from_array(a)
    }

    /// Main-rotor azimuth reference ψ (rad) of `x`.
    pub fn azimuth_rad(&self, x: &[f64]) -> f64 {
        x[self.layout.azimuth()]
    }

    /// Indices of rotor `i`'s inflow λ0, λ1s, λ1c (non-dimensional by ΩR) in the state.
    pub fn rotor_inflow(&self, i: usize) -> std::ops::Range<usize> {
        let start = self.layout.rotors[i];
        let inflow = self.aircraft.rotors[i].inflow_states();
        start + inflow.start..start + inflow.end
    }

    /// Sets the drivetrain states of `x`.
    pub fn set_drivetrain_state(&self, x: &mut [f64], s: &DrivetrainState) {
        x[self.layout.drivetrain_state()].copy_from_slice(&s.to_array());
    }

    /// Sets the actuator positions of `x`.
    pub fn set_actuator_positions(&self, x: &mut [f64], c: &Controls) {
        x[self.layout.actuator_states()].copy_from_slice(&c.to_array());
    }

    /// A state with the rigid body `rb`, the rotor at the environment's reference speed (or the
    /// schedule's hover value) with zero engine torque, blades unflapped, a small uniform inflow
    /// and the actuators at `controls`. Trim and the periodic solver balance the engine; a
    /// simulation started from here spins the governor up in its first seconds.
    pub fn initial_state(
        &self,
        rb: &RigidBodyState,
        controls: &Controls,
        env: &Environment,
    ) -> Vec<f64> {
        let mut x = vec![0.0; self.layout.len];
        self.set_rigid_body(&mut x, rb);
        let omega = env
            .rotor_speed_reference_rad_s
            .unwrap_or_else(|| self.aircraft.drivetrain.reference_rad_s(0.0));
        self.set_drivetrain_state(&mut x, &self.aircraft.drivetrain.trimmed_state(omega, 0.0));
        for i in 0..self.aircraft.rotors.len() {
            // A small uniform inflow so that the mass-flow parameter starts regular.
            x[self.rotor_inflow(i).start] = 0.02;
        }
        for &p in &self.layout.propellers {
            x[p] = 0.01;
        }
        self.set_actuator_positions(&mut x, controls);
        x
    }

    /// The derivative, optionally filling a report of every component's contribution.
    pub fn evaluate(
        &self,
        x: &[f64],
        u: &Controls,
        env: &Environment,
        dx: &mut [f64],
        mut report: Option<&mut Report>,
    ) {
        EVALUATIONS.with(|n| n.set(n.get() + 1));
        let ac = &self.aircraft;
        let lay = &self.layout;
        let rb = RigidBodyState::from_slice(x);
        let act = self.actuator_positions(x);
        let act_arr = act.to_array();
        let psi = x[lay.azimuth()];
        let dt_state = self.drivetrain_state(x);
        let omega = dt_state.rotor_speed_rad_s;

        let altitude = env.origin_altitude_m - rb.pos_ned.z;
        let atm = isa(geopotential_altitude_m(altitude), env.temperature_offset_k);
        let vel_air_body = rb.vel_body - env.wind_body(&rb);
        let airspeed = vel_air_body.norm();
        let gravity_body = rb.gravity_body(STANDARD_GRAVITY_M_S2);
        let mut air = AirData {
            density_kg_m3: atm.density_kg_m3,
            sound_speed_m_s: atm.sound_speed_m_s,
            vel_air_body,
            omega_body: rb.omega_body,
            wake: Wash::default(),
        };

        let mut first_moment = self.airframe_first_moment_body;
        let mut inertia = ac.mass.inertia_body;
        let mut m_eff = Matrix6::zeros();
        let mut rhs = Vector6::zeros();
        let mut total = Loads::default();
        let mut load_torque = 0.0;

        // Rotors.
        let mut rotor_out = ROTOR_OUTPUTS.take().unwrap_or_default();
        for ((rotor, &start), out) in ac.rotors.iter().zip(&lay.rotors).zip(rotor_out.iter_mut()) {
            let own = &x[start..start + rotor.state_len()];
            let input = RotorInput {
                air: &air,
                gravity_body,
                drivetrain_azimuth_rad: psi,
                drivetrain_speed_rad_s: omega,
                theta0_rad: act.theta0_rad,
                a1_rad: act.a1_rad,
                b1_rad: act.b1_rad,
                flap: &own[rotor.flap_states()],
                flap_rate: &own[rotor.flap_rate_states()],
                inflow: rotor.inflow(own),
                hub_height_m: env.ground_down_m
                    - (rb.pos_ned + rb.ned_from_body * rotor.hub_body).z,
            };
            rotor.evaluate(&input, out);
            total += out.aero + out.inertial;
            first_moment += out.blades_first_moment_body;
            inertia += out.blades_inertia_body;
            load_torque += rotor.gear_ratio * out.torque_n_m;
            for k in rotor.flap_states() {
                let b = out.flap_coupling[k];
                m_eff -= b * b.transpose() * out.flap_inertia_kg_m2;
                rhs += b * (out.flap_inertia_kg_m2 * out.flap_free[k]);
            }
        }
        air.wake = Wash::new(rotor_out[0].wake);

        // Propellers.
        for (i, (prop, &ix)) in ac.propellers.iter().zip(&lay.propellers).enumerate() {
            let pitch = prop.pitch_rad(act.pa_rad, act.pd_rad);
            // A lost propeller is disconnected and stopped: the drag of its blades, no drive.
            let lost = env.failures.propeller_lost(i);
            let out = prop.evaluate(&air, if lost { 0.0 } else { omega }, pitch, x[ix]);
            total += out.loads;
            if !lost {
                load_torque += prop.gear_ratio * out.torque_n_m;
            }
            dx[ix] = out.inflow_rate_per_s;
            if let Some(r) = report.as_deref_mut() {
                r.propellers.push(PropellerReport {
                    name: prop.name.clone(),
                    pitch_rad: pitch,
                    thrust_n: out.thrust_n,
                    torque_n_m: out.torque_n_m,
                    power_w: out.power_w,
                    speed_rad_s: out.speed_rad_s,
                    loads: out.loads.into(),
                });
            }
        }

        // Airframe.
        for s in &ac.surfaces {
            let out = s.loads(&air, &act_arr);
            total += out.loads;
            if let Some(r) = report.as_deref_mut() {
                r.surfaces.push(SurfaceReport {
                    name: s.name.clone(),
                    lift_n: out.lift_n,
                    alpha_rad: out.alpha_rad,
                    clamped: out.clamped,
                    loads: out.loads.into(),
                });
            }
        }
        let fus: FuselageOutput = ac.fuselage.loads(&air);
        total += fus.loads;
        let (gear_loads, contact): (Loads, GroundContact) = ground::gear_loads(
            &ac.gear,
            &rb.pos_ned,
            &rb.ned_from_body,
            &rb.vel_body,
            &rb.omega_body,
            env.ground_down_m,
        );
        total += gear_loads;

        // Drivetrain and its reaction on the airframe about the main shaft.
        let reference = env
            .rotor_speed_reference_rad_s
            .unwrap_or_else(|| ac.drivetrain.reference_rad_s(airspeed));
        let (dt_dot, dt_out): (DrivetrainState, DrivetrainOutput) = ac.drivetrain.derivative(
            &dt_state,
            reference,
            load_torque,
            env.failures.engine.power_fraction(),
        );
        let main = &ac.rotors[0];
        let spin_body = main.body_from_hub * Vector3::new(0.0, 0.0, -main.sense);
        let drive_reaction =
            -spin_body * (ac.drivetrain.inertia_kg_m2() * dt_dot.rotor_speed_rad_s);

        // Coupled body–blade accelerations. The rigid mass matrix of airframe and blades at
        // their present position about the CG (reference point O), with their first moment S:
        // force = m a_O − S × ω̇ + ω × (ω × S), moment = S × a_O + J ω̇ + ω × J ω.
        let m = self.total_mass_kg;
        let s_x = first_moment.cross_matrix();
        for i in 0..3 {
            m_eff[(i, i)] += m;
        }
        let mut rigid = Matrix6::zeros();
        rigid.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-s_x));
        rigid.fixed_view_mut::<3, 3>(3, 0).copy_from(&s_x);
        rigid.fixed_view_mut::<3, 3>(3, 3).copy_from(&inertia);
        m_eff += rigid;
        let w = rb.omega_body;
        let force = total.force_body + gravity_body * m - w.cross(&w.cross(&first_moment));
        let moment = total.moment_body + first_moment.cross(&gravity_body) + drive_reaction
            - w.cross(&(inertia * w));
        rhs += Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z);
        // The mass matrix is symmetric positive definite (the kinetic energy of airframe and
        // blades), so Cholesky solves it; LU is the fallback should rounding ever make it not
        // so. A singular mass matrix (no aircraft the file validation accepts has one) gives
        // NaN accelerations, which every runner's non-finite check reports and stops on; zeros
        // would fly on as if nothing had happened.
        let y = ldlt_solve(&m_eff, &rhs).unwrap_or_else(|| {
            m_eff
                .lu()
                .solve(&rhs)
                .unwrap_or_else(|| Vector6::repeat(f64::NAN))
        });
        let a_cg = Vector3::new(y[0], y[1], y[2]);
        let w_dot = Vector3::new(y[3], y[4], y[5]);
        let v_dot = a_cg - w.cross(&rb.vel_body);

        rigid_body::kinematics(x, &rb, dx);
        rigid_body::write_accelerations(&v_dot, &w_dot, dx);
        dx[lay.azimuth()] = omega;
        dx[lay.drivetrain_state()].copy_from_slice(&dt_dot.to_array());
        for ((rotor, &start), out) in ac.rotors.iter().zip(&lay.rotors).zip(rotor_out.iter()) {
            let (flap, rate, inflow) = (
                rotor.flap_states(),
                rotor.flap_rate_states(),
                rotor.inflow_states(),
            );
            let (x, dx) = (&x[start..], &mut dx[start..]);
            dx[flap.clone()].copy_from_slice(&x[rate.clone()]);
            for (k, d) in flap.zip(&mut dx[rate]) {
                *d = out.flap_free[k] + out.flap_coupling[k].dot(&y);
            }
            dx[inflow].copy_from_slice(&out.inflow_rates);
        }
        let act_dot = ac.actuators.derivative(&act, u, &env.failures.actuators);
        dx[lay.actuator_states()].copy_from_slice(&act_dot.to_array());

        if let Some(r) = report {
            r.airspeed_m_s = airspeed;
            r.density_kg_m3 = atm.density_kg_m3;
            let mut total_with_flap = total;
            r.fuselage = ComponentReport {
                loads: fus.loads.into(),
                alpha_rad: fus.alpha_rad,
                beta_rad: fus.beta_rad,
                download_n: fus.download_n,
                clamped: fus.clamped,
            };
            r.gear = GearReport {
                loads: gear_loads.into(),
                legs_in_contact: contact.legs_in_contact,
                normal_force_n: contact.normal_force_n,
                max_compression_m: contact.max_compression_m,
            };
            r.drivetrain = DrivetrainReport {
                rotor_speed_rad_s: omega,
                reference_rad_s: reference,
                load_torque_n_m: load_torque,
                engine_torque_n_m: dt_state.engine_torque_n_m,
                engine_power_w: dt_out.engine_power_w,
                power_limited: dt_out.power_limited,
            };
            for ((rotor, &start), out) in ac.rotors.iter().zip(&lay.rotors).zip(rotor_out.iter()) {
                let (b0, b1c, b1s) = rotor.multiblade(&x[start..start + rotor.blades], psi);
                // The blades' flap-acceleration reaction, now that β̈ is known.
                let mut flap_reaction = Vector6::zeros();
                for k in 0..rotor.blades {
                    flap_reaction += out.flap_coupling[k]
                        * (out.flap_inertia_kg_m2 * dx[start + rotor.blades + k]);
                }
                let flap_loads = Loads {
                    force_body: flap_reaction.fixed_rows::<3>(0).into(),
                    moment_body: flap_reaction.fixed_rows::<3>(3).into(),
                };
                total_with_flap += flap_loads;
                r.rotors.push(RotorReport {
                    name: rotor.name.clone(),
                    thrust_n: out.thrust_n,
                    torque_n_m: out.torque_n_m,
                    power_w: out.power_w,
                    rotor_speed_rad_s: out.rotor_speed_rad_s,
                    thrust_coefficient: out.forcing.ct,
                    advance_ratio: out.forcing.mu,
                    inflow: rotor.inflow(&x[start..start + rotor.state_len()]),
                    flapping_rad: [b0, b1c, b1s],
                    aero: out.aero.into(),
                    inertial: (out.inertial + flap_loads).into(),
                });
            }
            r.total = total_with_flap.into();
            r.vel_dot_body_m_s2 = [v_dot.x, v_dot.y, v_dot.z];
            r.omega_dot_body_rad_s2 = [w_dot.x, w_dot.y, w_dot.z];
            for (i, row) in r.mass_matrix_coupled.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v = m_eff[(i, j)];
                }
            }
        }
        ROTOR_OUTPUTS.set(Some(rotor_out));
    }
}

/// x with M x = b for a symmetric positive definite 6×6 M (its lower triangle read), by the
/// factorisation M = L D Lᵀ (L unit lower triangular, D diagonal and positive) and the
/// triangular solves; None when M is not positive definite. nalgebra's `Cholesky` does the
/// same for any size through views and took 4 % of an evaluation; written out for the fixed
/// size (the loops unroll), with no square root and one division per column (the rest
/// multiplications by the pivots' reciprocals), the whole evaluation is about 5 % cheaper.
fn ldlt_solve(m: &Matrix6<f64>, b: &Vector6<f64>) -> Option<Vector6<f64>> {
    const N: usize = 6;
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    // l[i][k] (k < i) and, beside it, ld[i][k] = l[i][k] d[k].
    let mut l = [[0.0; N]; N];
    let mut ld = [[0.0; N]; N];
    let mut inv_d = [0.0; N];
    for j in 0..N {
        let d = m[(j, j)] - dot(&l[j][..j], &ld[j][..j]);
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        inv_d[j] = 1.0 / d;
        for i in j + 1..N {
            ld[i][j] = m[(i, j)] - dot(&l[i][..j], &ld[j][..j]);
            l[i][j] = ld[i][j] * inv_d[j];
        }
    }
    let mut y = [0.0; N];
    for i in 0..N {
        y[i] = b[i] - dot(&l[i][..i], &y[..i]);
    }
    let mut x = Vector6::zeros();
    for i in (0..N).rev() {
        let later: f64 = (i + 1..N).map(|k| l[k][i] * x[k]).sum();
        x[i] = y[i] * inv_d[i] - later;
    }
    Some(x)
}

impl Plant for NonlinearPlant {
    fn state_len(&self) -> usize {
        self.layout.len
    }

    fn state_names(&self) -> Vec<String> {
        let mut n: Vec<String> = [
            "north_m",
            "east_m",
            "down_m",
            "u_m_s",
            "v_m_s",
            "w_m_s",
            "q_w",
            "q_x",
            "q_y",
            "q_z",
            "p_rad_s",
            "q_rad_s",
            "r_rad_s",
            "azimuth_rad",
            "rotor_speed_rad_s",
            "engine_torque_n_m",
            "governor_integral_rad",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for r in &self.aircraft.rotors {
            for k in 0..r.blades {
                n.push(format!("{}_beta_{}_rad", r.name, k + 1));
            }
            for k in 0..r.blades {
                n.push(format!("{}_beta_dot_{}_rad_s", r.name, k + 1));
            }
            for s in ["lambda0", "lambda1s", "lambda1c"] {
                n.push(format!("{}_{s}", r.name));
            }
        }
        for p in &self.aircraft.propellers {
            n.push(format!("{}_lambda", p.name));
        }
        for c in Controls::NAMES {
            n.push(format!("{c}_position_rad"));
        }
        n
    }

    fn derivative(&self, x: &[f64], u: &Controls, env: &Environment, dx: &mut [f64]) {
        self.evaluate(x, u, env, dx, None);
    }

    fn actuator_positions(&self, x: &[f64]) -> Controls {
        Controls::from_slice(&x[self.layout.actuator_states()])
    }

    fn set_actuator_positions(&self, x: &mut [f64], controls: &Controls) {
        NonlinearPlant::set_actuator_positions(self, x, controls);
    }

    /// See [`NonlinearPlant::initial_state`].
    fn initial_state(
        &self,
        rb: &RigidBodyState,
        controls: &Controls,
        env: &Environment,
    ) -> Vec<f64> {
        NonlinearPlant::initial_state(self, rb, controls, env)
    }

    /// The trim of [`crate::trim::trim`] (cold-started).
    fn level_trim(&self, airspeed_m_s: f64) -> Result<(Vec<f64>, Controls), TrimFailure> {
        let t = crate::trim::trim(self, &crate::trim::TrimCondition::level(airspeed_m_s), None)?;
        Ok((t.state, t.controls))
    }

    /// Engine torque times rotor speed over the drivetrain's maximum power.
    fn power_fraction(&self, x: &[f64]) -> Option<f64> {
        let d = self.drivetrain_state(x);
        Some(d.engine_torque_n_m * d.rotor_speed_rad_s / self.aircraft.drivetrain.power_max_w())
    }

    /// V of [`crate::schedule`], Ω the rotor-speed state.
    fn schedule(&self, x: &[f64], env: &Environment) -> Schedule {
        Schedule {
            airspeed_m_s: crate::schedule::of_state(&self.rigid_body(x), env),
            rotor_speed_rad_s: x[self.layout.rotor_speed()],
        }
    }

    /// [`Steps::ground_s`] near the ground ([`ground::near_ground`]), else [`Steps::air_s`].
    fn step_s(&self, x: &[f64], env: &Environment) -> f64 {
        let rb = RigidBodyState::from_slice(x);
        if ground::near_ground(&self.aircraft.gear, &rb, env.ground_down_m) {
            self.steps.ground_s
        } else {
            self.steps.air_s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mass_matrix_solve_is_the_lu_solution_and_refuses_an_indefinite_matrix() {
        // A symmetric positive definite matrix with couplings of every sign, as a mass matrix
        // of airframe and blades has.
        let a = Matrix6::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
        let m = a * a.transpose() + Matrix6::identity() * 0.5;
        let b = Vector6::new(1.0, -2.0, 0.5, 3.0, -0.25, 4.0);
        let x = ldlt_solve(&m, &b).expect("positive definite");
        let lu = m.lu().solve(&b).unwrap();
        assert!((x - lu).norm() < 1e-12 * lu.norm(), "{x} {lu}");
        assert!((m * x - b).norm() < 1e-12 * b.norm());
        // Indefinite, or NaN: refused (the caller falls back to LU).
        let mut indefinite = m;
        indefinite[(2, 2)] = -1.0;
        assert!(ldlt_solve(&indefinite, &b).is_none());
        assert!(ldlt_solve(&(m * f64::NAN), &b).is_none());
    }

    #[test]
    fn mean_of_reports_averages_numbers_or_s_flags_and_keeps_counts() {
        let mut a = Report {
            airspeed_m_s: 10.0,
            ..Default::default()
        };
        a.gear.legs_in_contact = 3;
        a.rotors.push(RotorReport {
            name: "main".into(),
            thrust_n: 100.0,
            ..Default::default()
        });
        let mut b = a.clone();
        b.airspeed_m_s = 20.0;
        b.rotors[0].thrust_n = 300.0;
        b.drivetrain.power_limited = true;
        let m = Report::mean(&[a, b]);
        assert_eq!(m.airspeed_m_s, 15.0);
        assert_eq!(m.rotors[0].thrust_n, 200.0);
        assert_eq!(m.rotors[0].name, "main");
        assert_eq!(m.gear.legs_in_contact, 3);
        assert!(m.drivetrain.power_limited);
    }

    #[test]
    fn the_blades_add_to_the_airframe_and_their_flap_freedom_is_taken_out() {
        // Lynx: hingeless rotor as a centre spring (e = 0), four blades of mb = 49.7 kg and
        // Iβ = 678.1 kg m², hub 1.274 m above the CG on a shaft tilted 4° forward.
        let ac = crate::aircraft::Aircraft::builtin("lynx").unwrap();
        let r = &ac.rotors[0];
        let (nb, mb, ib) = (r.blades as f64, r.blade_mass_kg, r.flap_inertia_kg_m2);
        let h = 1.274;
        let (st, ct) = 4f64.to_radians().sin_cos();
        assert_eq!(
            ac.mass.mass_kg, 4313.7,
            "[mass] is the published airframe, verbatim"
        );
        approx::assert_relative_eq!(ac.total_mass_kg(), 4313.7 + nb * mb, epsilon = 1e-9);
        // At rest, rigid: the blade set's inertia about the shaft axis (nb Iβ) and about the
        // in-plane axes (nb Iβ/2), tilted, plus the blades' mass at the hub height.
        let rest = ac.rigid_mass_at_rest().inertia_body;
        let ixx = ac.mass.inertia_body[(0, 0)];
        approx::assert_relative_eq!(
            rest[(0, 0)],
            ixx + nb * mb * h * h + nb * ib * (ct * ct / 2.0 + st * st),
            max_relative = 1e-9
        );
        // Flying, blades at zero flap: a centre-spring blade carries no in-plane inertia to
        // the body, so the coupled roll inertia is the airframe's plus the blades' mass at the
        // hub height and their shaft-axis inertia seen through the tilt.
        let plant = NonlinearPlant::new(ac);
        let rb = RigidBodyState::default();
        let x = plant.initial_state(&rb, &Controls::default(), &Environment::free_air());
        let mut dx = vec![0.0; plant.layout.len];
        let mut report = Report::default();
        plant.evaluate(
            &x,
            &Controls::default(),
            &Environment::free_air(),
            &mut dx,
            Some(&mut report),
        );
        let coupled = report.mass_matrix_coupled[3][3];
        approx::assert_relative_eq!(
            coupled,
            ixx + nb * mb * h * h + nb * ib * st * st,
            max_relative = 1e-9
        );
        // Well above the 2767 − 2·678 ≈ 1400 kg m² of reading [mass] as the whole aircraft.
        assert!(coupled > 3000.0, "{coupled}");
    }

    #[test]
    fn lift_shares_split_the_vertical_force() {
        let mut r = Report::default();
        r.rotors.push(RotorReport {
            aero: LoadsReport {
                force_body_n: [0.0, 0.0, -750.0],
                ..Default::default()
            },
            ..Default::default()
        });
        r.surfaces.push(SurfaceReport {
            loads: LoadsReport {
                force_body_n: [0.0, 0.0, -250.0],
                ..Default::default()
            },
            ..Default::default()
        });
        let s = r.lift_shares();
        assert_eq!((s.rotors, s.surfaces), (0.75, 0.25));
    }
}
