//! Telemetry: the messages the vehicle streams, built from one [`Snapshot`] of the vehicle (the
//! schedule that sends them is [`crate::streams`]).
//!
//! Conversions from SI to MAVLink wire units live here (degE7, mm, cm/s, cdeg, µs). Sensors are
//! perfect: every number is the plant's own state (GPS_RAW_INT reports a 3-D fix with unit
//! dilution of precision and zero uncertainty; EKF_STATUS_REPORT reports every estimate good
//! with zero innovation ratios, AHRS zero drift and error, VIBRATION none).
//!
//! What is streamed, by ArduPilot's stream groups (REQUEST_DATA_STREAM) and at the default
//! rates of [`crate::streams::DEFAULT_RATES_HZ`]: extended status (SYS_STATUS, MISSION_CURRENT, GPS_RAW_INT,
//! NAV_CONTROLLER_OUTPUT), RC channels (SERVO_OUTPUT_RAW, RC_CHANNELS), position
//! (GLOBAL_POSITION_INT, LOCAL_POSITION_NED), extra 1 (ATTITUDE, ATTITUDE_QUATERNION), extra 2
//! (VFR_HUD), extra 3 (AHRS, SYSTEM_TIME, EKF_STATUS_REPORT, VIBRATION, EXTENDED_SYS_STATE, the
//! rotor speed's NAMED_VALUE_FLOAT), and outside the groups HEARTBEAT and HOME_POSITION (which
//! ArduPilot sends when home is set; streamed here too, so that a client subscribing later,
//! as MAVSDK's `telemetry.home()` does, gets one).
//!
//! The values carry simulation time (`time_boot_ms` is simulation time).

use crate::dialect::*;
use crate::geo::{GeoOrigin, Geodetic};
use crate::wire::deg_to_e7;
use autopilot::failsafe::FailureKind;
use autopilot::goal::{Goal, GuidanceStatus};
use autopilot::state::VehicleState;
use mavlink::MessageData;
use nalgebra::Vector3;
use sim::actuators::Actuators;

/// ArduCopter custom-mode numbers of the modes the vehicle flies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlightMode {
    Stabilize,
    AltHold,
    Auto,
    Guided,
    Loiter,
    Rtl,
    Land,
    PosHold,
    Brake,
    /// Entered by the vehicle on a total power loss (as ArduPilot's traditional helicopters
    /// do), not on request.
    Autorotate,
}

impl FlightMode {
    /// Every mode, for documentation and tests.
    pub const ALL: [FlightMode; 10] = [
        FlightMode::Stabilize,
        FlightMode::AltHold,
        FlightMode::Auto,
        FlightMode::Guided,
        FlightMode::Loiter,
        FlightMode::Rtl,
        FlightMode::Land,
        FlightMode::PosHold,
        FlightMode::Brake,
        FlightMode::Autorotate,
    ];

    /// The ArduCopter custom-mode number.
    pub fn custom_mode(self) -> u32 {
        match self {
            FlightMode::Stabilize => 0,
            FlightMode::AltHold => 2,
            FlightMode::Auto => 3,
            FlightMode::Guided => 4,
            FlightMode::Loiter => 5,
            FlightMode::Rtl => 6,
            FlightMode::Land => 9,
            FlightMode::PosHold => 16,
            FlightMode::Brake => 17,
            FlightMode::Autorotate => 26,
        }
    }

    /// The mode of an ArduCopter custom-mode number, if the vehicle flies it.
    pub fn from_custom_mode(n: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.custom_mode() == n)
    }

    /// ArduCopter's name of the mode.
    pub fn name(self) -> &'static str {
        match self {
            FlightMode::Stabilize => "STABILIZE",
            FlightMode::AltHold => "ALT_HOLD",
            FlightMode::Auto => "AUTO",
            FlightMode::Guided => "GUIDED",
            FlightMode::Loiter => "LOITER",
            FlightMode::Rtl => "RTL",
            FlightMode::Land => "LAND",
            FlightMode::PosHold => "POSHOLD",
            FlightMode::Brake => "BRAKE",
            FlightMode::Autorotate => "AUTOROTATE",
        }
    }
}

/// The home position: where RTL returns, reported by HOME_POSITION.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Home {
    pub position: Geodetic,
    /// The same point, NED from the run's origin (m).
    pub pos_ned_m: Vector3<f64>,
}

/// What the mission side reports for MISSION_CURRENT.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionProgress {
    /// Current item (0 when there is no mission).
    pub current_seq: u16,
    /// Items stored, home (item 0) included.
    pub count: u16,
    /// Whether the executor runs the mission (AUTO).
    pub active: bool,
    /// Whether the last item has completed.
    pub finished: bool,
}

/// Everything the telemetry messages are built from, at one instant.
pub struct Snapshot<'a> {
    pub state: &'a VehicleState,
    pub status: &'a GuidanceStatus,
    pub goal: &'a Goal,
    pub origin: &'a GeoOrigin,
    pub home: &'a Home,
    pub actuators: &'a Actuators,
    pub mode: FlightMode,
    pub armed: bool,
    /// Arming would be accepted now (the PREARM_CHECK health bit).
    pub armable: bool,
    /// The flight has stopped on a plant fault.
    pub faulted: bool,
    /// The failures the aircraft's monitors have reported (engine, propeller, actuator).
    pub failures: &'a [FailureKind],
    pub mission: MissionProgress,
    /// Wall-clock UNIX time of the start of the run (µs); SYSTEM_TIME adds simulation time.
    pub start_unix_us: u64,
}

/// Pulse width (µs) of a control position over its actuator range: 1000 µs at the lower
/// position limit, 2000 µs at the upper, linear in between.
pub fn pwm_us(position_rad: f64, min_rad: f64, max_rad: f64) -> u16 {
    let f = ((position_rad - min_rad) / (max_rad - min_rad)).clamp(0.0, 1.0);
    (1000.0 + 1000.0 * f).round() as u16
}

/// Heading (rad, any range) in [0, 360) degrees.
fn heading_deg(yaw_rad: f64) -> f64 {
    yaw_rad.to_degrees().rem_euclid(360.0)
}

fn mm(m: f64) -> i32 {
    (m * 1000.0).round() as i32
}

/// m/s as cm/s in an i16, saturated.
fn cm_s(v: f64) -> i16 {
    (v * 100.0).round().clamp(i16::MIN as f64, i16::MAX as f64) as i16
}

impl Snapshot<'_> {
    fn time_boot_ms(&self) -> u32 {
        (self.state.time_s * 1000.0).round() as u32
    }

    fn position(&self) -> Geodetic {
        self.origin.to_geodetic(&self.state.pos_ned_m)
    }

    /// The HEARTBEAT.
    pub fn heartbeat(&self) -> MavMessage {
        let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
        if self.armed {
            base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
        }
        if self.mode == FlightMode::Auto {
            base |= MavModeFlag::MAV_MODE_FLAG_AUTO_ENABLED;
        }
        base |= MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED
            | MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED;
        let system_status = if self.failures.contains(&FailureKind::EnginesOut) {
            // No power: going down (MAVLink's "mayday").
            MavState::MAV_STATE_EMERGENCY
        } else if self.faulted || !self.failures.is_empty() {
            MavState::MAV_STATE_CRITICAL
        } else if self.armed {
            MavState::MAV_STATE_ACTIVE
        } else {
            MavState::MAV_STATE_STANDBY
        };
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: self.mode.custom_mode(),
            mavtype: MavType::MAV_TYPE_HELICOPTER,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            base_mode: base,
            system_status,
            mavlink_version: 3,
        })
    }

    /// SYS_STATUS: perfect sensors and controllers present, enabled and healthy (unhealthy
    /// after a plant fault); propulsion (engines and propellers) unhealthy after an engine or
    /// propeller failure, the motor outputs after an actuator failure; PREARM_CHECK healthy
    /// when arming would be accepted; the absent geofence healthy (not breached).
    pub fn sys_status(&self) -> MavMessage {
        let sensors = MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_GYRO
            | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_ACCEL
            | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_MAG
            | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
            | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_GPS
            | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
            | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
            | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_YAW_POSITION
            | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
            | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
            | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
            | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_PROPULSION
            | MavSysStatusSensor::MAV_SYS_STATUS_AHRS;
        let present = sensors | MavSysStatusSensor::MAV_SYS_STATUS_PREARM_CHECK;
        let mut health = if self.faulted {
            MavSysStatusSensor::empty()
        } else {
            sensors
        };
        for f in self.failures {
            health.remove(match f {
                FailureKind::ActuatorFailed(_) => {
                    MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
                }
                _ => MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_PROPULSION,
            });
        }
        if self.armable {
            health |= MavSysStatusSensor::MAV_SYS_STATUS_PREARM_CHECK;
        }
        // There is no fence, so none is breached: healthy though neither present nor enabled,
        // as ArduPilot reports it (MAVProxy announces a breach when the bit is clear).
        health |= MavSysStatusSensor::MAV_SYS_STATUS_GEOFENCE;
        MavMessage::SYS_STATUS(SYS_STATUS_DATA {
            onboard_control_sensors_present: present,
            onboard_control_sensors_enabled: present,
            onboard_control_sensors_health: health,
            load: 0,
            voltage_battery: SUPPLY_VOLTAGE_MV,
            current_battery: -1,
            battery_remaining: -1,
            drop_rate_comm: 0,
            errors_comm: 0,
            errors_count1: 0,
            errors_count2: 0,
            errors_count3: 0,
            errors_count4: 0,
            onboard_control_sensors_present_extended: MavSysStatusSensorExtended::empty(),
            onboard_control_sensors_enabled_extended: MavSysStatusSensorExtended::empty(),
            onboard_control_sensors_health_extended: MavSysStatusSensorExtended::empty(),
        })
    }

    /// SYSTEM_TIME: the run's start in wall time plus simulation time.
    pub fn system_time(&self) -> MavMessage {
        MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
            time_unix_usec: self.start_unix_us + (self.state.time_s * 1e6).round() as u64,
            time_boot_ms: self.time_boot_ms(),
        })
    }

    /// ATTITUDE: Euler angles 3-2-1 (rad) and body rates (rad/s).
    pub fn attitude(&self) -> MavMessage {
        let (roll, pitch, yaw) = self.state.euler_rad();
        let w = self.state.omega_body_rad_s;
        MavMessage::ATTITUDE(ATTITUDE_DATA {
            time_boot_ms: self.time_boot_ms(),
            roll: roll as f32,
            pitch: pitch as f32,
            yaw: yaw as f32,
            rollspeed: w.x as f32,
            pitchspeed: w.y as f32,
            yawspeed: w.z as f32,
        })
    }

    /// ATTITUDE_QUATERNION: the body-to-NED rotation (w, x, y, z).
    pub fn attitude_quaternion(&self) -> MavMessage {
        let q = self.state.ned_from_body.quaternion();
        let w = self.state.omega_body_rad_s;
        MavMessage::ATTITUDE_QUATERNION(ATTITUDE_QUATERNION_DATA {
            time_boot_ms: self.time_boot_ms(),
            q1: q.w as f32,
            q2: q.i as f32,
            q3: q.j as f32,
            q4: q.k as f32,
            rollspeed: w.x as f32,
            pitchspeed: w.y as f32,
            yawspeed: w.z as f32,
            repr_offset_q: [0.0; 4],
        })
    }

    /// LOCAL_POSITION_NED: position (m) and velocity (m/s) from the origin.
    pub fn local_position_ned(&self) -> MavMessage {
        let p = self.state.pos_ned_m;
        let v = self.state.vel_ned_m_s;
        MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
            time_boot_ms: self.time_boot_ms(),
            x: p.x as f32,
            y: p.y as f32,
            z: p.z as f32,
            vx: v.x as f32,
            vy: v.y as f32,
            vz: v.z as f32,
        })
    }

    /// GLOBAL_POSITION_INT: position over the origin's tangent plane, altitude above mean sea
    /// level and above home.
    pub fn global_position_int(&self) -> MavMessage {
        let g = self.position();
        let v = self.state.vel_ned_m_s;
        let (_, _, yaw) = self.state.euler_rad();
        MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
            time_boot_ms: self.time_boot_ms(),
            lat: deg_to_e7(g.lat_deg),
            lon: deg_to_e7(g.lon_deg),
            alt: mm(g.alt_m),
            relative_alt: mm(g.alt_m - self.home.position.alt_m),
            vx: cm_s(v.x),
            vy: cm_s(v.y),
            vz: cm_s(v.z),
            hdg: ((heading_deg(yaw) * 100.0).round() as u16) % 36000,
        })
    }

    /// GPS_RAW_INT: a perfect 3-D fix.
    pub fn gps_raw_int(&self) -> MavMessage {
        let g = self.position();
        let v = self.state.vel_ned_m_s;
        let ground_speed = v.xy().norm();
        let cog = if ground_speed > 0.1 {
            ((heading_deg(v.y.atan2(v.x)) * 100.0).round() as u16) % 36000
        } else {
            u16::MAX
        };
        MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
            time_usec: (self.state.time_s * 1e6).round() as u64,
            fix_type: GpsFixType::GPS_FIX_TYPE_3D_FIX,
            lat: deg_to_e7(g.lat_deg),
            lon: deg_to_e7(g.lon_deg),
            alt: mm(g.alt_m),
            eph: 100,
            epv: 100,
            vel: (ground_speed * 100.0).round().min(f64::from(u16::MAX - 1)) as u16,
            cog,
            satellites_visible: 12,
            alt_ellipsoid: mm(g.alt_m),
            h_acc: 0,
            v_acc: 0,
            vel_acc: 0,
            hdg_acc: 0,
            yaw: 0,
        })
    }

    /// VFR_HUD: true airspeed, ground speed, heading, power as throttle, altitude, climb.
    pub fn vfr_hud(&self) -> MavMessage {
        let (_, _, yaw) = self.state.euler_rad();
        MavMessage::VFR_HUD(VFR_HUD_DATA {
            airspeed: self.state.airspeed_m_s() as f32,
            groundspeed: self.state.ground_speed_m_s() as f32,
            alt: self.position().alt_m as f32,
            climb: (-self.state.vel_ned_m_s.z) as f32,
            heading: heading_deg(yaw).round() as i16 % 360,
            throttle: (self.state.power_fraction.clamp(0.0, 1.0) * 100.0).round() as u16,
        })
    }

    /// The landed state the ground station shows.
    pub fn landed_state(&self) -> MavLandedState {
        if self.state.on_ground {
            if self.armed && matches!(self.goal, Goal::Takeoff { .. }) {
                MavLandedState::MAV_LANDED_STATE_TAKEOFF
            } else {
                MavLandedState::MAV_LANDED_STATE_ON_GROUND
            }
        } else if matches!(self.goal, Goal::Land { .. }) {
            MavLandedState::MAV_LANDED_STATE_LANDING
        } else if matches!(self.goal, Goal::Takeoff { .. }) && !self.status.reached {
            MavLandedState::MAV_LANDED_STATE_TAKEOFF
        } else {
            MavLandedState::MAV_LANDED_STATE_IN_AIR
        }
    }

    /// EXTENDED_SYS_STATE: the landed state (no VTOL state).
    pub fn extended_sys_state(&self) -> MavMessage {
        MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
            vtol_state: MavVtolState::MAV_VTOL_STATE_UNDEFINED,
            landed_state: self.landed_state(),
        })
    }

    /// HOME_POSITION.
    pub fn home_position(&self) -> MavMessage {
        let h = self.home;
        MavMessage::HOME_POSITION(HOME_POSITION_DATA {
            latitude: deg_to_e7(h.position.lat_deg),
            longitude: deg_to_e7(h.position.lon_deg),
            altitude: mm(h.position.alt_m),
            x: h.pos_ned_m.x as f32,
            y: h.pos_ned_m.y as f32,
            z: h.pos_ned_m.z as f32,
            q: [1.0, 0.0, 0.0, 0.0],
            approach_x: 0.0,
            approach_y: 0.0,
            approach_z: 0.0,
            time_usec: (self.state.time_s * 1e6).round() as u64,
        })
    }

    /// MISSION_CURRENT: the current item, the number of items after home, the state.
    pub fn mission_current(&self) -> MavMessage {
        let m = self.mission;
        let mission_state = if m.count <= 1 {
            MissionState::MISSION_STATE_NO_MISSION
        } else if m.finished {
            MissionState::MISSION_STATE_COMPLETE
        } else if m.active {
            MissionState::MISSION_STATE_ACTIVE
        } else if m.current_seq <= 1 {
            MissionState::MISSION_STATE_NOT_STARTED
        } else {
            MissionState::MISSION_STATE_PAUSED
        };
        MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
            seq: m.current_seq,
            total: if m.count == 0 { u16::MAX } else { m.count - 1 },
            mission_state,
            mission_mode: if m.active { 1 } else { 2 },
            mission_id: 0,
            fence_id: 0,
            rally_points_id: 0,
        })
    }

    /// NAV_CONTROLLER_OUTPUT: bearing and distance to the goal's target, its altitude error and
    /// the speed error of the speed reference; the SCAS has no roll/pitch references, so the
    /// attitude fields carry the current attitude.
    pub fn nav_controller_output(&self) -> MavMessage {
        let (roll, pitch, yaw) = self.state.euler_rad();
        let target_down = match *self.goal {
            Goal::Hold { position_ned_m, .. } | Goal::GoTo { position_ned_m, .. } => {
                Some(position_ned_m.z)
            }
            Goal::Takeoff { height_m } => {
                Some(self.state.pos_ned_m.z + self.state.height_agl_m - height_m)
            }
            _ => None,
        };
        let alt_error = target_down.map_or(0.0, |d| self.state.pos_ned_m.z - d);
        let bearing = heading_deg(self.status.target_bearing_rad).round() as i16;
        MavMessage::NAV_CONTROLLER_OUTPUT(NAV_CONTROLLER_OUTPUT_DATA {
            nav_roll: roll.to_degrees() as f32,
            nav_pitch: pitch.to_degrees() as f32,
            alt_error: alt_error as f32,
            aspd_error: (self.status.speed_reference_m_s - self.state.ground_speed_m_s()) as f32,
            xtrack_error: 0.0,
            nav_bearing: heading_deg(yaw).round() as i16,
            target_bearing: bearing,
            wp_dist: self.status.distance_to_target_m.round().clamp(0.0, 65535.0) as u16,
        })
    }

    /// SERVO_OUTPUT_RAW: servos 1–6 are A1, B1, Pd, θ0, Pa, δr, each mapped by [`pwm_us`] over
    /// its actuator's position range; 7–16 unused (0).
    pub fn servo_output_raw(&self) -> MavMessage {
        let c = self.state.controls.to_array();
        let ch = |i: usize| {
            let p = &self.actuators.channels[i];
            pwm_us(c[i], p.min_rad, p.max_rad)
        };
        MavMessage::SERVO_OUTPUT_RAW(SERVO_OUTPUT_RAW_DATA {
            time_usec: (self.state.time_s * 1e6).round() as u32,
            port: 0,
            servo1_raw: ch(0),
            servo2_raw: ch(1),
            servo3_raw: ch(2),
            servo4_raw: ch(3),
            servo5_raw: ch(4),
            servo6_raw: ch(5),
            servo7_raw: 0,
            servo8_raw: 0,
            servo9_raw: 0,
            servo10_raw: 0,
            servo11_raw: 0,
            servo12_raw: 0,
            servo13_raw: 0,
            servo14_raw: 0,
            servo15_raw: 0,
            servo16_raw: 0,
        })
    }

    /// NAMED_VALUE_FLOAT `ROTOR_RPM`: the main-rotor speed (rpm).
    pub fn rotor_rpm(&self) -> MavMessage {
        MavMessage::NAMED_VALUE_FLOAT(NAMED_VALUE_FLOAT_DATA {
            time_boot_ms: self.time_boot_ms(),
            value: (self.state.rotor_speed_rad_s() * 60.0 / std::f64::consts::TAU) as f32,
            name: ROTOR_RPM_NAME.into(),
        })
    }

    /// EKF_STATUS_REPORT (ardupilotmega): the flags ArduPilot's EKF reports when every
    /// estimate is good — attitude, horizontal and vertical velocity, relative and absolute
    /// horizontal position, absolute vertical position, height above ground (the ground is flat
    /// and known), and the predicted horizontal positions — with zero variances (perfect
    /// sensors). After a plant fault no estimate is good: no flags, variances 1 (the test
    /// limit).
    pub fn ekf_status_report(&self) -> MavMessage {
        let (flags, variance) = if self.faulted {
            (EkfStatusFlags::empty(), 1.0)
        } else {
            (
                EkfStatusFlags::EKF_ATTITUDE
                    | EkfStatusFlags::EKF_VELOCITY_HORIZ
                    | EkfStatusFlags::EKF_VELOCITY_VERT
                    | EkfStatusFlags::EKF_POS_HORIZ_REL
                    | EkfStatusFlags::EKF_POS_HORIZ_ABS
                    | EkfStatusFlags::EKF_POS_VERT_ABS
                    | EkfStatusFlags::EKF_POS_VERT_AGL
                    | EkfStatusFlags::EKF_PRED_POS_HORIZ_REL
                    | EkfStatusFlags::EKF_PRED_POS_HORIZ_ABS,
                0.0,
            )
        };
        MavMessage::EKF_STATUS_REPORT(EKF_STATUS_REPORT_DATA {
            flags,
            velocity_variance: variance,
            pos_horiz_variance: variance,
            pos_vert_variance: variance,
            compass_variance: variance,
            terrain_alt_variance: variance,
            airspeed_variance: variance,
        })
    }

    /// AHRS (ardupilotmega): the attitude estimator's gyro drift, weights and errors, all zero
    /// for perfect sensors.
    pub fn ahrs(&self) -> MavMessage {
        MavMessage::AHRS(AHRS_DATA {
            omegaIx: 0.0,
            omegaIy: 0.0,
            omegaIz: 0.0,
            accel_weight: 0.0,
            renorm_val: 0.0,
            error_rp: 0.0,
            error_yaw: 0.0,
        })
    }

    /// VIBRATION: none (the accelerometers are perfect) and no clipping.
    pub fn vibration(&self) -> MavMessage {
        MavMessage::VIBRATION(VIBRATION_DATA {
            time_usec: (self.state.time_s * 1e6).round() as u64,
            vibration_x: 0.0,
            vibration_y: 0.0,
            vibration_z: 0.0,
            clipping_0: 0,
            clipping_1: 0,
            clipping_2: 0,
        })
    }

    /// RC_CHANNELS: there is no RC receiver, so no channels (count 0, every channel
    /// UINT16_MAX = unused, RSSI 255 = unknown), as the message defines an absent receiver.
    pub fn rc_channels(&self) -> MavMessage {
        let unused = u16::MAX;
        MavMessage::RC_CHANNELS(RC_CHANNELS_DATA {
            time_boot_ms: self.time_boot_ms(),
            chancount: 0,
            chan1_raw: unused,
            chan2_raw: unused,
            chan3_raw: unused,
            chan4_raw: unused,
            chan5_raw: unused,
            chan6_raw: unused,
            chan7_raw: unused,
            chan8_raw: unused,
            chan9_raw: unused,
            chan10_raw: unused,
            chan11_raw: unused,
            chan12_raw: unused,
            chan13_raw: unused,
            chan14_raw: unused,
            chan15_raw: unused,
            chan16_raw: unused,
            chan17_raw: unused,
            chan18_raw: unused,
            rssi: u8::MAX,
        })
    }

    /// The message of a stream id, if it is one the vehicle streams.
    pub fn build(&self, id: u32) -> Option<MavMessage> {
        Some(match id {
            HEARTBEAT_DATA::ID => self.heartbeat(),
            SYS_STATUS_DATA::ID => self.sys_status(),
            SYSTEM_TIME_DATA::ID => self.system_time(),
            ATTITUDE_DATA::ID => self.attitude(),
            ATTITUDE_QUATERNION_DATA::ID => self.attitude_quaternion(),
            LOCAL_POSITION_NED_DATA::ID => self.local_position_ned(),
            GLOBAL_POSITION_INT_DATA::ID => self.global_position_int(),
            GPS_RAW_INT_DATA::ID => self.gps_raw_int(),
            VFR_HUD_DATA::ID => self.vfr_hud(),
            EXTENDED_SYS_STATE_DATA::ID => self.extended_sys_state(),
            HOME_POSITION_DATA::ID => self.home_position(),
            MISSION_CURRENT_DATA::ID => self.mission_current(),
            NAV_CONTROLLER_OUTPUT_DATA::ID => self.nav_controller_output(),
            SERVO_OUTPUT_RAW_DATA::ID => self.servo_output_raw(),
            NAMED_VALUE_FLOAT_DATA::ID => self.rotor_rpm(),
            EKF_STATUS_REPORT_DATA::ID => self.ekf_status_report(),
            AHRS_DATA::ID => self.ahrs(),
            VIBRATION_DATA::ID => self.vibration(),
            RC_CHANNELS_DATA::ID => self.rc_channels(),
            _ => return None,
        })
    }
}

/// SYS_STATUS `voltage_battery` (mV): the aircraft's 28 V DC bus, which its engine-driven
/// generators hold while the engine runs. A constant: the simulation has no electrical model,
/// so no current or charge is reported (−1) and no battery sensor is present.
pub const SUPPLY_VOLTAGE_MV: u16 = 28_000;

/// Name of the rotor-speed NAMED_VALUE_FLOAT.
pub const ROTOR_RPM_NAME: &str = "ROTOR_RPM";

/// Software version reported in AUTOPILOT_VERSION: this crate's version as
/// major << 24 | minor << 16 | patch << 8 | type (0xFF: release).
fn software_version() -> u32 {
    let part = |s: &str| s.parse::<u32>().unwrap_or(0);
    let major = part(env!("CARGO_PKG_VERSION_MAJOR"));
    let minor = part(env!("CARGO_PKG_VERSION_MINOR"));
    let patch = part(env!("CARGO_PKG_VERSION_PATCH"));
    (major << 24) | (minor << 16) | (patch << 8) | 0xFF
}

/// Text in `flight_custom_version` of AUTOPILOT_VERSION (8 bytes): this is not ArduPilot.
pub const CUSTOM_VERSION_TAG: &[u8; 8] = b"cmpdsitl";
/// `middleware_custom_version` and `os_custom_version` (8 bytes each, where ArduPilot puts the
/// first 8 hex digits of a git hash): there is no middleware or flight OS, so eight ASCII
/// zeros, a zero hash that clients reading the fields as text show without NUL bytes.
pub const NO_HASH: &[u8; 8] = b"00000000";

/// AUTOPILOT_VERSION: the capabilities that work (MAVLink 2, MISSION_INT, COMMAND_INT,
/// SET_POSITION_TARGET_LOCAL_NED / _GLOBAL_INT, C-cast float parameters) and the tag
/// [`CUSTOM_VERSION_TAG`] naming compound-sitl.
pub fn autopilot_version(system_id: u8) -> MavMessage {
    let capabilities = MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MAVLINK2
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_INT
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_COMMAND_INT
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST;
    MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
        capabilities,
        uid: 0x636f_6d70_6f75_6e00 | u64::from(system_id),
        flight_sw_version: software_version(),
        middleware_sw_version: 0,
        os_sw_version: 0,
        board_version: 0,
        vendor_id: 0,
        product_id: 0,
        flight_custom_version: *CUSTOM_VERSION_TAG,
        middleware_custom_version: *NO_HASH,
        os_custom_version: *NO_HASH,
        uid2: [0; 18],
    })
}

/// Bytes of text in one STATUSTEXT.
pub const STATUSTEXT_LEN: usize = 50;

/// A text as STATUSTEXT messages: one (id 0) when it fits in [`STATUSTEXT_LEN`] bytes; longer
/// text in chunks of at most 50 bytes cut at character boundaries, all with `id` (non-zero: the
/// caller's counter, 0 is taken as 1) and `chunk_seq` 0, 1, ..., as the message defines
/// long texts. A NUL ends the last chunk, so a text filling its last chunk exactly is followed
/// by an empty one.
pub fn statustexts(severity: MavSeverity, text: &str, id: u16) -> Vec<MavMessage> {
    let message = |part: &str, id: u16, chunk_seq: u8| {
        MavMessage::STATUSTEXT(STATUSTEXT_DATA {
            severity,
            text: part.into(),
            id,
            chunk_seq,
        })
    };
    if text.len() <= STATUSTEXT_LEN {
        return vec![message(text, 0, 0)];
    }
    let id = id.max(1);
    let mut out = Vec::new();
    let mut rest = text;
    let mut last_len = 0;
    // At most 256 chunks (chunk_seq is a u8): 12 800 bytes; beyond that the text is cut.
    while !rest.is_empty() && out.len() < 256 {
        let mut end = rest.len().min(STATUSTEXT_LEN);
        while !rest.is_char_boundary(end) {
            end -= 1;
        }
        out.push(message(&rest[..end], id, out.len() as u8));
        last_len = end;
        rest = &rest[end..];
    }
    if last_len == STATUSTEXT_LEN && out.len() < 256 {
        out.push(message("", id, out.len() as u8));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pwm_spans_1000_to_2000_over_the_actuator_range() {
        assert_eq!(pwm_us(-0.2, -0.2, 0.3), 1000);
        assert_eq!(pwm_us(0.3, -0.2, 0.3), 2000);
        assert_eq!(pwm_us(0.05, -0.2, 0.3), 1500);
        // beyond the limits: clamped
        assert_eq!(pwm_us(1.0, -0.2, 0.3), 2000);
        assert_eq!(pwm_us(-1.0, -0.2, 0.3), 1000);
    }

    #[test]
    fn custom_modes_round_trip_and_others_are_unknown() {
        for m in FlightMode::ALL {
            assert_eq!(FlightMode::from_custom_mode(m.custom_mode()), Some(m));
        }
        assert_eq!(FlightMode::from_custom_mode(1), None); // ACRO
        assert_eq!(FlightMode::from_custom_mode(13), None); // SPORT
    }

    fn chunks(messages: &[MavMessage]) -> Vec<(u16, u8, String)> {
        messages
            .iter()
            .map(|m| match m {
                MavMessage::STATUSTEXT(s) => {
                    (s.id, s.chunk_seq, s.text.to_str().unwrap_or("").to_string())
                }
                other => panic!("{other:?}"),
            })
            .collect()
    }

    #[test]
    fn long_texts_go_in_chunks_with_one_id() {
        let sev = MavSeverity::MAV_SEVERITY_INFO;
        assert_eq!(
            chunks(&statustexts(sev, "short", 7)),
            vec![(0, 0, "short".to_string())]
        );
        let text: String = (0..120)
            .map(|i| char::from(b'a' + (i % 26) as u8))
            .collect();
        let c = chunks(&statustexts(sev, &text, 7));
        assert_eq!(
            c.iter().map(|c| (c.0, c.1)).collect::<Vec<_>>(),
            vec![(7, 0), (7, 1), (7, 2)]
        );
        assert_eq!(c.iter().map(|c| c.2.as_str()).collect::<String>(), text);
        assert_eq!(c[2].2.len(), 20);
        // exactly two full chunks: an empty third ends the text
        let c = chunks(&statustexts(sev, &text[..100], 0));
        assert_eq!(c.len(), 3);
        assert!(c.iter().all(|c| c.0 == 1));
        assert_eq!(c[2].2, "");
        // never cut inside a character
        let wide = "é".repeat(40);
        let c = chunks(&statustexts(sev, &wide, 2));
        assert_eq!(c[0].2.len(), 50);
        assert_eq!(c.iter().map(|c| c.2.as_str()).collect::<String>(), wide);
    }

    /// A disarmed STABILIZE snapshot of `state` with home `home`.
    fn snapshot<'a>(
        state: &'a VehicleState,
        origin: &'a GeoOrigin,
        home: &'a Home,
        actuators: &'a Actuators,
    ) -> Snapshot<'a> {
        Snapshot {
            state,
            status: &GuidanceStatus::AT_REST,
            goal: &Goal::Idle,
            origin,
            home,
            actuators,
            mode: FlightMode::Stabilize,
            armed: false,
            armable: true,
            faulted: false,
            failures: &[],
            mission: MissionProgress {
                current_seq: 0,
                count: 0,
                active: false,
                finished: false,
            },
            start_unix_us: 0,
        }
    }

    #[test]
    fn si_figures_go_out_in_wire_units() {
        use crate::flight::FlightSystem;
        let mut state = crate::testing::PointMass::new().state();
        state.time_s = 12.3456;
        state.pos_ned_m = Vector3::new(0.0, 0.0, -10.0);
        state.vel_ned_m_s = Vector3::new(1.234, -5.678, 0.5);
        state.ned_from_body = nalgebra::UnitQuaternion::from_euler_angles(
            10f64.to_radians(),
            -5f64.to_radians(),
            271.5f64.to_radians(),
        );
        let origin = GeoOrigin::new(Geodetic {
            lat_deg: 12.3456789,
            lon_deg: -45.6789012,
            alt_m: 123.456,
        });
        let home = Home {
            position: Geodetic {
                alt_m: 100.0,
                ..origin.origin()
            },
            pos_ned_m: Vector3::zeros(),
        };
        let actuators = sim::aircraft::Aircraft::default_aircraft().actuators;
        let snap = snapshot(&state, &origin, &home, &actuators);
        match snap.global_position_int() {
            MavMessage::GLOBAL_POSITION_INT(g) => {
                assert_eq!((g.lat, g.lon), (123_456_789, -456_789_012));
                assert_eq!((g.alt, g.relative_alt), (133_456, 33_456));
                assert_eq!((g.vx, g.vy, g.vz), (123, -568, 50));
                assert_eq!(g.hdg, 27_150);
                assert_eq!(g.time_boot_ms, 12_346);
            }
            m => panic!("{m:?}"),
        }
        match snap.gps_raw_int() {
            MavMessage::GPS_RAW_INT(g) => {
                assert_eq!((g.lat, g.lon, g.alt), (123_456_789, -456_789_012, 133_456));
                assert_eq!((g.vel, g.cog), (581, 28_226));
                assert_eq!(g.time_usec, 12_345_600);
            }
            m => panic!("{m:?}"),
        }
        match snap.vfr_hud() {
            MavMessage::VFR_HUD(h) => {
                assert_eq!(h.heading, 272);
                assert!((h.alt - 133.456).abs() < 1e-4, "{}", h.alt);
                assert_eq!(h.climb, -0.5);
            }
            m => panic!("{m:?}"),
        }
        match snap.attitude() {
            MavMessage::ATTITUDE(a) => {
                assert!((a.roll - 0.174_532_9).abs() < 1e-6, "{}", a.roll);
                assert!((a.pitch + 0.087_266_46).abs() < 1e-6, "{}", a.pitch);
            }
            m => panic!("{m:?}"),
        }
        match snap.home_position() {
            MavMessage::HOME_POSITION(h) => {
                assert_eq!(
                    (h.latitude, h.longitude, h.altitude),
                    (123_456_789, -456_789_012, 100_000)
                );
            }
            m => panic!("{m:?}"),
        }
    }

    #[test]
    fn healthy_ekf_flags_are_ardupilots_plus_height_above_ground() {
        use crate::flight::FlightSystem;
        let state = crate::testing::PointMass::new().state();
        let origin = GeoOrigin::new(Geodetic {
            lat_deg: 0.0,
            lon_deg: 0.0,
            alt_m: 0.0,
        });
        let home = Home {
            position: origin.origin(),
            pos_ned_m: Vector3::zeros(),
        };
        let actuators = sim::aircraft::Aircraft::default_aircraft().actuators;
        let mut snap = snapshot(&state, &origin, &home, &actuators);
        // 831 (0x33f) is what a healthy ArduPilot EKF reports; 64 the height above ground
        match snap.ekf_status_report() {
            MavMessage::EKF_STATUS_REPORT(e) => {
                assert_eq!(e.flags.bits(), 831 | 64);
                assert_eq!(e.pos_horiz_variance, 0.0);
            }
            m => panic!("{m:?}"),
        }
        snap.faulted = true;
        match snap.ekf_status_report() {
            MavMessage::EKF_STATUS_REPORT(e) => assert!(e.flags.is_empty()),
            m => panic!("{m:?}"),
        }
        // every default stream builds
        for (id, _) in crate::streams::DEFAULT_RATES_HZ {
            assert!(snap.build(id).is_some(), "{id}");
        }
    }
}
