//! The scheduling speed: the V of ρ = [V, Ω], the one speed at which the LPV model's tables,
//! the SCAS gains and its trim feed-forward are looked up, in both plants, in the SCAS and in
//! the gain design and its checks. Defined here once; everything else calls
//! [`airspeed_m_s`] (or [`of_state`], [`of_point_trim`]), and the runner hands the plant's
//! [`crate::plant::Schedule`] to the autopilot rather than the autopilot recomputing it.
//!
//! # Definition
//! V is the horizontal component of the air-relative velocity along the heading (the nose's
//! horizontal direction, ψ of the 3-2-1 Euler angles):
//! V = cos ψ · v_air,N + sin ψ · v_air,E (m/s), with v_air the CG velocity relative to the air
//! (steady wind and gust removed) in NED. Negative flies backwards.
//!
//! # Why this one
//! The grid's nodes are level trims, flown north in still air without sideslip: their air
//! velocity is horizontal and along the heading, so V equals the node speed exactly at each
//! node's trim state (tables, gains and the trims they were designed on are unchanged there;
//! the tests hold it to 1e-12 at every default node). Besides, V must be continuous through
//! hover in any wind direction (a step in V is a step in every gain and table) and signed
//! (the grid starts at −10 m/s). V is linear in the air velocity, so it is both. The other
//! candidates and where they part:
//!
//! | state | this V | horizontal speed signed by the nose (the LPV plant's before) | true airspeed | body-x air speed (the SCAS's before) |
//! |---|---|---|---|---|
//! | level trim at V | V | V | \|V\| | V cos θ (67.91 at 68 m/s, θ = 3.0°) |
//! | 10° climb, 68 m/s true, θ = 3.0° | 66.97 | 66.97 | 68 | 68 cos(10° − θ) = 67.49 |
//! | hover, 5 m/s air from the side | 0 | ±5, the sign of the forward component: a 10 m/s step as it changes | 5 | 0 |
//! | hover, climbing 2 m/s | 0 | 0 | 2 | 2 sin θ |
//!
//! (The 10° climb at 68 m/s is beyond the power available; it is a figure for scale.) The
//! true airspeed would track a climb (1.5 % faster than this V in a 10° climb at 68 m/s), but no signed speed can both equal it in forward climbs and be continuous: at a
//! vertical climb of w it would have to be +w just forward of vertical and −w just aft of it,
//! and the 2 m/s-forward tables flown in a vertical 2 m/s climb had the collective doublet's
//! heave 12 % off instead of 4 %. Signing the horizontal speed by the nose steps by twice the
//! wind in a hover with wind from the side. The body-x air speed misses the nodes by the trim
//! pitch (cos θ) and mixes the vertical speed in through θ. The heading component of the
//! horizontal air speed is the only one of them with all three properties; a climb or a
//! descent keeps the tables of its horizontal speed, as a trim condition's airspeed
//! ([`crate::trim::TrimCondition`]) is its horizontal speed too.
//!
//! # What it is not
//! Ω, the other half of ρ, is each plant's: the nonlinear plant's rotor-speed state, the LPV
//! plant's environment reference or else the governor's schedule (it has no rotor-speed
//! state). The governor's schedule ([`crate::drivetrain::Drivetrain::reference_rad_s`]) is
//! the aircraft's air-data law, read at the true airspeed by the governor in both plants; it
//! equals the schedule at V at every level node, and in a 10° climb at 68 m/s it asks
//! 270.3 rpm where V would ask 271.6 rpm (0.5 %, inside the grid's two rotor speeds).

use crate::plant::Environment;
use crate::point_state::PointState;
use crate::rigid_body::RigidBodyState;
use crate::rigid_body::ned_from_body_euler;
use nalgebra::{UnitQuaternion, Vector3};

/// The scheduling speed V (m/s) of an attitude (rotates body vectors into NED) and the air
/// velocity in body axes (m/s): see the module documentation.
pub fn airspeed_m_s(ned_from_body: &UnitQuaternion<f64>, air_vel_body_m_s: &Vector3<f64>) -> f64 {
    let air_ned = ned_from_body * air_vel_body_m_s;
    let (_, _, heading) = ned_from_body.euler_angles();
    let (sin, cos) = heading.sin_cos();
    cos * air_ned.x + sin * air_ned.y
}

/// The scheduling speed V (m/s) of a rigid-body state in an environment (its steady wind and
/// gust removed).
pub fn of_state(rb: &RigidBodyState, env: &Environment) -> f64 {
    airspeed_m_s(&rb.ned_from_body, &(rb.vel_body - env.wind_body(rb)))
}

/// The scheduling speed V (m/s) of a point model's trim state in still air, the 9 states
/// [u, v, w (m/s, body), p, q, r (rad/s), φ, θ, ψ (rad)] of [`crate::lpv::STATES`].
pub fn of_point_trim(x0: &[f64]) -> f64 {
    let z = PointState::from_slice(x0);
    let att = ned_from_body_euler(z.roll_rad, z.pitch_rad, z.yaw_rad);
    airspeed_m_s(&att, &z.velocity())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aircraft::Aircraft;
    use crate::grid::DEFAULT_AIRSPEEDS_M_S;
    use crate::nonlinear::NonlinearPlant;
    use crate::plant::Plant;
    use crate::trim::{TrimCondition, trim};

    fn flying(
        roll: f64,
        pitch: f64,
        heading: f64,
        vel_ned: Vector3<f64>,
    ) -> (RigidBodyState, Environment) {
        let att = ned_from_body_euler(roll, pitch, heading);
        let rb = RigidBodyState {
            ned_from_body: att,
            vel_body: att.inverse_transform_vector(&vel_ned),
            ..Default::default()
        };
        (rb, Environment::free_air())
    }

    #[test]
    fn equals_the_node_speed_at_level_node_trims() {
        let plant = NonlinearPlant::new(Aircraft::default_aircraft());
        // The default grid's first (backwards), hover, a mid and its last node.
        for v in [
            DEFAULT_AIRSPEEDS_M_S[0],
            0.0,
            30.0,
            DEFAULT_AIRSPEEDS_M_S[22],
        ] {
            let t = trim(&plant, &TrimCondition::level(v), None).unwrap();
            let rb = plant.rigid_body(&t.state);
            let env = Environment::free_air();
            assert!((of_state(&rb, &env) - v).abs() < 1e-12, "at {v} m/s");
            // The plant's own schedule is this speed.
            let s = plant.schedule(&t.state, &env);
            assert!((s.airspeed_m_s - v).abs() < 1e-12, "plant at {v} m/s");
        }
    }

    #[test]
    fn continuous_through_hover_in_crosswind_and_negative_backwards() {
        // Heading north in 5 m/s of wind from the east, the ground speed north swept through
        // hover: V follows the northward air speed, without the ±5 m/s step of a signed
        // horizontal speed.
        let att = ned_from_body_euler(0.05, 0.02, 0.0);
        let mut last: Option<f64> = None;
        for k in -20..=20 {
            let north = f64::from(k) * 0.05;
            let air_ned = Vector3::new(north, -5.0, 0.0);
            let v = airspeed_m_s(&att, &att.inverse_transform_vector(&air_ned));
            assert!((v - north).abs() < 1e-12, "{v} at {north}");
            if let Some(prev) = last {
                assert!((v - prev).abs() < 0.05 + 1e-12, "step at {north}");
            }
            last = Some(v);
        }
        // Backwards at 8 m/s heading east, in still air: −8.
        let (rb, env) = flying(
            0.0,
            0.1,
            std::f64::consts::FRAC_PI_2,
            Vector3::new(0.0, -8.0, 0.0),
        );
        assert!((of_state(&rb, &env) + 8.0).abs() < 1e-12);
    }

    #[test]
    fn climb_keeps_the_horizontal_speed_and_wind_is_removed() {
        // 10° climb at 68 m/s true airspeed, heading 30°, pitched 5.5° nose up, in a 10 m/s
        // wind from the north: V is 68 cos 10° = 66.967 m/s.
        let gamma = 10f64.to_radians();
        let psi = 30f64.to_radians();
        let air = Vector3::new(
            68.0 * gamma.cos() * psi.cos(),
            68.0 * gamma.cos() * psi.sin(),
            -68.0 * gamma.sin(),
        );
        let wind = Vector3::new(-10.0, 0.0, 0.0);
        let (rb, mut env) = flying(0.1, 5.5f64.to_radians(), psi, air + wind);
        env.wind_ned = wind;
        let v = of_state(&rb, &env);
        assert!((v - 66.966_927_2).abs() < 1e-6, "{v}");
        // The point-model form of the same still-air state gives the same speed.
        let (phi, theta, heading) = rb.ned_from_body.euler_angles();
        let body = rb.ned_from_body.inverse_transform_vector(&air);
        let x0 = [body.x, body.y, body.z, 0.0, 0.0, 0.0, phi, theta, heading];
        assert!((of_point_trim(&x0) - v).abs() < 1e-12);
    }
}
