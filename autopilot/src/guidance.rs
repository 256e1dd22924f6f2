//! Guidance: turns the current [`Goal`] and the measured state into the SCAS's [`Reference`]
//! (or, on the ground, into "no flight control"), with a smooth reference generator.
//!
//! # Horizontal
//! Every goal yields a *target* horizontal ground velocity (NED): toward a go-to or hold point
//! along a braking curve, the square-root profile of constant deceleration a_brake,
//! v = √(v_exit² + 2·a_brake·d), or for a stop v = √(2·a_brake·(d − d_lin/2)) joined at
//! d_lin = a_brake/k_p² to a linear end v = k_p·d (speed and slope agree there, so the
//! deceleration does not jump; the form of ArduPilot's square-root controller), capped at the
//! cruise speed; or the commanded velocity. The *reference* velocity follows the target
//! through a jerk-limited, acceleration-limited second-order filter: the planned acceleration
//! moves toward (v_target − v_ref)/τ + v̇_target, clipped to `accel_m_s2`, at no more than
//! `jerk_m_s3`, where v̇_target is the target field's rate of change along the reference
//! velocity (the curve's own deceleration; without it the reference lags the curve by τ·a and
//! overruns a stop). So a new cruise speed or a new waypoint never steps the speed reference
//! (the kick of the mean propeller pitch Pa in the paper's Fig. 6), and the planned
//! acceleration is handed to the SCAS as a feed-forward. The braking curve uses
//! `brake_fraction` of the acceleration limit so that the jerk-limited onset can catch up.
//!
//! # Heading
//! Above `align_speed_m_s` the heading follows the direction of the reference velocity (no
//! sideslip: a coordinated turn, with the turn rate ψ̇ = (v × a)/|v|² as feed-forward, capped
//! at g·tan(φ_max)/V). Slower, the heading is the goal's (or held) and the helicopter moves in
//! any direction, the NED velocity resolved into the heading frame. Between the two, a
//! smooth blend. The heading reference is rate-limited (`yaw_rate_max_rad_s` in hover). A
//! target behind the nose caps the target speed at `align_speed_m_s` until the nose has
//! turned within 25° of it, so the aircraft never backs away at speed.
//!
//! # Vertical
//! A climb-rate target from the height error (k_h·Δh, clipped to the climb and descent limits,
//! with the same square-root shaping), rate-limited by `vertical_accel_m_s2`. Landing descends
//! at the descent limit, slowing linearly to `touchdown_speed_m_s` over the last
//! `flare_height_m`; touch-down is declared after `touchdown_time_s` on the gear. After a
//! failure that leaves an axis controllable only at speed, a minimum ground speed
//! ([`Guidance::set_minimum_speed`]) or airspeed ([`Guidance::set_minimum_airspeed`]) turns a
//! landing into a run-on landing: the faster of the two along the track (the airspeed through
//! the wind along it, estimated from the ground and air velocities and low-passed over
//! [`WIND_TIME_CONSTANT_S`]), the track turned into the wind when it blows from ahead of the
//! beam, the same descent, a touch-down running.
//!
//! All the numbers are tuning values of the guidance, not aircraft data: their defaults
//! ([`GuidanceLimits::default`]) are ordinary helicopter-autopilot choices (1.5 m/s²,
//! ≈ 0.15 g, is a comfortable transport-category acceleration; 25° bank; 3 m/s climb,
//! 2 m/s descent), checked in flight by the scenario runner.

use crate::autorotation::{AutorotationLimits, Glide, Phase};
use crate::goal::{Goal, GuidanceStatus};
use crate::reference::Reference;
use crate::state::VehicleState;
use nalgebra::{Vector2, Vector3};
use sim::angle::wrap_pi;
use sim::rigid_body::STANDARD_GRAVITY_M_S2;

/// The guidance's tuning values and limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceLimits {
    /// Highest speed any goal may ask for (m/s); the design speed.
    pub speed_max_m_s: f64,
    /// Horizontal acceleration limit of the reference (m/s²).
    pub accel_m_s2: f64,
    /// Jerk limit of the reference (m/s³).
    pub jerk_m_s3: f64,
    /// Fraction of `accel_m_s2` the braking curve plans with (1).
    pub brake_fraction: f64,
    /// Time constant of the reference velocity's approach to its target (s).
    pub velocity_time_constant_s: f64,
    /// Position gain of the final approach, target speed per metre of distance (1/s).
    pub position_gain_1_s: f64,
    /// Climb-rate limit (m/s).
    pub climb_rate_m_s: f64,
    /// Descent-rate limit (m/s).
    pub descent_rate_m_s: f64,
    /// Vertical acceleration limit of the climb-rate reference (m/s²).
    pub vertical_accel_m_s2: f64,
    /// Height gain, climb rate per metre of height error (1/s).
    pub height_gain_1_s: f64,
    /// Descent rate at touch-down (m/s).
    pub touchdown_speed_m_s: f64,
    /// Height above the ground over which the landing descent slows down (m).
    pub flare_height_m: f64,
    /// Time on the gear after which the aircraft counts as landed (s).
    pub touchdown_time_s: f64,
    /// Speed above which the heading follows the track (m/s).
    pub align_speed_m_s: f64,
    /// Bank-angle limit of coordinated turns (deg).
    pub bank_max_deg: f64,
    /// Heading rate limit at low speed (rad/s).
    pub yaw_rate_max_rad_s: f64,
    /// Heading acceleration limit of the reference (rad/s²).
    pub yaw_accel_rad_s2: f64,
    /// Distance within which a hold or stopping go-to counts as reached (m).
    pub acceptance_radius_m: f64,
}

impl Default for GuidanceLimits {
    fn default() -> Self {
        Self {
            speed_max_m_s: 68.0,
            accel_m_s2: 1.5,
            jerk_m_s3: 0.75,
            brake_fraction: 0.7,
            velocity_time_constant_s: 2.0,
            position_gain_1_s: 0.3,
            climb_rate_m_s: 3.0,
            descent_rate_m_s: 2.0,
            vertical_accel_m_s2: 1.0,
            height_gain_1_s: 0.5,
            touchdown_speed_m_s: 0.5,
            flare_height_m: 8.0,
            touchdown_time_s: 1.0,
            align_speed_m_s: 12.0,
            bank_max_deg: 25.0,
            yaw_rate_max_rad_s: 15f64.to_radians(),
            yaw_accel_rad_s2: 10f64.to_radians(),
            acceptance_radius_m: 2.0,
        }
    }
}

/// Look-ahead time of the finite difference that takes the target field's rate of change along
/// the reference velocity (s): a few millimetres at approach speeds, where the field (the
/// braking curve, its linear end) is smooth.
const FEED_FORWARD_STEP_S: f64 = 0.01;

/// Time constant of the low-pass wind estimate that turns a minimum airspeed into a ground
/// speed along the track (s): long against the light-turbulence gusts' few seconds, short
/// against a descent's change of the mean wind.
pub const WIND_TIME_CONSTANT_S: f64 = 20.0;

/// A run-on landing, or an autorotation's glide, turns into the wind estimate when it blows
/// at least this hard (m/s) from within [`INTO_WIND_WITHIN_DEG`] of the track: less ground
/// speed at the touch-down, no crosswind to hold with sideslip.
const INTO_WIND_MIN_M_S: f64 = 1.0;
/// How far off the track the wind may come from for a landing to turn into it (deg); farther
/// round, the turn would take the height and the room the landing has.
const INTO_WIND_WITHIN_DEG: f64 = 90.0;
/// How far ahead of the track flown a run-on landing's target may point toward the wind
/// (deg): within the 25° at which a target off the nose waits at low speed, so the turn is
/// flown at the run-on speed.
const INTO_WIND_STEP_DEG: f64 = 15.0;

/// How far the upwind direction lies from `track_rad` (rad, positive to the right), when the
/// wind estimate `wind_ned_m_s` (NED, m/s) is one a landing turns into (see
/// [`INTO_WIND_MIN_M_S`] and [`INTO_WIND_WITHIN_DEG`]); None otherwise.
pub fn into_wind_offset_rad(wind_ned_m_s: Option<Vector2<f64>>, track_rad: f64) -> Option<f64> {
    wind_ned_m_s
        .filter(|w| w.norm() >= INTO_WIND_MIN_M_S)
        .map(|w| wrap_pi((-w.y).atan2(-w.x) - track_rad))
        .filter(|off| off.abs() <= INTO_WIND_WITHIN_DEG.to_radians())
}

/// Gain of the heading reference's final approach, heading rate per radian of heading error
/// (1/s).
const HEADING_GAIN_1_S: f64 = 1.0;

/// Parameter name of the bank limit of coordinated turns (deg), which a mission's turns are
/// also planned with.
pub const BANK_MAX_TUNABLE: &str = "GD_BANK_MAX";

/// The guidance values exposed as parameters (MAVLink param_id, ≤ 16 characters) with their
/// allowed ranges.
const KNOBS: [(&str, f64, f64); 7] = [
    ("GD_SPEED_MAX", 1.0, 68.0),
    ("GD_ACCEL", 0.2, 4.0),
    ("GD_JERK", 0.1, 4.0),
    ("GD_CLIMB_RATE", 0.5, 8.0),
    ("GD_DESCENT_RATE", 0.5, 5.0),
    (BANK_MAX_TUNABLE, 5.0, 35.0),
    ("GD_ACCEPT_RAD", 0.5, 50.0),
];

impl GuidanceLimits {
    fn knob(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "GD_SPEED_MAX" => &mut self.speed_max_m_s,
            "GD_ACCEL" => &mut self.accel_m_s2,
            "GD_JERK" => &mut self.jerk_m_s3,
            "GD_CLIMB_RATE" => &mut self.climb_rate_m_s,
            "GD_DESCENT_RATE" => &mut self.descent_rate_m_s,
            BANK_MAX_TUNABLE => &mut self.bank_max_deg,
            "GD_ACCEPT_RAD" => &mut self.acceptance_radius_m,
            _ => return None,
        })
    }

    /// The tunable values as (name, value, min, max).
    pub fn knobs(&self) -> Vec<(&'static str, f64, f64, f64)> {
        let mut copy = *self;
        KNOBS
            .iter()
            .map(|&(name, min, max)| (name, *copy.knob(name).expect("listed knob"), min, max))
            .collect()
    }

    /// Sets one tunable value; refuses an unknown name or a value outside its range (the old
    /// value is kept).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), String> {
        let &(_, min, max) = KNOBS
            .iter()
            .find(|k| k.0 == name)
            .ok_or_else(|| format!("unknown guidance parameter {name}"))?;
        if !(value >= min && value <= max) {
            return Err(format!("{name} = {value} is outside {min}…{max}"));
        }
        *self.knob(name).expect("listed knob") = value;
        Ok(())
    }
}

/// What guidance asks of the flight controls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Output {
    /// Fly: the SCAS tracks this reference.
    Fly(Reference),
    /// Autorotate: the SCAS tracks this reference, and the collective and the propellers are
    /// flown by [`crate::autorotation::CollectiveLaw`] for this phase.
    Autorotate(Reference, Phase),
    /// On the ground: no flight control, the rotor at flat pitch.
    Ground,
}

/// The guidance state: the goal, the smoothed references and the landing detector.
#[derive(Debug, Clone)]
pub struct Guidance {
    limits: GuidanceLimits,
    goal: Goal,
    /// Horizontal reference velocity, NED (m/s).
    vel_ref: Vector2<f64>,
    /// Horizontal planned acceleration, NED (m/s²).
    acc_ref: Vector2<f64>,
    /// Climb-rate reference, positive up (m/s).
    climb_ref: f64,
    /// Heading reference (rad).
    heading_ref: f64,
    /// Rate of the heading reference (rad/s).
    heading_rate: f64,
    /// Where a take-off or landing holds its horizontal position, NED (m).
    anchor: Vector3<f64>,
    /// NED down coordinate of the take-off's target height (m).
    takeoff_down_m: f64,
    /// Time on the gear during a landing (s).
    time_on_gear_s: f64,
    landed: bool,
    /// The goal asked for flight since the last ground phase.
    flying: bool,
    /// Tuning of autorotations.
    autorotation: AutorotationLimits,
    /// The autorotation under way (goal [`Goal::Autorotate`]).
    glide: Option<Glide>,
    /// The slowest ground speed the aircraft may fly after a failure (m/s; 0: none): a
    /// landing then runs on at it (see [`Guidance::set_minimum_speed`]).
    minimum_speed_m_s: f64,
    /// The slowest airspeed along the track the aircraft may fly after a failure (m/s; 0:
    /// none; see [`Guidance::set_minimum_airspeed`]).
    minimum_airspeed_m_s: f64,
    /// Low-pass estimate of the horizontal wind, NED (m/s): the ground velocity less the
    /// velocity through the air; `None` until the first flying update.
    wind_ned_m_s: Option<Vector2<f64>>,
}

impl Guidance {
    /// Guidance on the ground, idle.
    pub fn new(limits: GuidanceLimits) -> Self {
        Self {
            limits,
            goal: Goal::Idle,
            vel_ref: Vector2::zeros(),
            acc_ref: Vector2::zeros(),
            climb_ref: 0.0,
            heading_ref: 0.0,
            heading_rate: 0.0,
            anchor: Vector3::zeros(),
            takeoff_down_m: 0.0,
            time_on_gear_s: 0.0,
            landed: true,
            flying: false,
            autorotation: AutorotationLimits::default(),
            glide: None,
            minimum_speed_m_s: 0.0,
            minimum_airspeed_m_s: 0.0,
            wind_ned_m_s: None,
        }
    }

    /// The limits in use.
    pub fn limits(&self) -> &GuidanceLimits {
        &self.limits
    }

    /// The tuning of autorotations.
    pub fn autorotation_limits(&self) -> &AutorotationLimits {
        &self.autorotation
    }

    /// Mutable access to the limits (parameters).
    pub fn limits_mut(&mut self) -> &mut GuidanceLimits {
        &mut self.limits
    }

    /// Sets the slowest ground speed the aircraft may fly (m/s, at least 0; 0 lifts it), for
    /// a failure that leaves some axis controllable only at speed (a yaw control lost: the
    /// rudder alone needs airflow). A landing ([`Goal::Land`]) then runs on: it holds this
    /// speed along the track it was flying (its point is not used), turning into the wind
    /// estimate when that blows from within [`INTO_WIND_WITHIN_DEG`] of the track, descends
    /// on the landing profile and touches down running; on the gear the brakes stop it.
    pub fn set_minimum_speed(&mut self, speed_m_s: f64) {
        self.minimum_speed_m_s = speed_floor(speed_m_s);
    }

    /// The slowest ground speed the aircraft may fly (m/s; 0: no limit).
    pub fn minimum_speed_m_s(&self) -> f64 {
        self.minimum_speed_m_s
    }

    /// Sets the slowest airspeed along the track the aircraft may fly (m/s, at least 0; 0
    /// lifts it), for a failure whose remaining control needs airflow rather than ground
    /// speed (a yaw control left to balance the rotor's torque). A landing then runs on as
    /// with [`Guidance::set_minimum_speed`], at the faster of the two floors, this one
    /// through the estimated wind along the track: in a headwind it runs on slower over the
    /// ground.
    pub fn set_minimum_airspeed(&mut self, speed_m_s: f64) {
        self.minimum_airspeed_m_s = speed_floor(speed_m_s);
    }

    /// The slowest airspeed along the track the aircraft may fly (m/s; 0: no limit).
    pub fn minimum_airspeed_m_s(&self) -> f64 {
        self.minimum_airspeed_m_s
    }

    /// Whether a minimum ground speed or airspeed turns a landing into a run-on.
    pub fn runs_on(&self) -> bool {
        self.minimum_speed_m_s > 0.0 || self.minimum_airspeed_m_s > 0.0
    }

    /// The current goal.
    pub fn goal(&self) -> Goal {
        self.goal
    }

    /// Replaces the goal. The references continue from their current values (a goal change
    /// never steps them); a take-off or landing anchors its horizontal position here.
    pub fn set_goal(&mut self, goal: Goal, state: &VehicleState) {
        let was_flying = self.flying;
        match goal {
            Goal::Takeoff { height_m } => {
                self.anchor = state.pos_ned_m;
                self.takeoff_down_m = state.pos_ned_m.z + state.height_agl_m - height_m;
            }
            Goal::Land { at_ned_m } => {
                // Down at the given point, else where the braking curve stops the aircraft
                // from its present ground velocity (at rest: here); the height stays.
                let v = state.vel_ned_m_s.xy();
                let a = self.limits.brake_fraction * self.limits.accel_m_s2;
                let stop = state.pos_ned_m.xy() + v * (v.norm() / (2.0 * a));
                self.anchor = at_ned_m
                    .map_or(Vector3::new(stop.x, stop.y, state.pos_ned_m.z), |p| {
                        Vector3::new(p.x, p.y, state.pos_ned_m.z)
                    });
                self.time_on_gear_s = 0.0;
            }
            _ => {}
        }
        let stays_down = matches!(goal, Goal::Idle)
            || (self.landed && matches!(goal, Goal::Land { .. } | Goal::Autorotate { .. }));
        self.glide = match goal {
            Goal::Autorotate { .. } => Some(Glide::new(self.autorotation, state)),
            _ => None,
        };
        self.flying = !stays_down;
        if self.flying && !was_flying {
            // Engaging from the ground: start every reference from the measured state.
            let (_, _, psi) = state.euler_rad();
            self.heading_ref = psi;
            self.heading_rate = 0.0;
            self.vel_ref = state.vel_ned_m_s.xy();
            self.acc_ref = Vector2::zeros();
            self.climb_ref = 0.0;
            self.landed = false;
            self.time_on_gear_s = 0.0;
        }
        self.goal = goal;
    }

    /// One guidance period of `dt_s`.
    pub fn update(&mut self, dt_s: f64, state: &VehicleState) -> (Output, GuidanceStatus) {
        let (_, _, psi) = state.euler_rad();
        let pos = state.pos_ned_m;
        if !self.flying || self.landed {
            self.vel_ref = Vector2::zeros();
            self.acc_ref = Vector2::zeros();
            self.climb_ref = 0.0;
            self.heading_ref = psi;
            self.heading_rate = 0.0;
            let status = GuidanceStatus {
                reached: matches!(self.goal, Goal::Land { .. } | Goal::Idle) && state.on_ground,
                landed: state.on_ground,
                distance_to_target_m: 0.0,
                target_bearing_rad: psi,
                speed_reference_m_s: 0.0,
            };
            return (Output::Ground, status);
        }

        let wind = state.vel_ned_m_s.xy() - (state.ned_from_body * state.air_vel_body_m_s).xy();
        let estimate = self.wind_ned_m_s.get_or_insert(wind);
        *estimate += (wind - *estimate) * (dt_s / WIND_TIME_CONSTANT_S).min(1.0);
        if let Goal::Autorotate { toward_ned_m } = self.goal {
            return self.autorotate(dt_s, state, toward_ned_m);
        }
        let l = self.limits;
        // Horizontal target velocity, its rate of change along the reference's motion (the
        // braking curve's own deceleration, fed forward so that the reference follows the curve
        // instead of lagging it by τ·a), the target point and the heading the goal asks for.
        let approach_to = |point: &Vector3<f64>, cruise: f64, exit: f64| {
            let here = self.approach(&point.xy(), &pos.xy(), cruise, exit);
            let ahead = self.approach(
                &point.xy(),
                &(pos.xy() + self.vel_ref * FEED_FORWARD_STEP_S),
                cruise,
                exit,
            );
            (here, (ahead - here) / FEED_FORWARD_STEP_S)
        };
        let (target_vel, target_rate, target_point, exit_speed, goal_heading) = match self.goal {
            Goal::Land { .. } if self.runs_on() => {
                // A run-on landing: the faster minimum speed along the track flown (the nose
                // when there is hardly any), turning into the wind when it blows from ahead,
                // the airspeed's through the wind along it.
                let speed = self.vel_ref.norm();
                let track = if speed > 1.0 {
                    self.vel_ref.y.atan2(self.vel_ref.x)
                } else {
                    psi
                };
                let turn = into_wind_offset_rad(self.wind_ned_m_s, track).map_or(0.0, |off| {
                    let step = INTO_WIND_STEP_DEG.to_radians();
                    off.clamp(-step, step)
                });
                let along = Vector2::new((track + turn).cos(), (track + turn).sin());
                let wind_along = self.wind_ned_m_s.map_or(0.0, |w| w.dot(&along));
                let floor = self
                    .minimum_speed_m_s
                    .max(self.minimum_airspeed_m_s + wind_along);
                (along * floor.max(0.0), Vector2::zeros(), None, 0.0, None)
            }
            Goal::Takeoff { .. } | Goal::Land { .. } => {
                let (v, rate) = approach_to(&self.anchor, l.speed_max_m_s, 0.0);
                (v, rate, Some(self.anchor), 0.0, None)
            }
            Goal::Hold {
                position_ned_m,
                heading_rad,
            } => {
                let (v, rate) = approach_to(&position_ned_m, l.speed_max_m_s, 0.0);
                (v, rate, Some(position_ned_m), 0.0, heading_rad)
            }
            Goal::GoTo {
                position_ned_m,
                cruise_speed_m_s,
                exit_speed_m_s,
                heading_rad,
            } => {
                let cruise = cruise_speed_m_s.clamp(0.0, l.speed_max_m_s);
                let exit = exit_speed_m_s.clamp(0.0, cruise);
                let (v, rate) = approach_to(&position_ned_m, cruise, exit);
                (v, rate, Some(position_ned_m), exit, heading_rad)
            }
            Goal::Velocity {
                velocity_ned_m_s,
                heading_rad,
            } => {
                let v = velocity_ned_m_s.xy();
                let speed = v.norm();
                let capped = if speed > l.speed_max_m_s {
                    v * (l.speed_max_m_s / speed)
                } else {
                    v
                };
                (capped, Vector2::zeros(), None, 0.0, heading_rad)
            }
            Goal::Idle | Goal::Autorotate { .. } => unreachable!("handled above"),
        };

        // Nose first: a target behind the nose waits at low speed until the heading follows.
        let (mut target_vel, mut target_rate) = (target_vel, target_rate);
        let target_speed = target_vel.norm();
        if target_speed > l.align_speed_m_s && goal_heading.is_none() {
            let bearing = target_vel.y.atan2(target_vel.x);
            if wrap_pi(bearing - self.heading_ref).abs() > 25f64.to_radians() {
                target_vel *= l.align_speed_m_s / target_speed;
                target_rate = Vector2::zeros();
            }
        }

        // Jerk- and acceleration-limited reference velocity.
        let mut acc_des = (target_vel - self.vel_ref) / l.velocity_time_constant_s + target_rate;
        let a = acc_des.norm();
        if a > l.accel_m_s2 {
            acc_des *= l.accel_m_s2 / a;
        }
        let da = acc_des - self.acc_ref;
        let da_max = l.jerk_m_s3 * dt_s;
        self.acc_ref += if da.norm() > da_max {
            da * (da_max / da.norm())
        } else {
            da
        };
        self.vel_ref += self.acc_ref * dt_s;

        // Heading: the track at speed, the goal's (or held) heading slowly.
        let speed_ref = self.vel_ref.norm();
        let track = self.vel_ref.y.atan2(self.vel_ref.x);
        let w = smoothstep(0.7 * l.align_speed_m_s, l.align_speed_m_s, speed_ref);
        let slow_heading = goal_heading.unwrap_or(match self.goal {
            Goal::GoTo { .. } if target_speed > 0.5 * l.align_speed_m_s => {
                target_vel.y.atan2(target_vel.x)
            }
            _ => self.heading_ref,
        });
        let desired = if w > 0.0 { track } else { slow_heading };
        let turn_ff = if speed_ref > 1.0 {
            (self.vel_ref.x * self.acc_ref.y - self.vel_ref.y * self.acc_ref.x)
                / (speed_ref * speed_ref)
        } else {
            0.0
        };
        let coordinated_max =
            STANDARD_GRAVITY_M_S2 * l.bank_max_deg.to_radians().tan() / speed_ref.max(1.0);
        let rate_max = if w > 0.0 {
            coordinated_max.max(l.yaw_rate_max_rad_s * (1.0 - w))
        } else {
            l.yaw_rate_max_rad_s
        };
        // The heading rate follows the track's turn rate plus a square-root approach to the
        // desired heading (so that it stops there), limited in rate and in yaw acceleration.
        let err = wrap_pi(desired - self.heading_ref);
        let approach = err.signum() * (2.0 * 0.5 * l.yaw_accel_rad_s2 * err.abs()).sqrt();
        let target_rate = (w * turn_ff + approach.min(HEADING_GAIN_1_S * err.abs()).copysign(err))
            .clamp(-rate_max, rate_max);
        let dr_max = l.yaw_accel_rad_s2 * dt_s;
        self.heading_rate += (target_rate - self.heading_rate).clamp(-dr_max, dr_max);
        self.heading_ref = wrap_pi(self.heading_ref + self.heading_rate * dt_s);
        let turn_rate = self.heading_rate;

        // Resolve the reference velocity in the heading frame of the measured heading.
        let (s, c) = psi.sin_cos();
        let hf = Vector2::new(
            c * self.vel_ref.x + s * self.vel_ref.y,
            -s * self.vel_ref.x + c * self.vel_ref.y,
        );
        let hf_acc = c * self.acc_ref.x + s * self.acc_ref.y;
        let forward = (1.0 - w) * hf.x + w * speed_ref * wrap_pi(track - psi).cos();
        let lateral = (1.0 - w) * hf.y;

        // Vertical.
        let height_agl = state.height_agl_m;
        let climb_target = match self.goal {
            Goal::Land { .. } => {
                let flare = (height_agl / l.flare_height_m).clamp(0.0, 1.0);
                -(l.touchdown_speed_m_s + flare * (l.descent_rate_m_s - l.touchdown_speed_m_s))
            }
            Goal::Takeoff { .. } => self.climb_toward(self.takeoff_down_m, pos.z),
            Goal::Velocity {
                velocity_ned_m_s, ..
            } => (-velocity_ned_m_s.z).clamp(-l.descent_rate_m_s, l.climb_rate_m_s),
            _ => match target_point {
                Some(p) => self.climb_toward(p.z, pos.z),
                None => 0.0,
            },
        };
        let dc_max = l.vertical_accel_m_s2 * dt_s;
        self.climb_ref += (climb_target - self.climb_ref).clamp(-dc_max, dc_max);

        // Landing detector.
        if matches!(self.goal, Goal::Land { .. }) && state.on_ground {
            self.time_on_gear_s += dt_s;
            if self.time_on_gear_s >= l.touchdown_time_s {
                self.landed = true;
            }
        } else {
            self.time_on_gear_s = 0.0;
        }

        let distance = target_point.map_or(0.0, |p| (p.xy() - pos.xy()).norm());
        let bearing = target_point.map_or(psi, |p| {
            let d = p.xy() - pos.xy();
            d.y.atan2(d.x)
        });
        let reached = match self.goal {
            Goal::Takeoff { .. } => {
                (pos.z - self.takeoff_down_m).abs() < 1.0 && state.vel_ned_m_s.z.abs() < 0.5
            }
            Goal::Land { .. } => self.landed,
            Goal::Hold { heading_rad, .. } => {
                distance < l.acceptance_radius_m
                    && state.ground_speed_m_s() < 1.0
                    && heading_rad.is_none_or(|h| wrap_pi(h - psi).abs() < 5f64.to_radians())
            }
            Goal::GoTo { .. } if exit_speed > 0.0 => {
                distance < l.acceptance_radius_m.max(3.0 * exit_speed)
            }
            Goal::GoTo { position_ned_m, .. } => {
                distance < l.acceptance_radius_m
                    && (pos.z - position_ned_m.z).abs() < 1.5
                    && state.ground_speed_m_s() < 1.0
            }
            Goal::Velocity { .. } | Goal::Idle | Goal::Autorotate { .. } => false,
        };
        let reference = Reference {
            forward_speed_m_s: forward,
            forward_accel_m_s2: hf_acc,
            lateral_speed_m_s: lateral,
            climb_rate_m_s: self.climb_ref,
            heading_rad: self.heading_ref,
            turn_rate_rad_s: turn_rate,
            pitch_offset_rad: 0.0,
        };
        let status = GuidanceStatus {
            reached,
            landed: self.landed,
            distance_to_target_m: distance,
            target_bearing_rad: bearing,
            speed_reference_m_s: speed_ref,
        };
        if self.landed {
            return (Output::Ground, status);
        }
        (Output::Fly(reference), status)
    }

    /// One period of an autorotation: the glide's reference and phase, the landing detector
    /// (on the gear for `touchdown_time_s` and below 0.5 m/s), and the ordinary references
    /// kept on the measured motion, so that a later goal continues from it.
    fn autorotate(
        &mut self,
        dt_s: f64,
        state: &VehicleState,
        toward: Option<Vector3<f64>>,
    ) -> (Output, GuidanceStatus) {
        let autorotation = self.autorotation;
        let glide = self
            .glide
            .get_or_insert_with(|| Glide::new(autorotation, state));
        let (phase, reference) = glide.update(dt_s, state, toward, self.wind_ned_m_s);
        if state.on_ground && state.ground_speed_m_s() < 0.5 {
            self.time_on_gear_s += dt_s;
            if self.time_on_gear_s >= self.limits.touchdown_time_s {
                self.landed = true;
            }
        } else {
            self.time_on_gear_s = 0.0;
        }
        self.vel_ref = state.vel_ned_m_s.xy();
        self.acc_ref = Vector2::zeros();
        self.climb_ref = -state.vel_ned_m_s.z;
        self.heading_ref = reference.heading_rad;
        self.heading_rate = reference.turn_rate_rad_s;
        let pos = state.pos_ned_m;
        let (distance, bearing) = toward.map_or((0.0, reference.heading_rad), |p| {
            let d = p.xy() - pos.xy();
            (d.norm(), d.y.atan2(d.x))
        });
        let status = GuidanceStatus {
            reached: self.landed,
            landed: self.landed,
            distance_to_target_m: distance,
            target_bearing_rad: bearing,
            speed_reference_m_s: state.ground_speed_m_s(),
        };
        if self.landed {
            return (Output::Ground, status);
        }
        (Output::Autorotate(reference, phase), status)
    }

    /// Target horizontal velocity toward `target` from `pos`: the braking curve to `exit`
    /// speed, capped at `cruise`, with a linear end for a stop.
    fn approach(
        &self,
        target: &Vector2<f64>,
        pos: &Vector2<f64>,
        cruise: f64,
        exit: f64,
    ) -> Vector2<f64> {
        let l = &self.limits;
        let d = target - pos;
        let dist = d.norm();
        if dist < 1e-9 {
            return Vector2::zeros();
        }
        let a = l.brake_fraction * l.accel_m_s2;
        let brake = if exit > 0.0 {
            (exit * exit + 2.0 * a * dist).sqrt()
        } else {
            // The linear end, joined to the square root where both the speed and its slope
            // (so the deceleration, a) agree: at d = a/k², v = a/k.
            let k = l.position_gain_1_s;
            let linear_m = a / (k * k);
            if dist < linear_m {
                k * dist
            } else {
                (2.0 * a * (dist - 0.5 * linear_m)).sqrt()
            }
        };
        d * (cruise.min(brake) / dist)
    }

    /// Climb-rate target toward a NED down coordinate: proportional, square-root shaped so that
    /// the vertical acceleration limit can stop it, clipped to the climb and descent limits.
    fn climb_toward(&self, target_down_m: f64, down_m: f64) -> f64 {
        let l = &self.limits;
        let e = down_m - target_down_m; // positive: below the target
        let sqrt_limit = (2.0 * 0.5 * l.vertical_accel_m_s2 * e.abs()).sqrt();
        (e.signum() * (l.height_gain_1_s * e.abs()).min(sqrt_limit))
            .clamp(-l.descent_rate_m_s, l.climb_rate_m_s)
    }
}

/// A speed floor as set (m/s): at least 0, and 0 (none) for a non-finite value.
fn speed_floor(speed_m_s: f64) -> f64 {
    if speed_m_s.is_finite() {
        speed_m_s.max(0.0)
    } else {
        0.0
    }
}

/// 0 below `lo`, 1 above `hi`, a C¹ cubic between.
fn smoothstep(lo: f64, hi: f64, x: f64) -> f64 {
    let t = ((x - lo) / (hi - lo)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;
    use sim::controls::Controls;
    use sim::plant::Schedule;
    use sim::rigid_body::ned_from_body_euler;
    use std::f64::consts::PI;

    fn state_at(
        pos: Vector3<f64>,
        vel: Vector3<f64>,
        heading: f64,
        on_ground: bool,
    ) -> VehicleState {
        VehicleState {
            time_s: 0.0,
            pos_ned_m: pos,
            vel_ned_m_s: vel,
            air_vel_body_m_s: Vector3::zeros(),
            ned_from_body: ned_from_body_euler(0.0, 0.0, heading),
            omega_body_rad_s: Vector3::zeros(),
            schedule: Schedule {
                airspeed_m_s: 0.0,
                rotor_speed_rad_s: 30.0,
            },
            power_fraction: 0.5,
            height_agl_m: -pos.z,
            on_ground,
            controls: Controls::default(),
        }
    }

    /// A point mass that follows the reference exactly (velocity = reference, heading =
    /// reference): the guidance alone, no aircraft, in still air.
    fn fly(g: &mut Guidance, s: &mut VehicleState, seconds: f64) -> Vec<Reference> {
        fly_in_wind(g, s, seconds, Vector2::zeros())
    }

    /// The same in a steady horizontal wind (NED, m/s): the air velocity is the ground
    /// velocity less the wind.
    fn fly_in_wind(
        g: &mut Guidance,
        s: &mut VehicleState,
        seconds: f64,
        wind_ned_m_s: Vector2<f64>,
    ) -> Vec<Reference> {
        let dt = 0.01;
        let mut refs = Vec::new();
        for _ in 0..(seconds / dt).round() as usize {
            let (out, _) = g.update(dt, s);
            let Output::Fly(r) = out else {
                break;
            };
            let psi = r.heading_rad;
            let (sn, c) = psi.sin_cos();
            s.vel_ned_m_s = Vector3::new(
                c * r.forward_speed_m_s - sn * r.lateral_speed_m_s,
                sn * r.forward_speed_m_s + c * r.lateral_speed_m_s,
                -r.climb_rate_m_s,
            );
            s.pos_ned_m += s.vel_ned_m_s * dt;
            s.height_agl_m = -s.pos_ned_m.z;
            s.ned_from_body = UnitQuaternion::from_euler_angles(0.0, 0.0, psi);
            let air_ned = s.vel_ned_m_s - Vector3::new(wind_ned_m_s.x, wind_ned_m_s.y, 0.0);
            s.air_vel_body_m_s = s.ned_from_body.inverse() * air_ned;
            s.on_ground = s.height_agl_m <= 0.0;
            s.time_s += dt;
            refs.push(r);
        }
        refs
    }

    /// Guidance in a hover at 30 m at the origin, going `north_m` north at up to 68 m/s to a
    /// stop, and the hovering state.
    fn go_to_at_68_m_s(north_m: f64) -> (Guidance, VehicleState) {
        let mut g = Guidance::new(GuidanceLimits::default());
        let s = state_at(Vector3::new(0.0, 0.0, -30.0), Vector3::zeros(), 0.0, false);
        g.set_goal(
            Goal::GoTo {
                position_ned_m: Vector3::new(north_m, 0.0, -30.0),
                cruise_speed_m_s: 68.0,
                exit_speed_m_s: 0.0,
                heading_rad: None,
            },
            &s,
        );
        (g, s)
    }

    #[test]
    fn idle_on_the_ground_asks_for_no_flight_control() {
        let mut g = Guidance::new(GuidanceLimits::default());
        let s = state_at(Vector3::zeros(), Vector3::zeros(), 0.0, true);
        let (out, status) = g.update(0.01, &s);
        assert_eq!(out, Output::Ground);
        assert!(status.landed);
    }

    #[test]
    fn go_to_at_cruise_speed_has_a_smooth_bounded_speed_reference_and_stops_at_the_target() {
        let l = GuidanceLimits::default();
        let (mut g, mut s) = go_to_at_68_m_s(6000.0);
        let refs = fly(&mut g, &mut s, 260.0);
        let peak = refs.iter().map(|r| r.forward_speed_m_s).fold(0.0, f64::max);
        assert!(peak > 67.0 && peak <= 68.0 + 1e-9, "peak speed {peak}");
        // (Below walking pace the final approach may turn the heading; judge the profile.)
        for w in refs.windows(2).filter(|w| w[0].forward_speed_m_s > 1.0) {
            let accel = (w[1].forward_speed_m_s - w[0].forward_speed_m_s) / 0.01;
            assert!(
                accel.abs() <= 1.01 * l.accel_m_s2,
                "acceleration {accel} at {:?} {:?}",
                w[0],
                w[1]
            );
            let jerk = (w[1].forward_accel_m_s2 - w[0].forward_accel_m_s2) / 0.01;
            assert!(jerk.abs() <= 1.01 * l.jerk_m_s3, "jerk {jerk}");
        }
        let (_, status) = g.update(0.01, &s);
        assert!(status.reached, "reached: {:?} at {:?}", status, s.pos_ned_m);
        assert!(
            (s.pos_ned_m.x - 6000.0).abs() < 2.0,
            "stopped at {}",
            s.pos_ned_m.x
        );
    }

    /// The stop from cruise follows the braking curve: the reference never passes the point
    /// (without the curve's rate fed forward it lagged by τ·a and overran a 68 m/s stop by
    /// 9.5 m), and the last 20 m brake no harder than the curve plans (its linear end joins
    /// the square root at equal deceleration, instead of doubling it there).
    #[test]
    fn a_stop_from_cruise_does_not_overrun_the_point() {
        let l = GuidanceLimits::default();
        let (mut g, mut s) = go_to_at_68_m_s(3000.0);
        let mut furthest: f64 = 0.0;
        let mut hardest_end_braking: f64 = 0.0;
        let mut last_speed = 0.0;
        for _ in 0..16_000 {
            let r = fly(&mut g, &mut s, 0.01)[0];
            furthest = furthest.max(s.pos_ned_m.x);
            if s.pos_ned_m.x > 2980.0 {
                hardest_end_braking =
                    hardest_end_braking.max((last_speed - r.forward_speed_m_s) / 0.01);
            }
            last_speed = r.forward_speed_m_s;
        }
        assert!(furthest < 3000.0 + 1e-3, "passed the point to {furthest}");
        assert!(
            (s.pos_ned_m.x - 3000.0).abs() < 0.2,
            "stopped at {}",
            s.pos_ned_m.x
        );
        let planned = l.brake_fraction * l.accel_m_s2;
        assert!(
            hardest_end_braking <= 1.02 * planned,
            "braked at {hardest_end_braking} m/s2 in the last 20 m, planned {planned}"
        );
    }

    #[test]
    fn a_target_behind_turns_the_nose_before_speeding_up() {
        let l = GuidanceLimits::default();
        let mut g = Guidance::new(l);
        let mut s = state_at(Vector3::new(0.0, 0.0, -30.0), Vector3::zeros(), 0.0, false);
        g.set_goal(
            Goal::GoTo {
                position_ned_m: Vector3::new(-3000.0, 0.0, -30.0),
                cruise_speed_m_s: 50.0,
                exit_speed_m_s: 0.0,
                heading_rad: None,
            },
            &s,
        );
        let refs = fly(&mut g, &mut s, 60.0);
        // Never faster backwards than the alignment speed.
        let worst_backwards = refs.iter().map(|r| r.forward_speed_m_s).fold(0.0, f64::min);
        assert!(
            worst_backwards > -l.align_speed_m_s,
            "backwards {worst_backwards}"
        );
        let last = refs.last().unwrap();
        assert!(
            wrap_pi(last.heading_rad - PI).abs() < 0.05,
            "heading {}",
            last.heading_rad
        );
        assert!(
            last.forward_speed_m_s > 40.0,
            "speed {}",
            last.forward_speed_m_s
        );
    }

    /// LAND asked at 30 m/s stops ahead, on the braking curve (v²/2a = 428.6 m), and lands
    /// there without turning back (it anchored where it was asked and came back 430 m).
    #[test]
    fn land_at_speed_lands_at_the_stopping_point_ahead() {
        let l = GuidanceLimits::default();
        let mut g = Guidance::new(l);
        let mut s = state_at(
            Vector3::new(0.0, 0.0, -50.0),
            Vector3::new(30.0, 0.0, 0.0),
            0.0,
            false,
        );
        g.set_goal(Goal::Takeoff { height_m: 50.0 }, &s);
        g.set_goal(Goal::Land { at_ned_m: None }, &s);
        let refs = fly(&mut g, &mut s, 200.0);
        let stop = 30.0 * 30.0 / (2.0 * l.brake_fraction * l.accel_m_s2);
        assert!(
            (s.pos_ned_m.x - stop).abs() < 0.01 * stop,
            "landed at {} m, stop {stop}",
            s.pos_ned_m.x
        );
        let backwards = refs.iter().map(|r| r.forward_speed_m_s).fold(0.0, f64::min);
        assert!(backwards > -0.5, "flew back at {backwards} m/s");
        assert!(s.on_ground);
    }

    /// With a minimum speed of 20 m/s, LAND asked at 30 m/s heading east slows to 20 m/s and
    /// never below, keeps its track, descends on the landing profile (touch-down at
    /// `touchdown_speed_m_s`) and touches down running, beyond the 428.6 m in which the
    /// braking curve would have stopped.
    #[test]
    fn a_landing_with_a_minimum_speed_runs_on_along_its_track() {
        let l = GuidanceLimits::default();
        let mut g = Guidance::new(l);
        let east = std::f64::consts::FRAC_PI_2;
        let mut s = state_at(
            Vector3::new(0.0, 0.0, -50.0),
            Vector3::new(0.0, 30.0, 0.0),
            east,
            false,
        );
        g.set_goal(Goal::Takeoff { height_m: 50.0 }, &s);
        g.set_minimum_speed(20.0);
        assert_eq!(g.minimum_speed_m_s(), 20.0);
        g.set_goal(Goal::Land { at_ned_m: None }, &s);
        let refs = fly(&mut g, &mut s, 200.0);
        assert!(s.on_ground, "{:?}", s.pos_ned_m);
        let slowest = refs
            .iter()
            .map(|r| r.forward_speed_m_s)
            .fold(f64::MAX, f64::min);
        assert!(slowest > 19.9, "slowed to {slowest} m/s");
        let last = refs.last().unwrap();
        assert!((last.forward_speed_m_s - 20.0).abs() < 0.01, "{last:?}");
        assert!(
            last.climb_rate_m_s > -l.touchdown_speed_m_s - 0.05,
            "{last:?}"
        );
        assert!(
            s.pos_ned_m.x.abs() < 0.01,
            "left its track: {:?}",
            s.pos_ned_m
        );
        assert!(s.pos_ned_m.y > 428.6, "stopped at {} m", s.pos_ned_m.y);
        // NaN or a negative speed lifts the limit.
        g.set_minimum_speed(f64::NAN);
        assert_eq!(g.minimum_speed_m_s(), 0.0);
        g.set_minimum_speed(-3.0);
        assert_eq!(g.minimum_speed_m_s(), 0.0);
    }

    /// A minimum airspeed of 12 m/s in a 5 m/s headwind: LAND asked at 20 m/s over the ground
    /// heading north slows to the 7 m/s over the ground that the wind estimate gives; a
    /// minimum ground speed of 9 m/s, the faster floor, then
    /// holds 9 m/s; NaN lifts the airspeed floor.
    #[test]
    fn a_landing_with_a_minimum_airspeed_runs_on_through_the_wind() {
        let mut g = Guidance::new(GuidanceLimits::default());
        let headwind = Vector2::new(-5.0, 0.0);
        let mut s = state_at(
            Vector3::new(0.0, 0.0, -300.0),
            Vector3::new(20.0, 0.0, 0.0),
            0.0,
            false,
        );
        s.air_vel_body_m_s = Vector3::new(25.0, 0.0, 0.0);
        g.set_goal(Goal::Takeoff { height_m: 300.0 }, &s);
        assert!(!g.runs_on());
        g.set_minimum_airspeed(12.0);
        assert!(g.runs_on());
        assert_eq!(g.minimum_airspeed_m_s(), 12.0);
        g.set_goal(Goal::Land { at_ned_m: None }, &s);
        let refs = fly_in_wind(&mut g, &mut s, 60.0, headwind);
        let last = refs.last().unwrap();
        assert!((last.forward_speed_m_s - 7.0).abs() < 0.05, "{last:?}");
        g.set_minimum_speed(9.0);
        let refs = fly_in_wind(&mut g, &mut s, 30.0, headwind);
        let last = refs.last().unwrap();
        assert!((last.forward_speed_m_s - 9.0).abs() < 0.01, "{last:?}");
        g.set_minimum_airspeed(f64::NAN);
        assert_eq!(g.minimum_airspeed_m_s(), 0.0);
    }

    /// A run-on landing at 20 m/s over the ground, flown north: with a 6 m/s wind from 60°
    /// it turns into the wind (track and heading at 60°, no crosswind); with the same wind
    /// from 150°, behind the beam, it keeps its track.
    #[test]
    fn a_run_on_landing_turns_into_a_wind_from_ahead_and_not_from_behind() {
        let run_on = |from_deg: f64| {
            let mut g = Guidance::new(GuidanceLimits::default());
            let to = (from_deg + 180.0).to_radians();
            let wind = Vector2::new(to.cos(), to.sin()) * 6.0;
            let mut s = state_at(
                Vector3::new(0.0, 0.0, -300.0),
                Vector3::new(20.0, 0.0, 0.0),
                0.0,
                false,
            );
            s.air_vel_body_m_s = Vector3::new(20.0 - wind.x, -wind.y, 0.0);
            g.set_goal(Goal::Takeoff { height_m: 300.0 }, &s);
            g.set_minimum_speed(20.0);
            g.set_goal(Goal::Land { at_ned_m: None }, &s);
            let last = *fly_in_wind(&mut g, &mut s, 60.0, wind).last().unwrap();
            let track = s.vel_ned_m_s.y.atan2(s.vel_ned_m_s.x).to_degrees();
            (last, track)
        };
        let (ahead, track) = run_on(60.0);
        assert!(
            (ahead.heading_rad.to_degrees() - 60.0).abs() < 0.5,
            "{ahead:?}"
        );
        assert!((track - 60.0).abs() < 0.5, "{track}");
        assert!((ahead.forward_speed_m_s - 20.0).abs() < 0.05, "{ahead:?}");
        let (behind, track) = run_on(150.0);
        assert!(
            behind.heading_rad.abs() < 1e-6 && track.abs() < 1e-6,
            "{behind:?}"
        );
    }

    /// Landing at a point 1.8 m from where the landing starts (a mission's NAV_LAND entered at
    /// the edge of its acceptance circle) touches down at the point, not where it began.
    #[test]
    fn land_at_a_point_touches_down_there() {
        let mut g = Guidance::new(GuidanceLimits::default());
        let mut s = state_at(Vector3::zeros(), Vector3::zeros(), 0.3, true);
        g.set_goal(Goal::Takeoff { height_m: 20.0 }, &s);
        fly(&mut g, &mut s, 40.0);
        let point = Vector3::new(1.5, -1.0, -123.0);
        g.set_goal(
            Goal::Land {
                at_ned_m: Some(point),
            },
            &s,
        );
        fly(&mut g, &mut s, 60.0);
        assert!(s.on_ground, "{:?}", s.pos_ned_m);
        let miss = (s.pos_ned_m.xy() - point.xy()).norm();
        assert!(miss < 0.1, "touched down {miss} m from the point");
    }

    #[test]
    fn takeoff_climbs_to_the_height_and_land_touches_down_slowly() {
        let l = GuidanceLimits::default();
        let mut g = Guidance::new(l);
        let mut s = state_at(Vector3::zeros(), Vector3::zeros(), 0.3, true);
        g.set_goal(Goal::Takeoff { height_m: 20.0 }, &s);
        let refs = fly(&mut g, &mut s, 40.0);
        assert!(
            refs.iter()
                .all(|r| r.climb_rate_m_s <= l.climb_rate_m_s + 1e-9)
        );
        let (_, status) = g.update(0.01, &s);
        assert!(status.reached, "{status:?} at {:?}", s.pos_ned_m);
        assert!((s.height_agl_m - 20.0).abs() < 1.0);
        assert!(s.pos_ned_m.xy().norm() < 1e-6, "drifted {:?}", s.pos_ned_m);
        g.set_goal(Goal::Land { at_ned_m: None }, &s);
        let refs = fly(&mut g, &mut s, 60.0);
        let last_airborne = refs.iter().rev().find(|r| r.climb_rate_m_s < 0.0).unwrap();
        assert!(
            last_airborne.climb_rate_m_s > -l.touchdown_speed_m_s - 0.05,
            "touch-down at {} m/s",
            last_airborne.climb_rate_m_s
        );
        let (out, status) = g.update(0.01, &s);
        assert_eq!(out, Output::Ground);
        assert!(status.landed && status.reached);
    }

    #[test]
    fn knobs_refuse_values_outside_their_range_and_keep_the_old_one() {
        let mut l = GuidanceLimits::default();
        assert!(l.set("GD_ACCEL", 99.0).is_err());
        assert!(l.set("GD_ACCEL", f64::NAN).is_err());
        assert!(l.set("NOPE", 1.0).is_err());
        assert_eq!(l.accel_m_s2, 1.5);
        l.set("GD_BANK_MAX", 20.0).unwrap();
        assert_eq!(l.bank_max_deg, 20.0);
        let knobs = l.knobs();
        assert!(knobs.iter().any(|k| k.0 == "GD_BANK_MAX" && k.1 == 20.0));
        assert!(knobs.iter().all(|k| k.0.len() <= 16));
    }
}
