//! Autorotation after a total power loss: what guidance asks of the SCAS, and how the
//! collective and the propellers are flown instead of the SCAS's climb-rate and speed
//! channels.
//!
//! With no power the rotor must be driven by the air: the collective holds the rotor speed
//! (lowered at once, as a pilot does), the propellers go to the pitch at which they neither
//! push nor take power from the drive (their 0.75 R sections at zero angle of attack in the
//! axial flow; the differential pitch Pd still trims yaw), and the speed is held by the pitch
//! attitude, as in any helicopter's glide. Phases, by height above the ground:
//!
//! - **glide** (above `flare_height_m`): toward a point (home) when it lies ahead of the
//!   beam, else into the wind estimate when that blows from ahead of the beam (less ground
//!   speed left at the touch-down), else straight ahead, at `glide_speed_m_s`; the flight path
//!   is what the power balance gives;
//! - **flare** (below `flare_height_m`, or earlier when the ground is nearer than
//!   `flare_time_s` at the present sink rate; down to the cushion): the speed target starts at
//!   the forward speed of the flare's entry and falls to `touchdown_speed_m_s`, nose up: the
//!   aircraft's kinetic energy goes into the rotor and the sink slows. It falls at
//!   `flare_decel_m_s2` scaled by how much of the sink is still to be taken out before the
//!   cushion: the deceleration of the sink that reaches `cushion_sink_m_s` at
//!   `cushion_height_m`, (w² − w_c²) / (2 (h − h_c)), against `flare_sink_decel_m_s2`, the
//!   ratio within 0…1 ([`AutorotationLimits::flare_decel_at`]). A flare that has already
//!   stopped the sink high up eases off and keeps its speed for lower down instead of
//!   ballooning;
//! - **cushion** (below `cushion_height_m`): the collective rises to hold a touch-down sink of
//!   `cushion_sink_m_s`, spending the rotor's energy (its speed may fall now);
//! - on the gear: collective down (flat pitch), the landing detector of guidance disarms.
//!
//! The speed loop: a pitch-attitude offset from the SCAS's scheduled attitude, PI on the
//! forward-speed error, clamped to `pitch_offset_max_deg` and slewed at no more than 20°/s. While
//! the flare's speed target is still falling, the offset has a feed-forward of
//! atan(deceleration / g), the tilt of a thrust equal to the weight that gives that
//! deceleration (2 m/s² → 11.5°), so that the flare's attitude is reached in the first second
//! instead of waiting for a speed error to build. The SCAS is given the measured forward speed
//! and climb rate as its references, so that its own speed and climb channels, whose actuators
//! (Pa, θ0) are flown here instead, see no error and their integrators rest.
//!
//! The flare's constants, measured on the nonlinear plant (`engine_failure_60`, still air and
//! turbulence seeds 0–3, touch-down figures): it starts about 2.5 s above the ground, the time
//! a flare from the 35 m/s, 10 m/s-sink glide needs to pitch up (under 1 s at 20°/s) and to
//! slow the sink; by a height of 22 m alone the gusty seeds 1 and 3 flared late and touched
//! down at 4.4–4.6 m/s vertical, with the time trigger at 1.7–2.3 m/s. Without the
//! feed-forward the same seeds touched down at 6.3–6.6 m/s, and at the former 10°/s seed 3
//! pitched to 26°. The deceleration trades the touch-down speed over the ground against the
//! sink: 1.5 m/s² gave 18–24 m/s at 1.5–2.1 m/s vertical, 2.0 gave 16–22 m/s at
//! 1.7–2.3 m/s, 2.5 gave 15–19 m/s at up to 2.8 m/s.
//!
//! Why the flare's deceleration follows the sink (turbulence seeds 0–15): at a fixed 2 m/s²,
//! the seeds that reached the flare height sinking at only 8.5–10.4 m/s (a gust, the rotor
//! speed up) stopped the sink at 9–13 m (seed 8: 0.3 m/s at 13 m, 29 m/s), then, their speed
//! spent and the collective lowered by the rotor-speed loop as the rotor slowed (317 to
//! 300 rpm), sank again to 3.4–6.5 m/s at the cushion height and touched down at 2.7–3.9 m/s
//! (seeds 8, 10, 11, 12, 15). Scaled by the sink still to be stopped, with a full flare at a
//! sink deceleration of 3 m/s² (that of seed 0's flare, 11.3 to 2.9 m/s over 20 m), they
//! touch down at 1.7–2.4 m/s, the rotor never below 0.88; 2.5 m/s² there gave up to 2.9 m/s
//! and 3.5–4 m/s² the same as 3; letting the deceleration rise to 1.5 times the nominal when
//! the sink is late gave 2.8 m/s and a rotor at 0.82 on seed 4. A stronger cushion instead
//! (twice its gain) left seed 8 at 3.4 m/s and took the hover's rotor speed to 0.67–0.70.
//!
//! The present 2.1 m/s² and 20° (chosen on seeds 0–15 of `engine_failure_60`, checked on
//! seeds 16–63): most of the speed goes in the cushion, nose up at the offset's
//! limit, so a limit of 20° instead of 18° takes about 1.3 m/s more off every touch-down. With
//! 2.0 m/s² and 18°, 58 of the 64 seeds met the criteria (touch-downs 14.5–24.5 m/s over the
//! ground, up to 2.37 m/s vertical); with 2.1 m/s² and 20°, 63 (13.0–23.5 m/s, up to
//! 2.49 m/s, |pitch| at most 23.9°, the rotor never below 0.87). At 2.3 m/s² the sink took
//! over (2.6 m/s). A flare that starts 3 s above the ground instead of 2.5 s eases off higher
//! and keeps more speed (19–25 m/s). Holding the flare's attitude while the sink is still
//! above the cushion's ballooned: 48 of 64 failed, up to 3.9 m/s vertical.
//!
//! The glide into the wind and the cushion at 6.3 m (chosen on seeds 0–47 with the gusts as
//! drawn once a control period, checked on seeds 48–111): turning into `engine_failure_60`'s
//! wind from 30° takes the worst touch-down over the ground of seeds 0–47 from 23.39 to
//! 23.20 m/s, the least from 14.7 to 13.1 m/s. A cushion that starts 0.3 m higher spends the
//! forward speed over a longer cushion: 47 of seeds 0–47 and 58 of seeds 48–111 meet the
//! criteria (at 6 m: 47 and 56; at 6.5 m the sink takes over, 2.6 m/s; 7 m: 36 of 48). The
//! worst seed, 106, touches down at 5.4 m/s vertical either way.
//!
//! Why the 8 m/s is out of reach, an energy estimate: below about 25 m/s the
//! deceleration of a pitch attitude within 25° (about 3.5 m/s² at 22°, measured) no longer
//! pays the power the rotor needs (the level-flight rotor power of `trim`, 517 kW at 25 m/s to
//! 910 kW in the hover, against m·a·V), and the deficit must come from the rotor's energy above
//! 85 % of 318 rpm (0.62 MJ with its polar inertia of 4000 kg m²) and a sink of at most
//! 2.5 m/s: that budget is spent at about 13 m/s (14 m/s with the propellers' 60 kW at zero
//! thrust), not 8 m/s.
//!
//! The rotor-speed loop: θ0 = θ0_i + kp·(Ω − Ω_ref), θ̇0_i = ki·(Ω − Ω_ref), started at the
//! collective's position at entry; Ω_ref is the governor's schedule at the airspeed. Its gains
//! are tuning values: kp = 0.03 rad per rad/s gives a closed-loop pole of about
//! kp·(∂Q/∂θ0)/J ≈ 0.03 × 140 kN m/rad / 4000 kg m² ≈ 1 1/s for the default aircraft in the
//! glide.

use crate::guidance::into_wind_offset_rad;
use crate::reference::Reference;
use crate::state::VehicleState;
use nalgebra::{Vector2, Vector3};
use sim::aircraft::Aircraft;
use sim::angle::wrap_pi;
use sim::controls::Controls;
use sim::propeller::zero_thrust_pa_rad;

/// The phase of an autorotation (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Glide,
    Flare,
    Cushion,
    /// On the gear.
    Ground,
}

/// Tuning of the autorotation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutorotationLimits {
    /// Forward speed of the glide (m/s).
    pub glide_speed_m_s: f64,
    /// Height above the ground at which the flare starts (m).
    pub flare_height_m: f64,
    /// The flare starts earlier when the ground is nearer than this at the present sink rate
    /// (s).
    pub flare_time_s: f64,
    /// Deceleration the flare's speed target falls at (m/s², along the heading over the
    /// ground) while the sink still needs `flare_sink_decel_m_s2` or more to reach the cushion
    /// at its sink; in proportion below that.
    pub flare_decel_m_s2: f64,
    /// Deceleration of the sink (m/s², vertical) at which the flare decelerates fully.
    pub flare_sink_decel_m_s2: f64,
    /// Height above the ground below which the collective cushions the touch-down (m).
    pub cushion_height_m: f64,
    /// The cushion starts earlier when the ground is nearer than this at the present sink
    /// rate (s).
    pub cushion_time_s: f64,
    /// Forward speed the flare brings the aircraft to at the cushion height (m/s).
    pub touchdown_speed_m_s: f64,
    /// Sink rate the cushion holds (m/s, positive down).
    pub cushion_sink_m_s: f64,
    /// Largest pitch-attitude offset of the speed loop in the flare, either way (deg).
    pub pitch_offset_max_deg: f64,
    /// Largest pitch-attitude offset in the glide (deg): a gentle entry that does not zoom
    /// (a hard pull-up from cruise stalls the rotor speed at the top).
    pub glide_pitch_offset_max_deg: f64,
}

impl Default for AutorotationLimits {
    fn default() -> Self {
        Self {
            glide_speed_m_s: 35.0,
            flare_height_m: 25.0,
            flare_time_s: 2.5,
            flare_decel_m_s2: 2.1,
            flare_sink_decel_m_s2: 3.0,
            cushion_height_m: 6.3,
            cushion_time_s: 1.0,
            touchdown_speed_m_s: 5.0,
            cushion_sink_m_s: 1.5,
            pitch_offset_max_deg: 20.0,
            glide_pitch_offset_max_deg: 8.0,
        }
    }
}

impl AutorotationLimits {
    /// The deceleration the flare's speed target falls at (m/s²) at `height_m` above the
    /// ground and a sink of `sink_m_s` (positive down): `flare_decel_m_s2` times the
    /// deceleration of the sink that brings it to `cushion_sink_m_s` at `cushion_height_m`
    /// over `flare_sink_decel_m_s2`, the ratio within 0…1 (none once the sink is down to the
    /// cushion's, or the aircraft climbs).
    pub fn flare_decel_at(&self, height_m: f64, sink_m_s: f64) -> f64 {
        let to_go_m = (height_m - self.cushion_height_m).max(FLARE_TO_GO_MIN_M);
        let needed_m_s2 =
            (sink_m_s * sink_m_s.abs() - self.cushion_sink_m_s.powi(2)) / (2.0 * to_go_m);
        self.flare_decel_m_s2 * (needed_m_s2 / self.flare_sink_decel_m_s2).clamp(0.0, 1.0)
    }
}

/// The least height above the cushion's that the flare's sink deceleration is worked out
/// over (m): near and below the cushion height the flare decelerates fully.
const FLARE_TO_GO_MIN_M: f64 = 0.5;
/// Speed loop: pitch offset per m/s of forward-speed excess (rad per m/s), proportional.
const SPEED_KP_RAD_PER_M_S: f64 = 0.04;
/// Speed loop: integral (rad per m).
const SPEED_KI_RAD_PER_M: f64 = 0.004;
/// Rotor-speed loop: collective per rad/s of rotor overspeed (rad per rad/s).
const ROTOR_KP: f64 = 0.03;
/// Rotor-speed loop: integral (rad per rad).
const ROTOR_KI: f64 = 0.01;
/// Cushion: collective per m/s of sink in excess of the target (rad per m/s).
const CUSHION_KP: f64 = 0.03;
/// Fastest change of the pitch-attitude offset (rad/s): 20°/s, so that the flare's attitude
/// (about 17° above the glide's) is reached in under 1 s of its 2.5 s.
const PITCH_OFFSET_RATE_RAD_S: f64 = 0.349;
/// Bank of the glide's turn toward its point (deg).
const GLIDE_BANK_DEG: f64 = 15.0;
/// The glide turns toward its point only when it lies within this of the heading (deg);
/// farther round, it glides straight ahead (a turn back costs height it may not have).
const TURN_WITHIN_DEG: f64 = 90.0;
/// Heading gain toward the glide's point (1/s).
const HEADING_GAIN_1_S: f64 = 0.3;
/// Below this distance the glide stops turning toward its point and flies straight (m).
const STRAIGHT_WITHIN_M: f64 = 200.0;

/// The guidance side: phase, heading and the SCAS reference.
#[derive(Debug, Clone)]
pub struct Glide {
    limits: AutorotationLimits,
    phase: Phase,
    heading_rad: f64,
    speed_integral_rad: f64,
    /// The pitch-attitude offset asked of the SCAS (rad), rate-limited.
    pitch_offset_rad: f64,
    /// The flare's forward-speed target over the ground (m/s); `None` until the flare.
    flare_speed_m_s: Option<f64>,
}

impl Glide {
    /// An autorotation entered now, holding the present heading.
    pub fn new(limits: AutorotationLimits, state: &VehicleState) -> Self {
        Self {
            limits,
            phase: Phase::Glide,
            heading_rad: state.euler_rad().2,
            speed_integral_rad: 0.0,
            pitch_offset_rad: 0.0,
            flare_speed_m_s: None,
        }
    }

    /// One guidance period: the phase and the SCAS reference, gliding toward `toward`
    /// (NED, m) when given, else straight ahead or into the wind estimate `wind_ned_m_s`
    /// (NED, m/s) when it blows from ahead of the beam.
    pub fn update(
        &mut self,
        dt_s: f64,
        state: &VehicleState,
        toward: Option<Vector3<f64>>,
        wind_ned_m_s: Option<Vector2<f64>>,
    ) -> (Phase, Reference) {
        let l = self.limits;
        let h = state.height_agl_m;
        // Sink rate (m/s, positive down).
        let sink = state.vel_ned_m_s.z;
        self.phase = if state.on_ground {
            Phase::Ground
        } else if self.phase == Phase::Cushion
            || h < l.cushion_height_m
            || (self.phase == Phase::Flare && h < sink * l.cushion_time_s)
        {
            Phase::Cushion
        } else if h < l.flare_height_m || h < sink * l.flare_time_s || self.phase == Phase::Flare {
            Phase::Flare
        } else {
            Phase::Glide
        };
        let hv = state.heading_frame_velocity_m_s();
        let decel = l.flare_decel_at(h, sink);
        let speed_target = match self.phase {
            Phase::Glide => l.glide_speed_m_s,
            Phase::Flare => {
                let target = match self.flare_speed_m_s {
                    Some(v) => v - decel * dt_s,
                    None => hv.x,
                }
                .max(l.touchdown_speed_m_s);
                self.flare_speed_m_s = Some(target);
                target
            }
            Phase::Cushion | Phase::Ground => l.touchdown_speed_m_s.min(hv.x.max(0.0)),
        };
        // Faster than the target: nose up.
        let excess = hv.x - speed_target;
        let max = match self.phase {
            Phase::Glide => l.glide_pitch_offset_max_deg,
            _ => l.pitch_offset_max_deg,
        }
        .to_radians();
        // While the flare's target falls: the attitude of its deceleration, fed forward.
        let feed_forward = if self.phase == Phase::Flare && speed_target > l.touchdown_speed_m_s {
            (decel / sim::rigid_body::STANDARD_GRAVITY_M_S2).atan()
        } else {
            0.0
        };
        let p = feed_forward + SPEED_KP_RAD_PER_M_S * excess;
        if (p + self.speed_integral_rad).abs() < max || excess * self.speed_integral_rad < 0.0 {
            self.speed_integral_rad += SPEED_KI_RAD_PER_M * excess * dt_s;
        }
        let target = (p + self.speed_integral_rad).clamp(-max, max);
        let step = PITCH_OFFSET_RATE_RAD_S * dt_s;
        self.pitch_offset_rad += (target - self.pitch_offset_rad).clamp(-step, step);
        let pitch_offset = self.pitch_offset_rad;

        // Heading, while the aircraft glides: toward the point while it is far and ahead of
        // the beam; else into the wind when it blows from ahead of the beam.
        let mut turn_rate = 0.0;
        if self.phase == Phase::Glide {
            let to_point = toward.and_then(|t| {
                let d: Vector2<f64> = t.xy() - state.pos_ned_m.xy();
                let err = wrap_pi(d.y.atan2(d.x) - self.heading_rad);
                (d.norm() > STRAIGHT_WITHIN_M && err.abs() < TURN_WITHIN_DEG.to_radians())
                    .then_some(err)
            });
            let err = to_point.or_else(|| into_wind_offset_rad(wind_ned_m_s, self.heading_rad));
            if let Some(err) = err {
                let speed = hv.x.max(1.0);
                let max_rate = sim::rigid_body::STANDARD_GRAVITY_M_S2
                    * GLIDE_BANK_DEG.to_radians().tan()
                    / speed;
                turn_rate = (HEADING_GAIN_1_S * err).clamp(-max_rate, max_rate);
            }
        }
        self.heading_rad = wrap_pi(self.heading_rad + turn_rate * dt_s);
        let reference = Reference {
            forward_speed_m_s: hv.x,
            forward_accel_m_s2: 0.0,
            lateral_speed_m_s: 0.0,
            climb_rate_m_s: hv.z,
            heading_rad: self.heading_rad,
            turn_rate_rad_s: turn_rate,
            pitch_offset_rad: pitch_offset,
        };
        (self.phase, reference)
    }
}

/// The control side: θ0 and Pa flown instead of the SCAS's commands. Its state is that of
/// one autorotation (the default: none begun).
#[derive(Debug, Clone, Default)]
pub struct CollectiveLaw {
    /// The rotor-speed loop's integral part (rad); `None` until the first update.
    theta0_integral_rad: Option<f64>,
    /// The collective when the cushion began (rad).
    cushion_start_rad: Option<f64>,
}

impl CollectiveLaw {
    /// The SCAS's `command` with θ0 and Pa replaced for this phase, for `aircraft` (its
    /// governor schedule, collective and Pa ranges, propellers) and the autorotation's
    /// `limits`. The rotor speed held is the governor's schedule at the true airspeed (the
    /// governor's own argument, [`sim::schedule`]).
    pub fn shape(
        &mut self,
        aircraft: &Aircraft,
        limits: &AutorotationLimits,
        dt_s: f64,
        phase: Phase,
        state: &VehicleState,
        command: Controls,
    ) -> Controls {
        let range = &aircraft.actuators.channels[Controls::THETA0];
        let reference = aircraft.drivetrain.reference_rad_s(state.airspeed_m_s());
        let error = state.rotor_speed_rad_s() - reference;
        let integral = self
            .theta0_integral_rad
            .get_or_insert(state.controls.theta0_rad - ROTOR_KP * error);
        let theta0 = match phase {
            Phase::Glide | Phase::Flare => {
                let t = *integral + ROTOR_KP * error;
                // Conditional integration: not further past a collective limit.
                let past =
                    (t <= range.min_rad && error < 0.0) || (t >= range.max_rad && error > 0.0);
                if !past {
                    *integral += ROTOR_KI * error * dt_s;
                }
                t
            }
            Phase::Cushion => {
                let start = *self
                    .cushion_start_rad
                    .get_or_insert(state.controls.theta0_rad);
                // Sink (positive down) above the target raises the collective.
                start + CUSHION_KP * (state.vel_ned_m_s.z - limits.cushion_sink_m_s)
            }
            Phase::Ground => aircraft.flat_pitch().theta0_rad,
        }
        .clamp(range.min_rad, range.max_rad);
        let airspeed = state.airspeed_m_s();
        let pa = zero_thrust_pa_rad(&aircraft.propellers, airspeed, state.rotor_speed_rad_s());
        let pa_range = &aircraft.actuators.channels[4];
        Controls {
            theta0_rad: theta0,
            pa_rad: pa.clamp(pa_range.min_rad, pa_range.max_rad),
            ..command
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::plant::Schedule;
    use sim::rigid_body::ned_from_body_euler;

    /// Level flight north at `speed` (air = ground), `height` m up, rotor at `omega`.
    fn state(speed: f64, height: f64, omega: f64) -> VehicleState {
        VehicleState {
            time_s: 0.0,
            pos_ned_m: Vector3::new(0.0, 0.0, -height),
            vel_ned_m_s: Vector3::new(speed, 0.0, 8.0),
            air_vel_body_m_s: Vector3::new(speed, 0.0, 0.0),
            ned_from_body: ned_from_body_euler(0.0, 0.0, 0.0),
            omega_body_rad_s: Vector3::zeros(),
            schedule: Schedule {
                airspeed_m_s: speed,
                rotor_speed_rad_s: omega,
            },
            power_fraction: 0.0,
            height_agl_m: height,
            on_ground: false,
            controls: Controls {
                theta0_rad: 0.2,
                ..Controls::default()
            },
        }
    }

    #[test]
    fn phases_by_height_and_the_speed_loop_pitches_up_when_fast() {
        let l = AutorotationLimits::default();
        let mut g = Glide::new(l, &state(36.0, 300.0, 30.0));
        let (phase, r) = g.update(0.01, &state(36.0, 300.0, 30.0), None, None);
        assert_eq!(phase, Phase::Glide);
        // 1 m/s too fast: nose up, at first by the rate limit's step.
        assert!((r.pitch_offset_rad - PITCH_OFFSET_RATE_RAD_S * 0.01).abs() < 1e-12);
        // The SCAS sees no speed or climb error.
        assert_eq!(r.forward_speed_m_s, 36.0);
        assert_eq!(r.climb_rate_m_s, -8.0);
        // After 1 s: kp·1 m/s plus ki·1 m/s·1 s.
        let mut r = r;
        for _ in 0..99 {
            r = g.update(0.01, &state(36.0, 300.0, 30.0), None, None).1;
        }
        let expected = SPEED_KP_RAD_PER_M_S + SPEED_KI_RAD_PER_M;
        assert!(
            (r.pitch_offset_rad - expected).abs() < 1e-3,
            "{}",
            r.pitch_offset_rad
        );
        for _ in 0..100 {
            r = g.update(0.01, &state(20.0, 300.0, 30.0), None, None).1;
        }
        assert!(
            r.pitch_offset_rad < 0.0,
            "slow: nose down {}",
            r.pitch_offset_rad
        );
        // In the glide the offset stays within its gentler cap.
        assert!(r.pitch_offset_rad >= -l.glide_pitch_offset_max_deg.to_radians() - 1e-12);
        assert_eq!(
            g.update(0.01, &state(35.0, 20.0, 30.0), None, None).0,
            Phase::Flare
        );
        // Once flaring, a balloon above the flare height does not restart the glide.
        assert_eq!(
            g.update(0.01, &state(35.0, 30.0, 30.0), None, None).0,
            Phase::Flare
        );
        assert_eq!(
            g.update(0.01, &state(10.0, 3.0, 30.0), None, None).0,
            Phase::Cushion
        );
        let mut s = state(5.0, 0.0, 30.0);
        s.on_ground = true;
        assert_eq!(g.update(0.01, &s, None, None).0, Phase::Ground);
    }

    #[test]
    fn the_flare_starts_by_height_or_by_time_to_the_ground() {
        let l = AutorotationLimits::default();
        let at = |height: f64, sink: f64| {
            let mut s = state(35.0, height, 30.0);
            s.vel_ned_m_s.z = sink;
            let mut g = Glide::new(l, &s);
            g.update(0.01, &s, None, None).0
        };
        // 30 m up at 10 m/s: 3 s to the ground, beyond the flare's 2.5 s.
        assert_eq!(at(30.0, 10.0), Phase::Glide);
        // 30 m up at 13 m/s: 2.31 s to the ground.
        assert_eq!(at(30.0, 13.0), Phase::Flare);
        // 24 m up, below the flare height, at any sink.
        assert_eq!(at(24.0, 2.0), Phase::Flare);
    }

    #[test]
    fn the_flare_decelerates_at_its_rate_with_its_attitude_fed_forward() {
        let l = AutorotationLimits::default();
        // Into the flare at 35 m/s, 20 m up, sinking at 11 m/s (a full flare), and staying
        // at 35 m/s.
        let mut s = state(35.0, 20.0, 30.0);
        s.vel_ned_m_s.z = 11.0;
        let mut g = Glide::new(l, &s);
        let mut r = g.update(0.01, &s, None, None).1;
        for _ in 0..99 {
            r = g.update(0.01, &s, None, None).1;
        }
        // After 1 s (100 periods, the first at the entry speed) the target is
        // 35 − 2.1 m/s² × 0.99 s = 32.921 m/s, 2.079 m/s below the speed; the integral holds
        // ki × Σ 0.021·k m/s × 0.01 s (k = 0…99) = 0.004 × 1.0395 m. The offset (slewed at
        // 20°/s, it caught up in 0.85 s) is atan(2.1 / 9.80665) = 0.21095 rad, plus
        // 0.04 × 2.079 = 0.08316 rad, plus 0.00416 rad: 0.29827 rad (17.1°, within 20°).
        assert!(
            (r.pitch_offset_rad - 0.29827).abs() < 1e-4,
            "{}",
            r.pitch_offset_rad
        );
        // A flare entered in the hover asks for the touch-down speed, without feed-forward:
        // 5 m/s short of it, the nose goes down.
        let s = state(0.0, 9.0, 30.0);
        let mut g = Glide::new(l, &s);
        let r = g.update(0.01, &s, None, None).1;
        assert!(
            (r.pitch_offset_rad + PITCH_OFFSET_RATE_RAD_S * 0.01).abs() < 1e-12,
            "{}",
            r.pitch_offset_rad
        );
    }

    #[test]
    fn the_flare_decelerates_by_the_sink_still_to_be_stopped() {
        let l = AutorotationLimits::default();
        // 25 m up at 11.4 m/s: (11.4² − 1.5²) / (2 × 19 m) = 3.36 m/s², beyond the full
        // flare's 3 m/s²: the nominal deceleration.
        assert_eq!(l.flare_decel_at(25.0, 11.4), l.flare_decel_m_s2);
        // 13 m up at 4.5 m/s: (4.5² − 1.5²) / (2 × 6.7 m) = 1.343 m/s² (the cushion at 6.3 m),
        // 0.448 of the full flare's.
        let d = l.flare_decel_at(13.0, 4.5);
        let needed = (4.5f64.powi(2) - 1.5f64.powi(2)) / (2.0 * (13.0 - 6.3));
        assert!((d - l.flare_decel_m_s2 * needed / 3.0).abs() < 1e-12, "{d}");
        // Ballooning (sinking slower than the cushion's sink, or climbing): none.
        assert_eq!(l.flare_decel_at(13.0, 1.0), 0.0);
        assert_eq!(l.flare_decel_at(13.0, -1.0), 0.0);
        // At and below the cushion height any sink above the cushion's decelerates fully.
        assert_eq!(l.flare_decel_at(5.0, 3.0), l.flare_decel_m_s2);
        // In the glide: a flare entered while ballooning holds its speed target.
        let mut s = state(30.0, 13.0, 30.0);
        s.vel_ned_m_s.z = 0.5;
        let mut g = Glide::new(l, &s);
        let mut r = g.update(0.01, &s, None, None).1;
        for _ in 0..50 {
            r = g.update(0.01, &s, None, None).1;
        }
        assert!(r.pitch_offset_rad.abs() < 1e-12, "{}", r.pitch_offset_rad);
    }

    #[test]
    fn glide_turns_toward_a_point_ahead_within_the_bank_limit_and_not_back() {
        let l = AutorotationLimits::default();
        let s = state(35.0, 300.0, 30.0);
        let mut g = Glide::new(l, &s);
        // Home 2 km to the north-east: turn right (positive yaw rate), within the bank.
        let (_, r) = g.update(0.01, &s, Some(Vector3::new(2000.0, 2000.0, 0.0)), None);
        let max = sim::rigid_body::STANDARD_GRAVITY_M_S2 * GLIDE_BANK_DEG.to_radians().tan() / 35.0;
        assert!(r.turn_rate_rad_s > 0.0 && r.turn_rate_rad_s <= max + 1e-12);
        // Home behind: straight ahead.
        let mut g = Glide::new(l, &s);
        let (_, r) = g.update(0.01, &s, Some(Vector3::new(-2000.0, 100.0, 0.0)), None);
        assert_eq!(r.turn_rate_rad_s, 0.0);
    }

    /// The wind (NED, m/s) of `speed` blowing from `from_deg`.
    fn wind_from(from_deg: f64, speed: f64) -> Option<Vector2<f64>> {
        let from = from_deg.to_radians();
        Some(-Vector2::new(from.cos(), from.sin()) * speed)
    }

    #[test]
    fn a_glide_with_no_point_ahead_turns_into_a_wind_from_ahead_of_the_beam() {
        let l = AutorotationLimits::default();
        let s = state(35.0, 300.0, 30.0);
        let max = sim::rigid_body::STANDARD_GRAVITY_M_S2 * GLIDE_BANK_DEG.to_radians().tan() / 35.0;
        let turn = |toward, wind| {
            let mut g = Glide::new(l, &s);
            g.update(0.01, &s, toward, wind).1.turn_rate_rad_s
        };
        // Heading north, 5 m/s from 10° (right) and from −10° (left): toward it at the heading
        // gain's rate; from 60°, at the bank's.
        let right = turn(None, wind_from(10.0, 5.0));
        assert!(
            (right - HEADING_GAIN_1_S * 10f64.to_radians()).abs() < 1e-9,
            "{right}"
        );
        assert!((turn(None, wind_from(-10.0, 5.0)) + right).abs() < 1e-9);
        assert!((turn(None, wind_from(60.0, 5.0)) - max).abs() < 1e-12);
        // From behind the beam, or too light to matter: straight ahead.
        assert_eq!(turn(None, wind_from(150.0, 5.0)), 0.0);
        assert_eq!(turn(None, wind_from(30.0, 0.5)), 0.0);
        // A point ahead is still flown to, whatever the wind; one behind leaves the wind.
        let home = Some(Vector3::new(2000.0, -2000.0, 0.0));
        assert!(turn(home, wind_from(10.0, 5.0)) < 0.0);
        let behind = Some(Vector3::new(-2000.0, 100.0, 0.0));
        assert_eq!(turn(behind, wind_from(10.0, 5.0)), right);
        // Not in the flare.
        let low = state(35.0, 10.0, 30.0);
        let mut g = Glide::new(l, &low);
        let (phase, r) = g.update(0.01, &low, None, wind_from(30.0, 5.0));
        assert_eq!((phase, r.turn_rate_rad_s), (Phase::Flare, 0.0));
    }

    #[test]
    fn the_collective_holds_rotor_speed_and_the_propellers_go_to_zero_thrust() {
        let ac = Aircraft::default_aircraft();
        let l = AutorotationLimits::default();
        let reference = ac.drivetrain.reference_rad_s(35.0);
        let mut law = CollectiveLaw::default();
        let mut shape = |phase, state: VehicleState| {
            law.shape(&ac, &l, 0.01, phase, &state, Controls::default())
        };
        // Bumpless: the first command is the collective's position.
        let first = shape(Phase::Glide, state(35.0, 300.0, reference));
        assert_eq!(first.theta0_rad, 0.2);
        // Overspeed by 2 rad/s: more collective (load the rotor), kp·2.
        let fast = shape(Phase::Glide, state(35.0, 300.0, reference + 2.0));
        assert!((fast.theta0_rad - 0.2 - ROTOR_KP * 2.0).abs() < 1e-12);
        let pa = zero_thrust_pa_rad(&ac.propellers, 35.0, reference + 2.0);
        assert_eq!(fast.pa_rad, pa);
        assert!(
            pa > 0.0,
            "forward flight: the zero-thrust pitch is positive, {pa}"
        );
        // On the gear: flat pitch.
        let ground = shape(Phase::Ground, state(0.0, 0.0, reference));
        assert_eq!(ground.theta0_rad, ac.flat_pitch().theta0_rad);
    }
}
