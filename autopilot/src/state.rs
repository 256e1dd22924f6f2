//! What the autopilot and the vehicle protocol know of the aircraft at one instant: the
//! measured state (perfect sensors: the plant's own state, read by the run loop).

use nalgebra::{UnitQuaternion, Vector3};
use sim::controls::Controls;
use sim::plant::Schedule;

/// The aircraft's state as the autopilot and the telemetry see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleState {
    /// Simulation time (s).
    pub time_s: f64,
    /// Position of the aircraft's reference point, NED from the run's origin (m): the CG
    /// lowered by its height above the gear contacts at rest, so that z = 0 is the aircraft
    /// standing on the ground at the origin (the ground plane is z = 0).
    pub pos_ned_m: Vector3<f64>,
    /// CG velocity relative to the earth, NED (m/s).
    pub vel_ned_m_s: Vector3<f64>,
    /// Velocity relative to the air mass, body axes (m/s): u, v, w airspeed components.
    pub air_vel_body_m_s: Vector3<f64>,
    /// Attitude: rotates body vectors into NED.
    pub ned_from_body: UnitQuaternion<f64>,
    /// Angular velocity, body axes (rad/s): p, q, r.
    pub omega_body_rad_s: Vector3<f64>,
    /// The plant's scheduling parameters ρ = [V, Ω] ([`sim::plant::Plant::schedule`]): V the
    /// scheduling speed of [`sim::schedule`] (m/s), Ω the main-rotor speed (rad/s). The gains
    /// and trims are looked up here, never at a speed recomputed from the other fields.
    pub schedule: Schedule,
    /// Engine shaft power as a fraction of the installed maximum (1); 0 on a plant without an
    /// engine model (the LPV model).
    pub power_fraction: f64,
    /// Height of the lowest landing-gear contact point above the ground plane (m): 0 at rest,
    /// negative while the gear is compressed.
    pub height_agl_m: f64,
    /// Whether any landing-gear leg carries load.
    pub on_ground: bool,
    /// Actuator positions: the controls actually applied (rad).
    pub controls: Controls,
}

impl VehicleState {
    /// Euler angles (roll φ, pitch θ, yaw ψ), 3-2-1 sequence (rad).
    pub fn euler_rad(&self) -> (f64, f64, f64) {
        self.ned_from_body.euler_angles()
    }

    /// True airspeed (m/s).
    pub fn airspeed_m_s(&self) -> f64 {
        self.air_vel_body_m_s.norm()
    }

    /// Main-rotor speed (rad/s), the Ω of the schedule.
    pub fn rotor_speed_rad_s(&self) -> f64 {
        self.schedule.rotor_speed_rad_s
    }

    /// Horizontal ground speed (m/s).
    pub fn ground_speed_m_s(&self) -> f64 {
        self.vel_ned_m_s.xy().norm()
    }

    /// Ground velocity in the heading frame (m/s): forward along the heading, right of it, and
    /// the climb rate (positive up).
    pub fn heading_frame_velocity_m_s(&self) -> Vector3<f64> {
        let (_, _, psi) = self.euler_rad();
        let (s, c) = psi.sin_cos();
        let v = self.vel_ned_m_s;
        Vector3::new(c * v.x + s * v.y, -s * v.x + c * v.y, -v.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::rigid_body::ned_from_body_euler;

    #[test]
    fn heading_frame_velocity_rotates_by_the_heading() {
        let state = VehicleState {
            time_s: 0.0,
            pos_ned_m: Vector3::zeros(),
            // flying east and climbing at 2 m/s
            vel_ned_m_s: Vector3::new(0.0, 10.0, -2.0),
            air_vel_body_m_s: Vector3::new(10.0, 0.0, 0.0),
            ned_from_body: ned_from_body_euler(0.0, 0.0, std::f64::consts::FRAC_PI_2),
            omega_body_rad_s: Vector3::zeros(),
            schedule: Schedule {
                airspeed_m_s: 10.0,
                rotor_speed_rad_s: 30.0,
            },
            power_fraction: 0.5,
            height_agl_m: 10.0,
            on_ground: false,
            controls: Controls::default(),
        };
        let v = state.heading_frame_velocity_m_s();
        assert!((v.x - 10.0).abs() < 1e-12, "forward {}", v.x);
        assert!(v.y.abs() < 1e-12, "lateral {}", v.y);
        assert!((v.z - 2.0).abs() < 1e-12, "climb {}", v.z);
        assert!((state.ground_speed_m_s() - 10.0).abs() < 1e-12);
    }
}
