//! Flat-earth six-degree-of-freedom rigid body: mass properties, state, kinematics and the
//! Newton–Euler equations with the full inertia tensor (including Ixz).
//!
//! Body axes are FRD (x forward, y right, z down), earth axes NED. Attitude is the unit
//! quaternion `ned_from_body`; Euler angles (3-2-1: yaw ψ, pitch θ, roll φ) are derived from it
//! and never integrated, so there is no singularity at θ = ±90°. Equations: Etkin & Reid,
//! *Dynamics of Flight*, ch. 4; Stevens, Lewis & Johnson, *Aircraft Control and Simulation*,
//! §1.4 (quaternion kinematics).

use crate::validate::{self, ConfigError};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use serde::Deserialize;
use std::ops::Range;

/// Standard gravity (m/s²), ISO 80000-3.
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

/// Number of rigid-body states in the flat state vector: [`POSITION`], [`VELOCITY`],
/// [`QUATERNION`], [`RATES`], the first states of every plant's state.
pub const RIGID_BODY_STATES: usize = 13;
/// NED position of the CG (m).
pub const POSITION: Range<usize> = 0..3;
/// Body-axis velocity of the CG (m/s).
pub const VELOCITY: Range<usize> = 3..6;
/// Attitude quaternion `ned_from_body`, w, i, j, k.
pub const QUATERNION: Range<usize> = 6..10;
/// Body rates p, q, r (rad/s).
pub const RATES: Range<usize> = 10..RIGID_BODY_STATES;

/// Mass properties as written in the aircraft file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMass {
    pub mass_kg: f64,
    pub ixx_kg_m2: f64,
    pub iyy_kg_m2: f64,
    pub izz_kg_m2: f64,
    /// Product of inertia ∫xz dm in body axes (positive when mass forward lies low).
    pub ixz_kg_m2: f64,
}

/// Validated mass properties of one rigid body: in an aircraft file, the airframe without the
/// lifting rotors' blades (see `Aircraft::mass`).
#[derive(Debug, Clone, PartialEq)]
pub struct MassProperties {
    pub mass_kg: f64,
    /// Inertia tensor about the CG in body axes (kg m²).
    pub inertia_body: Matrix3<f64>,
}

impl MassProperties {
    pub fn from_raw(section: &str, raw: &RawMass) -> Result<Self, ConfigError> {
        let k = |n: &str| validate::key(section, n);
        let m = validate::positive(&k("mass_kg"), raw.mass_kg, 1e6)?;
        let ixx = validate::positive(&k("ixx_kg_m2"), raw.ixx_kg_m2, 1e8)?;
        let iyy = validate::positive(&k("iyy_kg_m2"), raw.iyy_kg_m2, 1e8)?;
        let izz = validate::positive(&k("izz_kg_m2"), raw.izz_kg_m2, 1e8)?;
        // Positive definiteness of the xz block bounds |Ixz|.
        let bound = (ixx * izz).sqrt();
        let ixz = validate::in_range(&k("ixz_kg_m2"), raw.ixz_kg_m2, -bound, bound)?;
        Ok(Self::new(m, ixx, iyy, izz, ixz))
    }

    /// Mass properties from the principal body-axis values and Ixz.
    pub fn new(mass_kg: f64, ixx: f64, iyy: f64, izz: f64, ixz: f64) -> Self {
        Self {
            mass_kg,
            inertia_body: Matrix3::new(ixx, 0.0, -ixz, 0.0, iyy, 0.0, -ixz, 0.0, izz),
        }
    }
}

/// The rigid-body part of the plant state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBodyState {
    /// CG position, NED from the origin (m).
    pub pos_ned: Vector3<f64>,
    /// CG velocity relative to the earth, body axes (m/s): u, v, w.
    pub vel_body: Vector3<f64>,
    /// Attitude: rotates body vectors into NED.
    pub ned_from_body: UnitQuaternion<f64>,
    /// Angular velocity relative to the earth, body axes (rad/s): p, q, r.
    pub omega_body: Vector3<f64>,
}

impl Default for RigidBodyState {
    fn default() -> Self {
        Self {
            pos_ned: Vector3::zeros(),
            vel_body: Vector3::zeros(),
            ned_from_body: UnitQuaternion::identity(),
            omega_body: Vector3::zeros(),
        }
    }
}

impl RigidBodyState {
    /// Reads 13 values: position (3), velocity (3), quaternion w, i, j, k (4), rates (3).
    /// The quaternion is renormalised (integration lets its norm drift slightly).
    pub fn from_slice(x: &[f64]) -> Self {
        Self {
            pos_ned: Vector3::from_column_slice(&x[POSITION]),
            vel_body: Vector3::from_column_slice(&x[VELOCITY]),
            ned_from_body: UnitQuaternion::from_quaternion(raw_quaternion(x)),
            omega_body: Vector3::from_column_slice(&x[RATES]),
        }
    }

    /// Writes the 13 values in the order of [`RigidBodyState::from_slice`].
    pub fn write(&self, x: &mut [f64]) {
        x[POSITION].copy_from_slice(self.pos_ned.as_slice());
        x[VELOCITY].copy_from_slice(self.vel_body.as_slice());
        write_quaternion(self.ned_from_body.quaternion(), x);
        x[RATES].copy_from_slice(self.omega_body.as_slice());
    }

    /// Euler angles (roll φ, pitch θ, yaw ψ) in radians, 3-2-1 sequence.
    pub fn euler_rad(&self) -> (f64, f64, f64) {
        self.ned_from_body.euler_angles()
    }

    /// CG velocity in NED (m/s).
    pub fn vel_ned(&self) -> Vector3<f64> {
        self.ned_from_body * self.vel_body
    }

    /// Gravity acceleration in body axes (m/s²).
    pub fn gravity_body(&self, g_m_s2: f64) -> Vector3<f64> {
        self.ned_from_body
            .inverse_transform_vector(&Vector3::new(0.0, 0.0, g_m_s2))
    }
}

/// Attitude quaternion from Euler angles (3-2-1).
pub fn ned_from_body_euler(roll_rad: f64, pitch_rad: f64, yaw_rad: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(roll_rad, pitch_rad, yaw_rad)
}

/// Gain of the constraint term that pulls the quaternion norm back to 1 (1/s). It acts only on
/// the norm error, so it changes nothing when the norm is exact.
const QUATERNION_NORM_GAIN_PER_S: f64 = 1.0;

/// The raw (unnormalised) quaternion w, i, j, k of a state's [`QUATERNION`] entries.
fn raw_quaternion(x: &[f64]) -> Quaternion<f64> {
    let [w, i, j, k] = [0, 1, 2, 3].map(|n| x[QUATERNION.start + n]);
    Quaternion::new(w, i, j, k)
}

/// Writes `q` as w, i, j, k into a state's [`QUATERNION`] entries.
fn write_quaternion(q: &Quaternion<f64>, x: &mut [f64]) {
    x[QUATERNION].copy_from_slice(&[q.w, q.i, q.j, q.k]);
}

/// Writes the kinematic derivatives into `dx[POSITION]` and `dx[QUATERNION]`, reading the raw
/// (unnormalised) quaternion from `x`.
pub fn kinematics(x: &[f64], rb: &RigidBodyState, dx: &mut [f64]) {
    let vel_ned = rb.vel_ned();
    dx[POSITION].copy_from_slice(vel_ned.as_slice());
    let q = raw_quaternion(x);
    let w = Quaternion::new(0.0, rb.omega_body.x, rb.omega_body.y, rb.omega_body.z);
    let norm_err = 1.0 - q.norm_squared();
    let qd = q * w * 0.5 + q * (QUATERNION_NORM_GAIN_PER_S * norm_err);
    write_quaternion(&qd, dx);
}

/// Writes the body accelerations u̇, v̇, ẇ (m/s²) and ṗ, q̇, ṙ (rad/s²) into `dx[VELOCITY]` and
/// `dx[RATES]`.
pub fn write_accelerations(v_dot: &Vector3<f64>, w_dot: &Vector3<f64>, dx: &mut [f64]) {
    dx[VELOCITY].copy_from_slice(v_dot.as_slice());
    dx[RATES].copy_from_slice(w_dot.as_slice());
}

/// Newton–Euler: returns (u̇v̇ẇ, ṗq̇ṙ) in body axes for a total force (gravity included) and a
/// moment about the CG, both in body axes.
pub fn dynamics(
    mass: &MassProperties,
    rb: &RigidBodyState,
    force_body: &Vector3<f64>,
    moment_body: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let w = rb.omega_body;
    let v_dot = force_body / mass.mass_kg - w.cross(&rb.vel_body);
    let j = &mass.inertia_body;
    let rhs = moment_body - w.cross(&(j * w));
    let w_dot = j.lu().solve(&rhs).unwrap_or_else(Vector3::zeros);
    (v_dot, w_dot)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn rk4(mass: &MassProperties, x: &mut [f64; 13], dt: f64, force_ned: Vector3<f64>) {
        let f = |x: &[f64; 13]| {
            let rb = RigidBodyState::from_slice(x);
            let mut dx = [0.0; 13];
            kinematics(x, &rb, &mut dx);
            let force_body = rb.ned_from_body.inverse_transform_vector(&force_ned);
            let (vd, wd) = dynamics(mass, &rb, &force_body, &Vector3::zeros());
            write_accelerations(&vd, &wd, &mut dx);
            dx
        };
        let add = |a: &[f64; 13], b: &[f64; 13], h: f64| {
            let mut o = *a;
            for i in 0..13 {
                o[i] += h * b[i];
            }
            o
        };
        let k1 = f(x);
        let k2 = f(&add(x, &k1, dt / 2.0));
        let k3 = f(&add(x, &k2, dt / 2.0));
        let k4 = f(&add(x, &k3, dt));
        for i in 0..13 {
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }

    fn x3_mass() -> MassProperties {
        MassProperties::new(5200.0, 5000.0, 18000.0, 16000.0, 2000.0)
    }

    #[test]
    fn free_fall_matches_closed_form() {
        let mass = x3_mass();
        let mut x = [0.0; 13];
        let rb = RigidBodyState {
            ned_from_body: ned_from_body_euler(0.3, -0.2, 1.0),
            vel_body: Vector3::new(10.0, 0.0, 0.0),
            ..Default::default()
        };
        rb.write(&mut x);
        let v0_ned = rb.vel_ned();
        let g = STANDARD_GRAVITY_M_S2;
        for _ in 0..1000 {
            rk4(
                &mass,
                &mut x,
                0.002,
                Vector3::new(0.0, 0.0, mass.mass_kg * g),
            );
        }
        let rb = RigidBodyState::from_slice(&x);
        let t = 2.0;
        assert_relative_eq!(rb.pos_ned.z, v0_ned.z * t + 0.5 * g * t * t, epsilon = 1e-6);
        assert_relative_eq!(rb.pos_ned.x, v0_ned.x * t, epsilon = 1e-6);
        assert_relative_eq!(rb.vel_ned().z, v0_ned.z + g * t, epsilon = 1e-8);
    }

    #[test]
    fn torque_free_rotation_conserves_momentum_and_energy() {
        let mass = x3_mass();
        let mut x = [0.0; 13];
        let rb = RigidBodyState {
            omega_body: Vector3::new(0.5, 0.2, -0.4),
            ..Default::default()
        };
        rb.write(&mut x);
        let j = mass.inertia_body;
        let h0 = rb.ned_from_body * (j * rb.omega_body);
        let e0 = 0.5 * rb.omega_body.dot(&(j * rb.omega_body));
        for _ in 0..5000 {
            rk4(&mass, &mut x, 0.002, Vector3::zeros());
        }
        let rb = RigidBodyState::from_slice(&x);
        let h1 = rb.ned_from_body * (j * rb.omega_body);
        let e1 = 0.5 * rb.omega_body.dot(&(j * rb.omega_body));
        assert_relative_eq!(h0, h1, max_relative = 1e-7);
        assert_relative_eq!(e0, e1, max_relative = 1e-7);
        // The motion really is non-trivial (Ixz couples p and r).
        assert!((rb.omega_body - Vector3::new(0.5, 0.2, -0.4)).norm() > 0.05);
    }

    #[test]
    fn bad_mass_properties_are_refused() {
        let raw = RawMass {
            mass_kg: 5200.0,
            ixx_kg_m2: 5000.0,
            iyy_kg_m2: 1.0,
            izz_kg_m2: 16000.0,
            ixz_kg_m2: 1e5,
        };
        let e = MassProperties::from_raw("mass", &raw).unwrap_err();
        assert_eq!(e.key(), Some("mass.ixz_kg_m2"));
        let raw = RawMass {
            mass_kg: f64::NAN,
            ..raw
        };
        assert_eq!(
            MassProperties::from_raw("mass", &raw).unwrap_err().key(),
            Some("mass.mass_kg")
        );
    }

    proptest! {
        #[test]
        fn euler_quaternion_round_trip(roll in -3.1f64..3.1, pitch in -1.5f64..1.5, yaw in -3.1f64..3.1) {
            let q = ned_from_body_euler(roll, pitch, yaw);
            let rb = RigidBodyState { ned_from_body: q, ..Default::default() };
            let (r2, p2, y2) = rb.euler_rad();
            prop_assert!((r2 - roll).abs() < 1e-9 && (p2 - pitch).abs() < 1e-9 && (y2 - yaw).abs() < 1e-9);
        }

        #[test]
        fn body_ned_round_trip(roll in -3.1f64..3.1, pitch in -1.5f64..1.5, yaw in -3.1f64..3.1,
                               vx in -100f64..100.0, vy in -100f64..100.0, vz in -100f64..100.0) {
            let q = ned_from_body_euler(roll, pitch, yaw);
            let v = Vector3::new(vx, vy, vz);
            let back = q.inverse_transform_vector(&(q * v));
            prop_assert!((back - v).norm() < 1e-9);
            // Slice round trip.
            let rb = RigidBodyState { ned_from_body: q, vel_body: v, ..Default::default() };
            let mut x = [0.0; 13];
            rb.write(&mut x);
            let rb2 = RigidBodyState::from_slice(&x);
            prop_assert!((rb2.vel_ned() - rb.vel_ned()).norm() < 1e-9);
        }

        #[test]
        fn gravity_in_body_for_pitch(pitch in -1.5f64..1.5) {
            let rb = RigidBodyState { ned_from_body: ned_from_body_euler(0.0, pitch, 0.0), ..Default::default() };
            let g = rb.gravity_body(1.0);
            prop_assert!((g.x + pitch.sin()).abs() < 1e-12 && (g.z - pitch.cos()).abs() < 1e-12);
        }
    }
}
