//! The nine body states of a point model (the LPV model's, the stitching terms', the gain
//! design's), typed: z = [u, v, w, p, q, r, φ, θ, ψ], convertible to and from the
//! `SVector<f64, 9>` the tables hold.

use crate::lpv::STATES;
use crate::rigid_body::{RigidBodyState, ned_from_body_euler};
use nalgebra::{SVector, Vector3};
use std::ops::Range;

/// A point model's body states.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PointState {
    /// Air-relative velocity along the body axes x, y, z (m/s).
    pub u_m_s: f64,
    pub v_m_s: f64,
    pub w_m_s: f64,
    /// Body rates about x, y, z (rad/s).
    pub p_rad_s: f64,
    pub q_rad_s: f64,
    pub r_rad_s: f64,
    /// Euler angles, yaw–pitch–roll order, of the body in NED (rad).
    pub roll_rad: f64,
    pub pitch_rad: f64,
    pub yaw_rad: f64,
}

impl PointState {
    /// Index of u in the point states; the velocity is [u, v, w].
    pub const U: usize = 0;
    /// Index of v.
    pub const V: usize = 1;
    /// Index of w.
    pub const W: usize = 2;
    /// Index of p; the rates are [p, q, r].
    pub const P: usize = 3;
    /// Index of q.
    pub const Q: usize = 4;
    /// Index of r.
    pub const R: usize = 5;
    /// Index of φ; the Euler angles are [φ, θ, ψ].
    pub const ROLL: usize = 6;
    /// Index of θ.
    pub const PITCH: usize = 7;
    /// Index of ψ.
    pub const YAW: usize = 8;
    /// The velocity's entries.
    pub const VELOCITY: Range<usize> = Self::U..Self::W + 1;
    /// The rates' entries.
    pub const RATES: Range<usize> = Self::P..Self::R + 1;
    /// The Euler angles' entries.
    pub const ATTITUDE: Range<usize> = Self::ROLL..Self::YAW + 1;

    /// The first nine entries of `z` (panics when it has fewer).
    pub fn from_slice(z: &[f64]) -> Self {
        Self::from(SVector::<f64, STATES>::from_column_slice(&z[..STATES]))
    }

    /// The air-relative body velocity [u, v, w] (m/s).
    pub fn velocity(&self) -> Vector3<f64> {
        Vector3::new(self.u_m_s, self.v_m_s, self.w_m_s)
    }

    /// The body rates [p, q, r] (rad/s).
    pub fn rates(&self) -> Vector3<f64> {
        Vector3::new(self.p_rad_s, self.q_rad_s, self.r_rad_s)
    }

    /// The point states of a rigid body in still air (its body velocity is air-relative).
    pub fn of_rigid_body(rb: &RigidBodyState) -> Self {
        let (roll_rad, pitch_rad, yaw_rad) = rb.euler_rad();
        let (v, w) = (rb.vel_body, rb.omega_body);
        Self {
            u_m_s: v.x,
            v_m_s: v.y,
            w_m_s: v.z,
            p_rad_s: w.x,
            q_rad_s: w.y,
            r_rad_s: w.z,
            roll_rad,
            pitch_rad,
            yaw_rad,
        }
    }

    /// Sets the velocity, rates and attitude of `rb` to these (its position is kept).
    pub fn apply_to(&self, rb: &mut RigidBodyState) {
        rb.vel_body = self.velocity();
        rb.omega_body = self.rates();
        rb.ned_from_body = ned_from_body_euler(self.roll_rad, self.pitch_rad, self.yaw_rad);
    }

    /// The Euler angles' rates [φ̇, θ̇, ψ̇] (rad/s) of the body rates at this attitude.
    pub fn euler_rates(&self) -> [f64; 3] {
        crate::linearize::euler_rates(
            self.p_rad_s,
            self.q_rad_s,
            self.r_rad_s,
            self.roll_rad,
            self.pitch_rad,
        )
    }
}

impl From<SVector<f64, STATES>> for PointState {
    fn from(z: SVector<f64, STATES>) -> Self {
        Self {
            u_m_s: z[Self::U],
            v_m_s: z[Self::V],
            w_m_s: z[Self::W],
            p_rad_s: z[Self::P],
            q_rad_s: z[Self::Q],
            r_rad_s: z[Self::R],
            roll_rad: z[Self::ROLL],
            pitch_rad: z[Self::PITCH],
            yaw_rad: z[Self::YAW],
        }
    }
}

impl From<PointState> for SVector<f64, STATES> {
    fn from(s: PointState) -> Self {
        SVector::from([
            s.u_m_s,
            s.v_m_s,
            s.w_m_s,
            s.p_rad_s,
            s.q_rad_s,
            s.r_rad_s,
            s.roll_rad,
            s.pitch_rad,
            s.yaw_rad,
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_names_address_the_entries_and_the_vector_round_trips() {
        let z = SVector::<f64, STATES>::from_fn(|i, _| 10.0 + i as f64);
        let s = PointState::from(z);
        assert_eq!(s.velocity(), Vector3::new(10.0, 11.0, 12.0));
        assert_eq!(s.rates(), Vector3::new(13.0, 14.0, 15.0));
        assert_eq!(
            (s.roll_rad, s.pitch_rad, s.yaw_rad),
            (
                z[PointState::ROLL],
                z[PointState::PITCH],
                z[PointState::YAW]
            )
        );
        assert_eq!(z.rows(PointState::VELOCITY.start, 3), s.velocity());
        assert_eq!(z.rows(PointState::RATES.start, 3), s.rates());
        assert_eq!(SVector::from(s), z);
        let longer: Vec<f64> = (0..12).map(|i| i as f64).collect();
        assert_eq!(PointState::from_slice(&longer).yaw_rad, 8.0);
    }

    #[test]
    fn a_rigid_body_round_trips_through_its_point_states() {
        let rb = RigidBodyState {
            pos_ned: Vector3::new(1.0, 2.0, -3.0),
            vel_body: Vector3::new(20.0, -1.0, 2.0),
            omega_body: Vector3::new(0.1, -0.2, 0.05),
            ned_from_body: ned_from_body_euler(0.3, -0.1, 2.0),
        };
        let z = PointState::of_rigid_body(&rb);
        assert_eq!((z.u_m_s, z.q_rad_s), (20.0, -0.2));
        assert!((z.roll_rad - 0.3).abs() < 1e-12 && (z.yaw_rad - 2.0).abs() < 1e-12);
        let mut back = RigidBodyState::default();
        z.apply_to(&mut back);
        assert_eq!(
            (back.vel_body, back.omega_body),
            (rb.vel_body, rb.omega_body)
        );
        assert!(back.ned_from_body.angle_to(&rb.ned_from_body) < 1e-12);
        assert_eq!(back.pos_ned, Vector3::zeros());
        // Level, rolling only: φ̇ = p.
        let rolling = PointState {
            p_rad_s: 0.4,
            ..Default::default()
        };
        assert_eq!(rolling.euler_rates(), [0.4, 0.0, 0.0]);
    }
}
