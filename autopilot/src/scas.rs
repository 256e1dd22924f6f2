//! The stability and control augmentation system of the paper's Fig. 5: from a [`Reference`]
//! (heading-frame ground speeds, climb rate, heading and their feed-forwards) and the measured
//! [`VehicleState`] to the six actuator commands, once per control period.
//!
//! # Law
//! With ρ = (V, Ω) the plant's scheduling point ([`VehicleState::schedule`]: the scheduling
//! speed of [`sim::schedule`] and the rotor speed) and the gains and trim
//! interpolated there ([`GainSchedule::at`]):
//!
//! command = U0(ρ) + M(V)·(F(ρ)·[δx; δa] + a_ff(ρ)·a_ref + ζ) + b
//!
//! - δx, the point states' perturbations from their targets: body-axis ground velocity minus
//!   the reference velocity resolved at the target attitude; p, q, r minus the rates of the
//!   planned turn; φ minus the trim roll plus the coordinated-turn bank atan(V_ref ψ̇_ref / g);
//!   θ minus θ_trim(V) (the paper's θ_ref) and the reference's pitch offset, and without Pa
//!   minus the tilt −atan(a_ref/g) that gives the planned acceleration (a_ff is zero then: the
//!   speed is flown by the attitude alone); ψ minus the heading reference (wrapped);
//! - δa, the actuator positions minus U0; M(V), the channel-to-actuator mix with the yaw
//!   command split onto Pd and δr ([`command_mix`]);
//! - ζ, one integrator per command channel, ζ̇ = H(ρ)·e with e the tracking errors of forward,
//!   lateral and climb speed and heading (measured in the heading frame);
//! - b, the bumpless-transfer offset of each actuator: at an engage in the air it takes up the
//!   difference between the actuator positions and the law, so that the first command equals
//!   the positions, and then washes out with the time constant [`TRANSFER_TIME_CONSTANT_S`].
//!   Taking that difference into integrators instead would leave whatever part of it lies
//!   outside the range of the integral gains (five channels, four tracked errors) in the
//!   commands for the whole flight, holding the pitch attitude off its schedule; washed out,
//!   it goes and the integrators take up the steady part.
//!
//! At a frozen point, a constant reference and b = 0 this is exactly the design's law
//! v = G x ([`crate::design`]).
//!
//! # Limits, anti-windup, ground
//! Each command is clamped to its actuator's position limits and to the band the actuator can
//! follow at its rate limit, position ± rate·τ (a command past that band moves the first-order
//! actuator no faster). Conditional integration is the anti-windup: an integrator does not
//! integrate further into a limit one of its actuators is held at. On the ground (weight on
//! wheels) only the collective's climb-rate integrator runs (lift-off); the others hold. An
//! engage on the ground (a take-off) starts from the law itself (b = 0, ζ = 0): the trim
//! feed-forward is the right start and the actuators' rate limits smooth the step.
//!
//! A state or reference with a non-finite value is refused: the previous command is held.

use crate::design::{command_mix, yaw_split};
use crate::gains::{
    CHANNEL_COUNT, CHANNELS, CLIMB_RATE, FEEDBACK, GainSchedule, Scheduled, THETA0, TRACKED_COUNT,
};
use crate::reference::Reference;
use crate::state::VehicleState;
use nalgebra::{Rotation3, SVector, Vector3};
use sim::actuators::Actuators;
use sim::aircraft::Aircraft;
use sim::angle::wrap_pi;
use sim::controls::Controls;
use sim::lpv::{INPUTS, STATES};
use sim::plant::Schedule;
use sim::point_state::PointState;
use sim::rigid_body::STANDARD_GRAVITY_M_S2;
use sim::trim::TrimSchedule;
use thiserror::Error;

/// Column of the climb-rate error among the tracked outputs.
/// Washout time constant of the bumpless-transfer offset (s): slower than the attitude loops
/// (closed-loop poles faster than −1 1/s), so an engage does not jolt the attitude, and faster
/// than the speed integrators (slowest pole about −0.13 1/s), which take over the steady part.
pub const TRANSFER_TIME_CONSTANT_S: f64 = 2.0;

/// Why a SCAS could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ScasError {
    #[error(
        "the gain schedule was designed for aircraft `{gains}`, not for `{aircraft}`: run \
         design-gains for this aircraft"
    )]
    AircraftMismatch { gains: String, aircraft: String },
}

/// Allowed range of the per-channel tuning factors.
pub const GAIN_SCALE_RANGE: (f64, f64) = (0.5, 1.5);

/// The SCAS: gains, limits and its integrator state.
#[derive(Debug, Clone)]
pub struct Scas {
    gains: GainSchedule,
    actuators: Actuators,
    trim: TrimSchedule,
    /// Integrators ζ per command channel (rad), [A1 B1 yaw θ0 Pa].
    integrator_rad: [f64; CHANNEL_COUNT],
    /// Bumpless-transfer offsets b per actuator (rad), [A1 B1 Pd θ0 Pa δr].
    transfer_rad: [f64; INPUTS],
    /// Tuning factor per command channel on its feedback and integral gains (1: as designed).
    gain_scale: [f64; CHANNEL_COUNT],
    /// The last command (held when an input is refused).
    last_command: Controls,
    /// Whether the integrators have been initialised from a state.
    engaged: bool,
    /// The actuator the law flies without ([`Controls::NAMES`] order), after a failure.
    lost: Option<usize>,
    /// Whether that actuator is healthy and commanded to its trim at the scheduled speed
    /// ([`Scas::set_aside`]) rather than where it stands (a failed one).
    lost_to_trim: bool,
}

/// One evaluation of the law without its limits.
struct LawOutput {
    /// Commands before the limits: U0 + M·v + z.
    command: [f64; INPUTS],
    /// Per-channel integrator rates ζ̇ = H·e (masked on the ground).
    channel_rates: SVector<f64, CHANNEL_COUNT>,
    /// The channel-to-actuator mix at this speed.
    mix: nalgebra::SMatrix<f64, INPUTS, CHANNEL_COUNT>,
}

fn state_is_finite(s: &VehicleState) -> bool {
    s.vel_ned_m_s.iter().all(|v| v.is_finite())
        && s.air_vel_body_m_s.iter().all(|v| v.is_finite())
        && s.omega_body_rad_s.iter().all(|v| v.is_finite())
        && s.ned_from_body.coords.iter().all(|v| v.is_finite())
        && s.schedule.airspeed_m_s.is_finite()
        && s.schedule.rotor_speed_rad_s.is_finite()
        && s.controls.is_finite()
}

impl Scas {
    /// A SCAS for `aircraft` with `gains` (designed for an aircraft of the same name).
    pub fn new(aircraft: &Aircraft, gains: GainSchedule) -> Result<Self, ScasError> {
        if gains.provenance().aircraft_name != aircraft.name {
            return Err(ScasError::AircraftMismatch {
                gains: gains.provenance().aircraft_name.clone(),
                aircraft: aircraft.name.clone(),
            });
        }
        let hover = gains.at(0.0, gains.rotor_speed_rad_s()[0]);
        let mut u0 = [0.0; INPUTS];
        u0.copy_from_slice(hover.trim_controls_rad.as_slice());
        let last_command = aircraft.actuators.clamp_command(&Controls::from_array(u0));
        Ok(Self {
            gains,
            actuators: aircraft.actuators,
            trim: aircraft.trim.clone(),
            integrator_rad: [0.0; CHANNEL_COUNT],
            transfer_rad: [0.0; INPUTS],
            gain_scale: [1.0; CHANNEL_COUNT],
            last_command,
            engaged: false,
            lost: None,
            lost_to_trim: false,
        })
    }

    /// The tuning factor of each command channel ([`CHANNELS`] order).
    pub fn gain_scale(&self) -> [f64; CHANNEL_COUNT] {
        self.gain_scale
    }

    /// Sets the tuning factor of one command channel ([`CHANNELS`] order): it multiplies the
    /// channel's designed feedback, feed-forward and integral gains. Refused outside
    /// [`GAIN_SCALE_RANGE`] (the designed loops keep ≥ 6 dB of gain margin, so halving or
    /// doubling a channel stays inside what the check verified only near 1 — `scas check`
    /// judges the designed gains).
    pub fn set_gain_scale(&mut self, channel: usize, factor: f64) -> Result<(), String> {
        let (lo, hi) = GAIN_SCALE_RANGE;
        let Some(slot) = self.gain_scale.get_mut(channel) else {
            return Err(format!(
                "channel {channel} is not one of 0..{CHANNEL_COUNT}"
            ));
        };
        if !(factor >= lo && factor <= hi) {
            return Err(format!(
                "gain factor {factor} of channel {} is outside {lo}…{hi}",
                CHANNELS[channel]
            ));
        }
        *slot = factor;
        Ok(())
    }

    /// The gain schedule in use.
    pub fn gains(&self) -> &GainSchedule {
        &self.gains
    }

    /// The integrators ζ per command channel (rad, [A1 B1 yaw θ0 Pa]).
    pub fn integrators_rad(&self) -> [f64; CHANNEL_COUNT] {
        self.integrator_rad
    }

    /// Bumpless engage: in the air, integrators cleared and the transfer offsets set so that
    /// the first command equals the current actuator positions (for a reference equal to the
    /// current velocities and heading), the offsets then washing out; on the ground (a
    /// take-off) both start at zero (see the module docs). A state with non-finite values
    /// leaves the SCAS disengaged (the next update retries).
    pub fn reset(&mut self, state: &VehicleState) {
        self.engaged = false;
        if !state_is_finite(state) {
            return;
        }
        self.integrator_rad = [0.0; CHANNEL_COUNT];
        self.transfer_rad = [0.0; INPUTS];
        if state.on_ground {
            self.last_command = state.controls;
            self.engaged = true;
            return;
        }
        let v = state.heading_frame_velocity_m_s();
        let (_, _, psi) = state.euler_rad();
        let hold = Reference {
            forward_speed_m_s: v.x,
            forward_accel_m_s2: 0.0,
            lateral_speed_m_s: v.y,
            climb_rate_m_s: v.z,
            heading_rad: psi,
            turn_rate_rad_s: 0.0,
            pitch_offset_rad: 0.0,
        };
        let law = self.law(&hold, state);
        let actual = state.controls.to_array();
        for ((b, a), c) in self.transfer_rad.iter_mut().zip(actual).zip(law.command) {
            *b = a - c;
        }
        self.last_command = state.controls;
        self.engaged = true;
    }

    /// Re-allocation after actuator `lost` ([`Controls::NAMES`] order) has jammed or run
    /// away: from now on the law mixes no command onto it (its yaw share goes to the other yaw
    /// control), flies the schedule designed without it where the gain file has one (else the
    /// nominal gains, with the lost actuator's row removed), and engages again bumplessly
    /// from the current state. Returns whether a re-allocated schedule was found.
    pub fn reallocate(&mut self, lost: usize, state: &VehicleState) -> bool {
        self.fly_without(lost, false, state)
    }

    /// Re-allocation without a healthy actuator `aside` whose effect has changed (after a
    /// propeller is lost, Pa and Pd move the one that is left): the law flies as after
    /// [`Scas::reallocate`], but commands `aside` to its trim at the scheduled speed (moving
    /// there from where it stands at the bumpless-transfer rate) instead of leaving it where it
    /// is. Returns whether a schedule designed without it was found.
    pub fn set_aside(&mut self, aside: usize, state: &VehicleState) -> bool {
        self.fly_without(aside, true, state)
    }

    /// Flies on without actuator `i` (commanded to its trim or where it stands) and engages
    /// again bumplessly; whether the gain file has a schedule designed without it.
    fn fly_without(&mut self, i: usize, to_trim: bool, state: &VehicleState) -> bool {
        self.lost = Some(i);
        self.lost_to_trim = to_trim;
        self.reset(state);
        self.gains.has_reallocation(i)
    }

    /// The actuator the law flies without, if any ([`Controls::NAMES`] order).
    pub fn lost(&self) -> Option<usize> {
        self.lost
    }

    /// One control period: commands (rad) within the actuators' position limits, never NaN.
    pub fn update(&mut self, dt_s: f64, reference: &Reference, state: &VehicleState) -> Controls {
        if !(dt_s.is_finite() && dt_s >= 0.0 && reference.is_finite() && state_is_finite(state)) {
            return self.last_command;
        }
        if !self.engaged {
            self.reset(state);
        }
        let law = self.law(reference, state);
        let position = state.controls.to_array();
        let mut command = [0.0; INPUTS];
        // Per actuator: +1 held at its upper bound, −1 at its lower bound, 0 free.
        let mut held = [0.0; INPUTS];
        for (i, ch) in self.actuators.channels.iter().enumerate() {
            let band = ch.rate_limit_rad_s * ch.time_constant_s;
            let lo = ch.min_rad.max(position[i] - band).min(ch.max_rad);
            let hi = ch.max_rad.min(position[i] + band).max(lo);
            let c = law.command[i];
            command[i] = c.clamp(lo, hi);
            held[i] = if c > hi {
                1.0
            } else if c < lo {
                -1.0
            } else {
                0.0
            };
        }
        // Conditional integration: a channel stops when it would drive a held actuator further.
        for j in 0..CHANNEL_COUNT {
            let rate = law.channel_rates[j];
            let into_limit = (0..INPUTS).any(|i| held[i] * law.mix[(i, j)] * rate > 0.0);
            if !into_limit {
                self.integrator_rad[j] += rate * dt_s;
            }
        }
        let decay = (-dt_s / TRANSFER_TIME_CONSTANT_S).exp();
        self.transfer_rad.iter_mut().for_each(|b| *b *= decay);
        self.last_command = Controls::from_array(command);
        self.last_command
    }

    /// The law at the current integrators (no limits).
    fn law(&self, reference: &Reference, state: &VehicleState) -> LawOutput {
        let Schedule {
            airspeed_m_s: airspeed,
            rotor_speed_rad_s,
        } = state.schedule;
        let s: Scheduled = self
            .gains
            .at_without(self.lost, airspeed, rotor_speed_rad_s);
        let (k_pd, k_r) = yaw_split(&self.trim, airspeed);
        let mix = command_mix(k_pd, k_r, self.lost);
        let (phi, theta, psi) = state.euler_rad();
        let turn = reference.turn_rate_rad_s;
        let phi_t = s.trim_state[PointState::ROLL]
            + (reference.forward_speed_m_s * turn / STANDARD_GRAVITY_M_S2).atan();
        // Without Pa the speed is flown by the pitch attitude alone, and the law has no
        // feed-forward of the planned acceleration (`forward_accel_gain` is zero): it is the
        // attitude's instead, the tilt -atan(a/g) of a thrust equal to the weight that gives it.
        let accel_tilt = if self.lost == Some(Controls::PA) {
            -(reference.forward_accel_m_s2 / STANDARD_GRAVITY_M_S2).atan()
        } else {
            0.0
        };
        let theta_t = s.trim_state[PointState::PITCH] + reference.pitch_offset_rad + accel_tilt;
        // Body rates of a steady turn at the current attitude.
        let rates_t = Vector3::new(
            -turn * theta.sin(),
            turn * theta.cos() * phi.sin(),
            turn * theta.cos() * phi.cos(),
        );
        // The reference velocity (heading frame, z down) resolved at the target attitude.
        let body_from_heading = (Rotation3::from_axis_angle(&Vector3::y_axis(), theta_t)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), phi_t))
        .inverse();
        let v_ref = body_from_heading
            * Vector3::new(
                reference.forward_speed_m_s,
                reference.lateral_speed_m_s,
                -reference.climb_rate_m_s,
            );
        let v_body = state
            .ned_from_body
            .inverse_transform_vector(&state.vel_ned_m_s);
        let heading_error = wrap_pi(psi - reference.heading_rad);
        let mut delta = SVector::<f64, FEEDBACK>::zeros();
        for i in 0..3 {
            delta[PointState::VELOCITY.start + i] = v_body[i] - v_ref[i];
            delta[PointState::RATES.start + i] = state.omega_body_rad_s[i] - rates_t[i];
        }
        delta[PointState::ROLL] = phi - phi_t;
        delta[PointState::PITCH] = theta - theta_t;
        delta[PointState::YAW] = heading_error;
        let position = state.controls.to_array();
        for i in 0..INPUTS {
            delta[STATES + i] = position[i] - s.trim_controls_rad[i];
        }
        let scale = SVector::<f64, CHANNEL_COUNT>::from(self.gain_scale);
        let v = (s.feedback_gain * delta + s.forward_accel_gain * reference.forward_accel_m_s2)
            .component_mul(&scale)
            + SVector::<f64, CHANNEL_COUNT>::from(self.integrator_rad);
        let increments = mix * v;
        let mut command = [0.0; INPUTS];
        for i in 0..INPUTS {
            command[i] = s.trim_controls_rad[i] + increments[i] + self.transfer_rad[i];
        }
        // A lost actuator is commanded where it is: the law no longer moves it; one set aside
        // follows its trim.
        if let Some(i) = self.lost {
            command[i] = if self.lost_to_trim {
                s.trim_controls_rad[i] + self.transfer_rad[i]
            } else {
                position[i]
            };
        }
        let hv = state.heading_frame_velocity_m_s();
        let errors = SVector::<f64, TRACKED_COUNT>::from_column_slice(&[
            hv.x - reference.forward_speed_m_s,
            hv.y - reference.lateral_speed_m_s,
            hv.z - reference.climb_rate_m_s,
            heading_error,
        ]);
        let mut channel_rates = (s.integral_gain * errors).component_mul(&scale);
        if state.on_ground {
            channel_rates = SVector::zeros();
            channel_rates[THETA0] =
                scale[THETA0] * s.integral_gain[(THETA0, CLIMB_RATE)] * errors[CLIMB_RATE];
        }
        LawOutput {
            command,
            channel_rates,
            mix,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gains::tests::synthetic_with;
    use crate::gains::{B1, PA, YAW};
    use sim::rigid_body::ned_from_body_euler;
    use std::f64::consts::PI;

    fn aircraft() -> Aircraft {
        Aircraft::default_aircraft()
    }

    /// Mid-range actuator positions of the aircraft.
    fn mid_controls(a: &Aircraft) -> Controls {
        let mut c = [0.0; INPUTS];
        for (v, ch) in c.iter_mut().zip(&a.actuators.channels) {
            *v = 0.5 * (ch.min_rad + ch.max_rad);
        }
        Controls::from_array(c)
    }

    fn state(controls: Controls) -> VehicleState {
        VehicleState {
            time_s: 0.0,
            pos_ned_m: Vector3::zeros(),
            vel_ned_m_s: Vector3::new(12.0, 1.0, -0.5),
            air_vel_body_m_s: Vector3::new(12.0, 1.0, 0.3),
            ned_from_body: ned_from_body_euler(0.02, -0.03, 0.4),
            omega_body_rad_s: Vector3::new(0.01, -0.02, 0.03),
            schedule: Schedule {
                airspeed_m_s: 12.0,
                rotor_speed_rad_s: 27.0,
            },
            power_fraction: 0.5,
            height_agl_m: 20.0,
            on_ground: false,
            controls,
        }
    }

    /// A deterministic sequence in [−1, 1).
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn engage_is_bumpless() {
        let a = aircraft();
        let mut scas = Scas::new(&a, synthetic_with(&a.name, |_| {})).unwrap();
        let s = state(mid_controls(&a));
        scas.reset(&s);
        let v = s.heading_frame_velocity_m_s();
        let hold = Reference {
            forward_speed_m_s: v.x,
            forward_accel_m_s2: 0.0,
            lateral_speed_m_s: v.y,
            climb_rate_m_s: v.z,
            heading_rad: s.euler_rad().2,
            turn_rate_rad_s: 0.0,
            pitch_offset_rad: 0.0,
        };
        let c = scas.update(0.01, &hold, &s).to_array();
        for (i, (c, p)) in c.iter().zip(s.controls.to_array()).enumerate() {
            assert!(
                (c - p).abs() < 1e-12,
                "actuator {i}: command {c} vs position {p}"
            );
        }
    }

    /// Gains trimmed at the actuators' mid positions with every path zero except the one
    /// `path` sets.
    fn one_path(a: &Aircraft, path: impl Fn(&mut crate::gains::GainNode)) -> GainSchedule {
        let mid = mid_controls(a).to_array();
        synthetic_with(&a.name, |n| {
            n.trim_controls_rad = mid.to_vec();
            for row in n.feedback_gain.iter_mut().chain(n.integral_gain.iter_mut()) {
                row.iter_mut().for_each(|g| *g = 0.0);
            }
            n.forward_accel_gain.iter_mut().for_each(|g| *g = 0.0);
            path(n);
        })
    }

    #[test]
    fn a_channel_gain_factor_scales_that_channel_and_refuses_bad_values() {
        // Only a feedback path from the forward-speed error to Pa, trimmed at the positions.
        let a = aircraft();
        let gains = one_path(&a, |n| n.feedback_gain[PA][0] = 0.001);
        let s = state(mid_controls(&a));
        let mut r = Reference::hover(s.euler_rad().2);
        r.forward_speed_m_s = s.heading_frame_velocity_m_s().x + 1.0;
        let increment = |factor: f64| {
            let mut scas = Scas::new(&a, gains.clone()).unwrap();
            scas.set_gain_scale(PA, factor).unwrap();
            scas.reset(&s);
            scas.update(0.01, &r, &s).pa_rad - s.controls.pa_rad
        };
        let (one, half) = (increment(1.0), increment(0.5));
        assert!(one.abs() > 1e-6, "the path acts: {one}");
        assert!(
            (half - 0.5 * one).abs() < 1e-9 * one.abs().max(1.0),
            "{half} vs {one}"
        );
        let mut scas = Scas::new(&a, gains).unwrap();
        assert!(scas.set_gain_scale(PA, 3.0).is_err());
        assert!(scas.set_gain_scale(PA, f64::NAN).is_err());
        assert!(scas.set_gain_scale(9, 1.0).is_err());
        assert_eq!(scas.gain_scale(), [1.0; CHANNEL_COUNT]);
    }

    /// The law is looked up at the state's schedule, the plant's ρ, not at a speed of its own:
    /// the same velocities and attitude with V moved from 12 to 20 m/s move the collective by
    /// the trim schedule's change between the two (recomputing V from the body-x air speed,
    /// 12 m/s in both, would not move it).
    #[test]
    fn the_law_is_scheduled_at_the_plant_schedule() {
        let a = aircraft();
        let mid = mid_controls(&a).to_array()[Controls::THETA0];
        // Every path zero; the collective trim 0.2 mrad per m/s of V.
        let gains = one_path(&a, |n| {
            n.trim_controls_rad[Controls::THETA0] = mid + 2e-4 * n.airspeed_m_s;
        });
        let s = state(mid_controls(&a));
        assert_eq!(s.air_vel_body_m_s.x, s.schedule.airspeed_m_s);
        let mut scas = Scas::new(&a, gains).unwrap();
        scas.reset(&s);
        let hold = Reference::hover(s.euler_rad().2);
        let at = |scas: &mut Scas, v: f64| {
            let mut moved = s;
            moved.schedule.airspeed_m_s = v;
            scas.update(0.0, &hold, &moved).theta0_rad
        };
        let (c12, c20) = (at(&mut scas, 12.0), at(&mut scas, 20.0));
        assert!(((c20 - c12) - 2e-4 * 8.0).abs() < 1e-12, "{c12} → {c20}");
    }

    /// After Pd is lost, a heading error moves the rudder alone, by the whole yaw command, and
    /// Pd is commanded where it stands; before, the two shared it by the aircraft's split.
    #[test]
    fn a_reallocated_law_leaves_the_lost_actuator_and_moves_the_other_yaw_control() {
        let a = aircraft();
        let gains = one_path(&a, |n| n.feedback_gain[YAW][8] = -0.5);
        let s = state(mid_controls(&a));
        let heading = s.euler_rad().2;
        // dt = 0: neither the integrators nor the transfer offsets move between the calls.
        let yaw_increment = |scas: &mut Scas| {
            let mut at = |h: f64| scas.update(0.0, &Reference::hover(h), &s).to_array();
            let (c0, c1) = (at(heading), at(heading - 0.01));
            (c1[2] - c0[2], c1[5] - c0[5], c1[2])
        };
        let mut scas = Scas::new(&a, gains).unwrap();
        scas.reset(&s);
        let (pd, rudder, _) = yaw_increment(&mut scas);
        let v = s.schedule.airspeed_m_s;
        let (k_pd, k_r) = yaw_split(&a.trim, v);
        // Heading 0.01 rad right of the reference: a yaw command of −0.5 · 0.01 rad.
        assert!(
            (pd + 0.005 * k_pd).abs() < 1e-12,
            "{pd} vs {}",
            -0.005 * k_pd
        );
        assert!((rudder + 0.005 * k_r).abs() < 1e-12, "{rudder}");
        assert!(
            !scas.reallocate(2, &s),
            "the synthetic file has no schedule without Pd"
        );
        assert_eq!(scas.lost(), Some(2));
        let (pd, rudder, pd_command) = yaw_increment(&mut scas);
        assert_eq!(pd, 0.0);
        assert_eq!(pd_command, s.controls.pd_rad);
        assert!((rudder + 0.005).abs() < 1e-12, "{rudder}");
    }

    /// After a propeller loss Pa is healthy but set aside: the law commands it from where it
    /// stands (bumplessly) to its trim at the scheduled speed, as the transfer offset decays;
    /// a failed actuator stays where it stands.
    #[test]
    fn an_actuator_set_aside_goes_to_its_trim_and_a_lost_one_stays() {
        let a = aircraft();
        let gains = one_path(&a, |n| n.feedback_gain[YAW][8] = -0.5);
        // The synthetic gains are trimmed at the mid positions: Pa 0.1 rad beyond.
        let mut controls = mid_controls(&a);
        controls.pa_rad += 0.1;
        let s = state(controls);
        let r = Reference::hover(s.euler_rad().2);
        let trim = gains
            .at(s.schedule.airspeed_m_s, s.schedule.rotor_speed_rad_s)
            .trim_controls_rad[Controls::PA];
        let start = s.controls.pa_rad;
        assert!(
            (start - trim).abs() > 0.01,
            "the test needs Pa away from its trim"
        );
        let mut scas = Scas::new(&a, gains).unwrap();
        scas.reset(&s);
        assert!(!scas.set_aside(Controls::PA, &s));
        assert_eq!(scas.lost(), Some(Controls::PA));
        let pa = |scas: &Scas| scas.law(&r, &s).command[Controls::PA];
        assert!((pa(&scas) - start).abs() < 1e-12);
        // Ten transfer time constants: within e^-10 of the way.
        let periods = (10.0 * TRANSFER_TIME_CONSTANT_S / 0.01).ceil() as usize;
        for _ in 0..periods {
            scas.update(0.01, &r, &s);
        }
        let left = (pa(&scas) - trim) / (start - trim);
        assert!((0.0..5e-5).contains(&left), "{left}");
        // Failed, it is commanded where it stands, however long.
        scas.reallocate(Controls::PA, &s);
        for _ in 0..periods {
            scas.update(0.01, &r, &s);
        }
        assert_eq!(pa(&scas), start);
    }

    /// Without Pa the planned acceleration is fed forward as the pitch attitude's target, the
    /// tilt −atan(a/g): a deceleration of 1.5 m/s² moves the law as a pitch offset of
    /// atan(1.5/g) nose up does, through the pitch feedback to B1. With Pa, the acceleration
    /// goes only through the (here zero) acceleration gains and moves nothing.
    #[test]
    fn without_pa_a_planned_acceleration_is_a_pitch_attitude() {
        let a = aircraft();
        let gains = one_path(&a, |n| n.feedback_gain[B1][PointState::PITCH] = -0.8);
        let s = state(mid_controls(&a));
        let hold = Reference::hover(s.euler_rad().2);
        let braking = Reference {
            forward_accel_m_s2: -1.5,
            ..hold
        };
        let nose_up = Reference {
            pitch_offset_rad: (1.5 / STANDARD_GRAVITY_M_S2).atan(),
            ..hold
        };
        let mut scas = Scas::new(&a, gains).unwrap();
        scas.reset(&s);
        let b1 = |scas: &Scas, r: &Reference| scas.law(r, &s).command[Controls::B1];
        assert_eq!(b1(&scas, &braking), b1(&scas, &hold));
        assert!((b1(&scas, &nose_up) - b1(&scas, &hold)).abs() > 0.05);
        scas.reallocate(Controls::PA, &s);
        assert!((b1(&scas, &braking) - b1(&scas, &nose_up)).abs() < 1e-15);
    }

    #[test]
    fn anti_windup_holds_the_integrator_at_a_limit() {
        // Only an integral path from the forward-speed error to Pa, trimmed at the positions.
        let a = aircraft();
        let gains = one_path(&a, |n| n.integral_gain[PA][0] = 1.0);
        let mut scas = Scas::new(&a, gains).unwrap();
        let s = state(mid_controls(&a));
        scas.reset(&s);
        let z0 = scas.integrators_rad()[4];
        // 10 m/s behind the reference: the Pa integrator runs down at 10 rad/s into its band.
        let mut r = Reference::hover(s.euler_rad().2);
        r.forward_speed_m_s = s.heading_frame_velocity_m_s().x + 10.0;
        let ch = a.actuators.channels[4];
        let lo = (s.controls.pa_rad - ch.rate_limit_rad_s * ch.time_constant_s).max(ch.min_rad);
        let mut held = None;
        for _ in 0..200 {
            let c = scas.update(0.01, &r, &s);
            assert!(c.pa_rad >= lo - 1e-15);
            if c.pa_rad == lo {
                let z = scas.integrators_rad()[4];
                match held {
                    None => held = Some(z),
                    Some(h) => assert_eq!(z, h, "the integrator moved on at the limit"),
                }
            }
        }
        let h = held.expect("the command reached its limit");
        assert!(h < z0 && h > z0 - 1.0, "held at {h} from {z0}");
        // Error reversed: the command leaves the limit on the next step (no wound-up excess).
        r.forward_speed_m_s -= 20.0;
        scas.update(0.01, &r, &s);
        let c = scas.update(0.01, &r, &s);
        assert!(c.pa_rad > lo, "still at the limit: {}", c.pa_rad);
    }

    #[test]
    fn commands_stay_within_the_position_limits() {
        let a = aircraft();
        // Large gains so that most commands saturate.
        let gains = synthetic_with(&a.name, |n| {
            for row in n.feedback_gain.iter_mut().chain(n.integral_gain.iter_mut()) {
                row.iter_mut().for_each(|g| *g *= 1000.0);
            }
        });
        let mut scas = Scas::new(&a, gains).unwrap();
        let mut seed = 5;
        for k in 0..500 {
            let mut c = [0.0; INPUTS];
            for (v, ch) in c.iter_mut().zip(&a.actuators.channels) {
                let t = 0.5 * (lcg(&mut seed) + 1.0);
                *v = ch.min_rad + t * (ch.max_rad - ch.min_rad);
            }
            let mut s = state(Controls::from_array(c));
            s.vel_ned_m_s = Vector3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 80.0;
            s.air_vel_body_m_s = s.vel_ned_m_s;
            s.schedule.airspeed_m_s = s.vel_ned_m_s.x;
            s.on_ground = k % 7 == 0;
            let r = Reference {
                forward_speed_m_s: 40.0 * lcg(&mut seed),
                forward_accel_m_s2: 3.0 * lcg(&mut seed),
                lateral_speed_m_s: 10.0 * lcg(&mut seed),
                climb_rate_m_s: 5.0 * lcg(&mut seed),
                heading_rad: 4.0 * lcg(&mut seed),
                turn_rate_rad_s: 0.3 * lcg(&mut seed),
                pitch_offset_rad: 0.0,
            };
            let out = scas.update(0.01, &r, &s).to_array();
            for (i, (v, ch)) in out.iter().zip(&a.actuators.channels).enumerate() {
                assert!(
                    v.is_finite() && *v >= ch.min_rad && *v <= ch.max_rad,
                    "case {k}, actuator {i}: {v}"
                );
                // Within the band the actuator follows at its rate limit.
                let band = ch.rate_limit_rad_s * ch.time_constant_s;
                assert!(
                    (v - c[i]).abs() <= band * (1.0 + 1e-12),
                    "case {k}, actuator {i}"
                );
            }
        }
    }

    #[test]
    fn non_finite_inputs_hold_the_last_command() {
        let a = aircraft();
        let mut scas = Scas::new(&a, synthetic_with(&a.name, |_| {})).unwrap();
        let s = state(mid_controls(&a));
        let r = Reference::hover(0.0);
        let good = scas.update(0.01, &r, &s);
        let mut bad = s;
        bad.omega_body_rad_s.y = f64::NAN;
        assert_eq!(scas.update(0.01, &r, &bad), good);
        let mut bad_ref = r;
        bad_ref.heading_rad = f64::INFINITY;
        assert_eq!(scas.update(0.01, &bad_ref, &s), good);
        assert_eq!(scas.update(f64::NAN, &r, &s), good);
        // Never engaged on a NaN state: the first command is the trim, finite.
        let mut fresh = Scas::new(&a, synthetic_with(&a.name, |_| {})).unwrap();
        fresh.reset(&bad);
        assert!(fresh.update(0.01, &r, &bad).is_finite());
    }

    #[test]
    fn on_the_ground_only_the_collective_integrates() {
        let a = aircraft();
        let mut scas = Scas::new(&a, synthetic_with(&a.name, |_| {})).unwrap();
        let mut s = state(mid_controls(&a));
        s.on_ground = true;
        scas.reset(&s);
        let z0 = scas.integrators_rad();
        let mut r = Reference::hover(1.0);
        r.climb_rate_m_s = 2.0;
        r.forward_speed_m_s = 5.0;
        scas.update(0.01, &r, &s);
        let z1 = scas.integrators_rad();
        for i in 0..CHANNEL_COUNT {
            if i == 3 {
                assert_ne!(z1[i], z0[i], "θ0 integrator frozen on the ground");
            } else {
                assert_eq!(z1[i], z0[i], "integrator {i} ran on the ground");
            }
        }
    }

    #[test]
    fn the_engage_offset_washes_out_and_the_integrators_start_clear() {
        // No feedback at all: the command is U0 + b, b washing out from the engage offset.
        let a = aircraft();
        let gains = synthetic_with(&a.name, |n| {
            for row in n.feedback_gain.iter_mut().chain(n.integral_gain.iter_mut()) {
                row.iter_mut().for_each(|g| *g = 0.0);
            }
        });
        let mut scas = Scas::new(&a, gains).unwrap();
        let s = state(mid_controls(&a));
        scas.reset(&s);
        assert_eq!(scas.integrators_rad(), [0.0; CHANNEL_COUNT]);
        let b0 = scas.transfer_rad;
        assert!(
            b0.iter().any(|b| b.abs() > 0.01),
            "the test needs an offset: {b0:?}"
        );
        let r = Reference::hover(s.euler_rad().2);
        let steps = (TRANSFER_TIME_CONSTANT_S / 0.01).round() as usize;
        for _ in 0..steps {
            scas.update(0.01, &r, &s);
        }
        // One time constant: e⁻¹ of the offset left.
        for (b, b0) in scas.transfer_rad.iter().zip(b0) {
            assert!((b - b0 * (-1.0_f64).exp()).abs() < 1e-12, "{b} from {b0}");
        }
        // Engaged on the ground: no offset, the law itself.
        let mut ground = s;
        ground.on_ground = true;
        scas.reset(&ground);
        assert_eq!(scas.transfer_rad, [0.0; INPUTS]);
    }

    #[test]
    fn gains_of_another_aircraft_are_refused() {
        let a = aircraft();
        let e = Scas::new(&a, synthetic_with("other", |_| {})).unwrap_err();
        assert!(e.to_string().contains("`other`"), "{e}");
    }

    #[test]
    fn angles_wrap_into_minus_pi_pi() {
        assert!((wrap_pi(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert_eq!(wrap_pi(-PI), PI);
        assert!((wrap_pi(0.1 - 4.0 * PI) - 0.1).abs() < 1e-12);
    }
}
