//! Main (lifting) rotors: individual rigid flapping blades with blade-element aerodynamics and
//! Pitt–Peters dynamic inflow.
//!
//! Every blade is its own rigid body hinged at `hinge_offset_m` from the shaft, with an optional
//! flap spring; its flap equation is the exact moment balance about the hinge of the
//! aerodynamic loads, gravity and the inertial loads of the blade's absolute acceleration
//! (hub acceleration, body angular rate and acceleration, rotation, Coriolis and flap motion),
//! integrated over a uniform mass distribution outboard of the hinge. Because the body's linear
//! and angular accelerations enter the flap equation and the blades' flap accelerations enter
//! the body equations, the rotor does not return accelerations: it returns, per blade, the flap
//! acceleration as an affine function of the body acceleration, and the plant solves the coupled
//! system exactly (see `plant`).
//!
//! # Frames and conventions
//! - Hub frame: FRD body axes rotated by the shaft tilt (forward tilt leans the thrust forward);
//!   z_h points down along the shaft, thrust acts along −z_h.
//! - Azimuth ψ of a blade is measured from the downstream (aft, −x_h) position in the direction
//!   of rotation, for either rotation sense (`rotation = "ccw_from_above"` as US/UK rotors,
//!   `"cw_from_above"` as French ones), so ψ = 90° is always the advancing side.
//! - Flap β is positive up (towards −z_h). Blade pitch at radius r:
//!   θ = θ0 + θtw·r/R − s·A1 cos ψ − B1 sin ψ with s = +1 (ccw) or −1 (cw). This is the pilot's
//!   convention: positive B1 (forward stick) tilts the disc forward, positive A1 (right stick)
//!   tilts it right, whichever way the rotor turns. θ0 is the collective at the shaft centre.
//! - Element air velocity: hub velocity relative to the air + ω × r + blade rotation + flap
//!   motion − induced velocity k·λi ΩR along z_h, k the ground-effect factor of
//!   [`crate::vortex_ring::ground_effect_factor`] (1 far from the ground). UT and UP are its components along the
//!   direction of motion and the blade normal; α = θ − atan2(UP, UT) over the full circle
//!   (reverse flow included), Mach from the element's resultant speed.
//!
//! Sources: Padfield, *Helicopter Flight Dynamics* (2nd ed.), ch. 3 (blade element, flap
//! dynamics, Lock number, flap frequency ratio); Johnson, *Rotorcraft Aeromechanics*, ch. 5;
//! Leishman, *Principles of Helicopter Aerodynamics*, ch. 3 (Prandtl tip loss B ≈ 0.97);
//! Rutherford (1997) for the individual-blade formulation the paper cites.

pub mod inflow;
#[cfg(test)]
mod tests;

use crate::aerofoil::Aerofoil;
use crate::blade_element::{self, BladeElements, BladeFlow};
use crate::loads::{AirData, Loads, Wake};
use crate::validate::{self, ConfigError};
use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};
use serde::Deserialize;
use std::f64::consts::PI;

/// Most blades a rotor may have (fixed-size per-blade scratch in the hot path).
pub const MAX_BLADES: usize = 8;
/// Most blade elements a rotor blade may have.
pub const MAX_ELEMENTS: usize = 100;
/// Most lifting rotors an aircraft may have (fixed-size per-rotor scratch in the hot path).
pub const MAX_ROTORS: usize = 4;

/// Sense of rotation seen from above.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rotation {
    CcwFromAbove,
    CwFromAbove,
}

/// A rotor as written in the aircraft file (`[[rotor]]`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRotor {
    pub name: String,
    /// Hub position from the CG, body axes (m).
    pub position_m: [f64; 3],
    pub shaft_tilt_forward_deg: f64,
    #[serde(default)]
    pub shaft_tilt_right_deg: f64,
    pub rotation: Rotation,
    pub blades: usize,
    pub radius_m: f64,
    pub chord_m: f64,
    /// Inboard end of the aerodynamic blade (m from the shaft).
    pub root_cutout_m: f64,
    /// Linear twist, tip minus shaft centre (deg).
    pub twist_deg: f64,
    pub hinge_offset_m: f64,
    #[serde(default)]
    pub flap_spring_n_m_per_rad: f64,
    #[serde(default)]
    pub precone_deg: f64,
    /// Blade mass outboard of the flap hinge (kg), taken as uniformly distributed.
    pub blade_mass_kg: f64,
    /// Flap inertia about the hinge (kg m²); when given it replaces the uniform-blade value.
    #[serde(default)]
    pub flap_inertia_kg_m2: Option<f64>,
    /// Blade elements per blade.
    pub elements: usize,
    /// Name of an `[[aerofoil]]` section.
    pub aerofoil: String,
    /// Prandtl tip-loss factor B: no lift outboard of B·R.
    pub tip_loss_factor: f64,
    /// Rotor speed / drivetrain reference speed.
    #[serde(default = "one")]
    pub gear_ratio: f64,
}

fn one() -> f64 {
    1.0
}

/// A validated rotor in SI units with its derived blade properties.
#[derive(Debug, Clone)]
pub struct Rotor {
    pub name: String,
    pub hub_body: Vector3<f64>,
    /// Rotates hub-frame vectors into body axes.
    pub body_from_hub: Matrix3<f64>,
    /// +1 for counter-clockwise from above, −1 for clockwise.
    pub sense: f64,
    pub blades: usize,
    pub radius_m: f64,
    pub chord_m: f64,
    pub root_cutout_m: f64,
    pub twist_rad: f64,
    pub hinge_offset_m: f64,
    pub flap_spring_n_m_per_rad: f64,
    pub precone_rad: f64,
    /// Mass outboard of the hinge (kg).
    pub blade_mass_kg: f64,
    /// First mass moment about the hinge Sβ (kg m).
    pub flap_moment_kg_m: f64,
    /// Flap inertia about the hinge Iβ (kg m²).
    pub flap_inertia_kg_m2: f64,
    pub tip_loss_factor: f64,
    pub gear_ratio: f64,
    pub aerofoil: Aerofoil,
    /// The elements: midpoints measured from the hinge (m), twist θtw (e + ρ)/R added to the
    /// collective and cyclic (rad), the fraction of each element's span inboard of the
    /// tip-loss radius B·R (1 inside, 0 outside), weight 1 (the dynamic-pressure scale
    /// ½ρ c Δr is the blade's).
    elements: BladeElements,
    /// Width of every element (m).
    element_width_m: f64,
    /// (sin, cos) of the azimuth between neighbouring blades, 2π/Nb: each blade's azimuth
    /// sine and cosine follow from the previous blade's by this rotation.
    blade_spacing_sin_cos: (f64, f64),
}

impl Rotor {
    /// Validates a raw rotor; `aerofoil` is the resolved section it names.
    pub fn from_raw(
        section: &str,
        raw: &RawRotor,
        aerofoil: Aerofoil,
    ) -> Result<Self, ConfigError> {
        let k = |n: &str| validate::key(section, n);
        let hub_body = validate::vec3(&k("position_m"), raw.position_m, 50.0)?;
        let tilt_f = validate::in_range(
            &k("shaft_tilt_forward_deg"),
            raw.shaft_tilt_forward_deg,
            -20.0,
            20.0,
        )?;
        let tilt_r = validate::in_range(
            &k("shaft_tilt_right_deg"),
            raw.shaft_tilt_right_deg,
            -20.0,
            20.0,
        )?;
        if !(2..=MAX_BLADES).contains(&raw.blades) {
            return Err(ConfigError::OutOfRange {
                key: k("blades"),
                value: raw.blades as f64,
                allowed: format!("2 to {MAX_BLADES}"),
            });
        }
        let r = validate::in_range(&k("radius_m"), raw.radius_m, 0.2, 30.0)?;
        let chord = validate::in_range(&k("chord_m"), raw.chord_m, 0.01, 0.3 * r)?;
        let e = validate::in_range(&k("hinge_offset_m"), raw.hinge_offset_m, 0.0, 0.3 * r)?;
        let cut = validate::in_range(&k("root_cutout_m"), raw.root_cutout_m, e, 0.6 * r)?;
        let twist = validate::in_range(&k("twist_deg"), raw.twist_deg, -45.0, 45.0)?;
        let kb = validate::in_range(
            &k("flap_spring_n_m_per_rad"),
            raw.flap_spring_n_m_per_rad,
            0.0,
            1e8,
        )?;
        let precone = validate::in_range(&k("precone_deg"), raw.precone_deg, -10.0, 10.0)?;
        let mb = validate::positive(&k("blade_mass_kg"), raw.blade_mass_kg, 5000.0)?;
        let n = raw.elements;
        if !(10..=MAX_ELEMENTS).contains(&n) {
            return Err(ConfigError::OutOfRange {
                key: k("elements"),
                value: n as f64,
                allowed: format!("10 to {MAX_ELEMENTS}"),
            });
        }
        let tip = validate::in_range(&k("tip_loss_factor"), raw.tip_loss_factor, 0.8, 1.0)?;
        let gear = validate::in_range(&k("gear_ratio"), raw.gear_ratio, 0.1, 10.0)?;
        let span = r - e;
        let (s_beta, i_beta) = match raw.flap_inertia_kg_m2 {
            None => (mb * span / 2.0, mb * span * span / 3.0),
            Some(ib) => {
                // Between a point mass at the tip and all mass at the hinge; Sβ from the uniform
                // blade's ratio Sβ² = ¾ m Iβ.
                let ib = validate::in_range(
                    &k("flap_inertia_kg_m2"),
                    ib,
                    1e-3 * mb * span * span,
                    mb * span * span,
                )?;
                ((0.75 * mb * ib).sqrt(), ib)
            }
        };
        let body_from_hub = (Rotation3::from_axis_angle(&Vector3::y_axis(), -tilt_f.to_radians())
            * Rotation3::from_axis_angle(&Vector3::x_axis(), tilt_r.to_radians()))
        .into_inner();
        let width = (r - cut) / n as f64;
        let element_rho_m: Vec<f64> = (0..n).map(|j| cut + (j as f64 + 0.5) * width - e).collect();
        // The fraction of each element's span inboard of B·R carries lift.
        let element_lift = element_rho_m
            .iter()
            .map(|&rho| ((tip * r - (rho + e - 0.5 * width)) / width).clamp(0.0, 1.0))
            .collect();
        let twist_rad = twist.to_radians();
        let element_twist = element_rho_m
            .iter()
            .map(|&rho| twist_rad * (e + rho) / r)
            .collect();
        Ok(Self {
            name: raw.name.clone(),
            hub_body,
            body_from_hub,
            sense: match raw.rotation {
                Rotation::CcwFromAbove => 1.0,
                Rotation::CwFromAbove => -1.0,
            },
            blades: raw.blades,
            radius_m: r,
            chord_m: chord,
            root_cutout_m: cut,
            twist_rad: twist.to_radians(),
            hinge_offset_m: e,
            flap_spring_n_m_per_rad: kb,
            precone_rad: precone.to_radians(),
            blade_mass_kg: mb,
            flap_moment_kg_m: s_beta,
            flap_inertia_kg_m2: i_beta,
            tip_loss_factor: tip,
            gear_ratio: gear,
            aerofoil,
            elements: BladeElements::new(element_rho_m, element_twist, element_lift, vec![1.0; n]),
            element_width_m: width,
            blade_spacing_sin_cos: (2.0 * PI / raw.blades as f64).sin_cos(),
        })
    }

    /// Number of states: flap angle and rate per blade, then λ0, λ1s, λ1c.
    pub fn state_len(&self) -> usize {
        2 * self.blades + 3
    }

    /// Where the blades' flap angles β_k (rad) sit among the rotor's states.
    pub fn flap_states(&self) -> std::ops::Range<usize> {
        0..self.blades
    }

    /// Where the blades' flap rates β̇_k (rad/s) sit among the rotor's states.
    pub fn flap_rate_states(&self) -> std::ops::Range<usize> {
        self.blades..2 * self.blades
    }

    /// Where λ0, λ1s, λ1c sit among the rotor's states (after the flap angles and rates).
    pub fn inflow_states(&self) -> std::ops::Range<usize> {
        2 * self.blades..self.state_len()
    }

    /// λ0, λ1s, λ1c from the rotor's own states `x` (the [`Rotor::state_len`] of them).
    pub fn inflow(&self, x: &[f64]) -> [f64; 3] {
        let i = self.inflow_states().start;
        [x[i], x[i + 1], x[i + 2]]
    }

    /// Solidity σ = Nb c / (π R).
    pub fn solidity(&self) -> f64 {
        self.blades as f64 * self.chord_m / (PI * self.radius_m)
    }

    /// Disc area (m²).
    pub fn disc_area_m2(&self) -> f64 {
        PI * self.radius_m * self.radius_m
    }

    /// Lock number γ = ρ a c R⁴ / Iβ at density `density_kg_m3`, with the section's
    /// incompressible lift slope `lift_slope_per_rad`.
    pub fn lock_number(&self, density_kg_m3: f64, lift_slope_per_rad: f64) -> f64 {
        density_kg_m3 * lift_slope_per_rad * self.chord_m * self.radius_m.powi(4)
            / self.flap_inertia_kg_m2
    }

    /// Flap frequency ratio squared λβ² = 1 + e Sβ/Iβ + Kβ/(Iβ Ω²) at rotor speed Ω.
    pub fn flap_frequency_ratio_sq(&self, rotor_speed_rad_s: f64) -> f64 {
        1.0 + self.hinge_offset_m * self.flap_moment_kg_m / self.flap_inertia_kg_m2
            + self.flap_spring_n_m_per_rad / (self.flap_inertia_kg_m2 * rotor_speed_rad_s.powi(2))
    }

    /// Mass of all the blades outboard of their hinges (kg).
    pub fn blade_set_mass_kg(&self) -> f64 {
        self.blades as f64 * self.blade_mass_kg
    }

    /// First mass moment about the CG (kg m) and inertia tensor about the CG (kg m²) of one
    /// blade whose hinge sits at `hinge_from_cg` and whose span points along the unit vector
    /// `span_dir`, both in one frame: the blade is a rod of mass mb, first moment Sβ and second
    /// moment Iβ about its hinge, so ∫r dm = mb h + Sβ s and ∫(|r|²1 − r rᵀ) dm =
    /// mb(|h|²1 − h hᵀ) + Sβ(2 h·s 1 − h sᵀ − s hᵀ) + Iβ(1 − s sᵀ), worked out as
    /// (h·u + s·v) 1 − (h uᵀ + s vᵀ) with u = mb h + Sβ s (the first moment) and v = Sβ h + Iβ s
    /// (s a unit vector): two outer products instead of four.
    fn blade_mass_moments(
        &self,
        hinge_from_cg: &Vector3<f64>,
        span_dir: &Vector3<f64>,
    ) -> (Vector3<f64>, Matrix3<f64>) {
        let (m, s, i) = (
            self.blade_mass_kg,
            self.flap_moment_kg_m,
            self.flap_inertia_kg_m2,
        );
        let h = hinge_from_cg;
        let e = span_dir;
        let first = h * m + e * s;
        let v = h * s + e * i;
        let inertia = Matrix3::identity() * (h.dot(&first) + e.dot(&v))
            - (h * first.transpose() + e * v.transpose());
        (first, inertia)
    }

    /// The blades at zero flap, averaged over azimuth (the blade set's mean): their first mass
    /// moment about the CG (kg m) and inertia tensor about the CG (kg m²), body axes. For three
    /// or more blades the set is axisymmetric and the average is the value at any azimuth.
    pub fn blades_at_rest_body(&self) -> (Vector3<f64>, Matrix3<f64>) {
        let hub_from_body = self.body_from_hub.transpose();
        let hub_h = hub_from_body * self.hub_body;
        let mut first = Vector3::zeros();
        let mut inertia = Matrix3::zeros();
        // Two reference azimuths a quarter turn apart make even a two-bladed set axisymmetric.
        for psi0 in [0.0, PI / 2.0] {
            for k in 0..self.blades {
                let psi: f64 = psi0 + 2.0 * PI * k as f64 / self.blades as f64;
                let e_r = Vector3::new(-psi.cos(), self.sense * psi.sin(), 0.0);
                let (f, j) = self.blade_mass_moments(&(hub_h + e_r * self.hinge_offset_m), &e_r);
                first += f * 0.5;
                inertia += j * 0.5;
            }
        }
        (
            self.body_from_hub * first,
            self.body_from_hub * inertia * hub_from_body,
        )
    }

    /// The rotor's loads and state derivatives (except flap accelerations, which the plant
    /// solves together with the body accelerations from the returned affine terms).
    pub fn evaluate(&self, input: &RotorInput, out: &mut RotorOutput) {
        let nb = self.blades;
        let omega = self.gear_ratio * input.drivetrain_speed_rad_s;
        let psi0 = self.gear_ratio * input.drivetrain_azimuth_rad;
        let s = self.sense;
        let r = self.radius_m;
        let e = self.hinge_offset_m;
        let rho_air = input.air.density_kg_m3;
        let hub_from_body = self.body_from_hub.transpose();
        let z_h = Vector3::z();
        let omega_h = hub_from_body * input.air.omega_body;
        let v_hub_h = hub_from_body * input.air.point_vel_air_body(&self.hub_body);
        let g_h = hub_from_body * input.gravity_body;
        let hub_h = hub_from_body * self.hub_body;
        let omega_r = omega.max(1e-3) * r;
        let [l0, l1s, l1c] = input.inflow;

        // Free stream at the hub in rotor terms.
        let v_ip = (v_hub_h.x * v_hub_h.x + v_hub_h.y * v_hub_h.y).sqrt();
        let mu = v_ip / omega_r;
        let mu_z = -v_hub_h.z / omega_r;
        // The downwind azimuth ψw = atan2(−s v_y, v_x), as its sine and cosine.
        let downwind_sin_cos = if v_ip > 1e-6 {
            (-s * v_hub_h.y / v_ip, v_hub_h.x / v_ip)
        } else {
            (0.0, 1.0)
        };
        // The wake trails along the in-plane air velocity relative to the hub: opposite to
        // the hub's in-plane motion (aft, −x_h, when there is none).
        let downwind_h = if v_ip > 1e-6 {
            Vector3::new(-v_hub_h.x / v_ip, -v_hub_h.y / v_ip, 0.0)
        } else {
            -Vector3::x()
        };
        // Ground effect: the disc sees the wake's induced velocity reduced by k.
        let k_ground = crate::vortex_ring::ground_effect_factor(
            input.hub_height_m,
            r,
            mu / l0.abs().max(1e-3),
        );

        let (m_b, s_b, i_b) = (
            self.blade_mass_kg,
            self.flap_moment_kg_m,
            self.flap_inertia_kg_m2,
        );
        let half_rho_c_dr = 0.5 * rho_air * self.chord_m * self.element_width_m;
        let inv_sound = 1.0 / input.air.sound_speed_m_s;

        let mut force_h = Vector3::zeros();
        let mut moment_hub_h = Vector3::zeros();
        let mut f_rel_h = Vector3::zeros();
        let mut m_rel_h = Vector3::zeros(); // about the CG
        let mut first_h = Vector3::zeros();
        let mut inertia_h = Matrix3::zeros();
        let (mut thrust, mut c_s, mut c_c) = (0.0, 0.0, 0.0);

        // Each blade's azimuth and flap (sine and cosine), its axes and the air velocity along
        // it.
        let (sin_step, cos_step) = self.blade_spacing_sin_cos;
        let mut azimuth = [(0.0, 0.0); MAX_BLADES];
        let mut flap = [(0.0, 0.0); MAX_BLADES];
        let mut axes = [BladeAxes::default(); MAX_BLADES];
        let mut flows = [BladeFlow::default(); MAX_BLADES];
        let (mut sp, mut cp) = psi0.sin_cos();
        for k in 0..nb {
            if k > 0 {
                // The next blade's azimuth, ψ_k = ψ_{k−1} + 2π/Nb.
                (sp, cp) = (sp * cos_step + cp * sin_step, cp * cos_step - sp * sin_step);
            }
            let (sb, cb) = crate::fastmath::sin_cos_small(input.flap[k]);
            (azimuth[k], flap[k]) = ((sp, cp), (sb, cb));
            axes[k] = BladeAxes::new(s, azimuth[k], flap[k]);
            let BladeAxes { e_r, e_t, e_s, e_n } = axes[k];
            let h = e_r * e;

            // Affine element velocity relative to the air: V(ρ) = A + ρ B.
            let h1 = l1s * sp + l1c * cp;
            let a_vec = v_hub_h + omega_h.cross(&h) + e_t * (omega * e)
                - z_h * (k_ground * (l0 + e * h1 / r) * omega_r);
            let b_vec = omega_h.cross(&e_s) + e_t * (omega * cb) + e_n * input.flap_rate[k]
                - z_h * (k_ground * cb * h1 * omega);
            let (at, an) = (a_vec.dot(&e_t), a_vec.dot(&e_n));
            let (bt, bn) = (b_vec.dot(&e_t), b_vec.dot(&e_n));
            let cyclic = -s * input.a1_rad * cp - input.b1_rad * sp;
            let pitch_base = input.theta0_rad + cyclic;

            flows[k] = BladeFlow {
                along_m_s: at,
                along_per_m: bt,
                normal_m_s: an,
                normal_per_m: bn,
                pitch_rad: pitch_base,
                inv_sound_s_m: inv_sound,
                scale: half_rho_c_dr,
            };
        }
        // Per blade, the sums over its elements of F_T, F_N, ρ F_T, ρ F_N and of the element's
        // thrust times its radius in the disc plane.
        let mut sums = [[0.0; 5]; MAX_BLADES];
        let radius = self.elements.radius_m();
        blade_element::section_forces(
            &self.aerofoil,
            &self.elements,
            (nb, |k| flows[k]),
            |k, start, ft, fn_| {
                let (cb, mut sum) = (flap[k].1, sums[k]);
                for ((&rho, &ft), &fn_) in radius[start..].iter().zip(ft).zip(fn_) {
                    sum[0] += ft;
                    sum[1] += fn_;
                    sum[2] += rho * ft;
                    sum[3] += rho * fn_;
                    sum[4] += fn_ * cb * (e + rho * cb);
                }
                sums[k] = sum;
            },
        );

        for k in 0..nb {
            let ((sp, cp), (sb, cb)) = (azimuth[k], flap[k]);
            let BladeAxes { e_r, e_t, e_s, e_n } = axes[k];
            let h = e_r * e;
            let beta = input.flap[k];
            let beta_dot = input.flap_rate[k];
            let [sft, sfn, srft, srfn, st_r] = sums[k];
            let f_blade = e_t * sft + e_n * sfn;
            force_h += f_blade;
            moment_hub_h += h.cross(&f_blade) + e_s.cross(&(e_t * srft + e_n * srfn));
            thrust += sfn * cb;
            c_s += st_r * sp;
            c_c += st_r * cp;

            // Inertial terms (see the module docs): relative velocity and acceleration of the
            // hinge point and per unit distance along the blade, without the Ω̇ terms (the
            // drivetrain carries them).
            let hh = hub_h + h; // hinge from the CG
            let (first, inertia) = self.blade_mass_moments(&hh, &e_s);
            first_h += first;
            inertia_h += inertia;
            let v_h = e_t * (omega * e);
            let v_s = e_t * (omega * cb) + e_n * beta_dot;
            let a_h = -e_r * (omega * omega * e);
            let a_s = -e_r * (omega * omega * cb)
                - e_t * (2.0 * omega * beta_dot * sb)
                - e_s * (beta_dot * beta_dot);
            let rel_h = omega_h.cross(&v_h) * 2.0 + a_h;
            let rel_s = omega_h.cross(&v_s) * 2.0 + a_s;
            let q0 = g_h - omega_h.cross(&omega_h.cross(&hh)) - rel_h;
            let q1 = -omega_h.cross(&omega_h.cross(&e_s)) - rel_s;
            let spring = self.flap_spring_n_m_per_rad * (beta - self.precone_rad);
            let free = (srfn + s_b * e_n.dot(&q0) + i_b * e_n.dot(&q1) - spring) / i_b;
            let b_lin = -e_n * (s_b / i_b);
            let b_ang = -(hh.cross(&e_n) * s_b + e_s.cross(&e_n) * i_b) / i_b;
            out.flap_free[k] = free;
            let bl = self.body_from_hub * b_lin;
            let ba = self.body_from_hub * b_ang;
            out.flap_coupling[k] = Vector6::new(bl.x, bl.y, bl.z, ba.x, ba.y, ba.z);
            f_rel_h -= rel_h * m_b + rel_s * s_b;
            m_rel_h -= hh.cross(&rel_h) * m_b
                + hh.cross(&rel_s) * s_b
                + e_s.cross(&rel_h) * s_b
                + e_s.cross(&rel_s) * i_b;
        }

        let moment_cg_h = moment_hub_h + hub_h.cross(&force_h);
        out.aero = Loads {
            force_body: self.body_from_hub * force_h,
            moment_body: self.body_from_hub * moment_cg_h,
        };
        out.inertial = Loads {
            force_body: self.body_from_hub * f_rel_h,
            moment_body: self.body_from_hub * m_rel_h,
        };
        out.flap_inertia_kg_m2 = i_b;
        out.blades_first_moment_body = self.body_from_hub * first_h;
        out.blades_inertia_body = self.body_from_hub * inertia_h * hub_from_body;
        // Aerodynamic torque resisting rotation: minus the hub moment about the spin vector.
        let spin_h = -z_h * s;
        out.torque_n_m = -moment_hub_h.dot(&spin_h);
        out.power_w = out.torque_n_m * omega;
        out.thrust_n = thrust;
        out.rotor_speed_rad_s = omega;
        let norm = rho_air * self.disc_area_m2() * omega_r * omega_r;
        let forcing = inflow::InflowForcing {
            mu,
            mu_z,
            downwind_sin_cos,
            ct: thrust / norm,
            c_s: c_s / (norm * r),
            c_c: c_c / (norm * r),
        };
        out.forcing = forcing;
        let d = inflow::rates_per_rev(input.inflow, &forcing);
        out.inflow_rates = [d[0] * omega, d[1] * omega, d[2] * omega];
        let w = inflow::wake(l0, mu, mu_z);
        out.wake = Wake {
            induced_vel_m_s: k_ground * l0 * omega_r,
            skew_sin_cos: w.skew_sin_cos,
            hub_body: self.hub_body,
            shaft_down_body: self.body_from_hub * z_h,
            downwind_body: self.body_from_hub * downwind_h,
            radius_m: r,
        };
    }

    /// Multiblade coordinates (β0, β1c, β1s) of the blade flap angles at drivetrain azimuth
    /// `drivetrain_azimuth_rad`: β_k = β0 + β1c cos ψk + β1s sin ψk (+ higher harmonics).
    pub fn multiblade(&self, flap: &[f64], drivetrain_azimuth_rad: f64) -> (f64, f64, f64) {
        let nb = self.blades as f64;
        let (mut b0, mut b1c, mut b1s) = (0.0, 0.0, 0.0);
        for (k, &b) in flap.iter().enumerate().take(self.blades) {
            let psi = self.gear_ratio * drivetrain_azimuth_rad + 2.0 * PI * k as f64 / nb;
            b0 += b / nb;
            b1c += 2.0 * b * psi.cos() / nb;
            b1s += 2.0 * b * psi.sin() / nb;
        }
        (b0, b1c, b1s)
    }
}

/// A blade's unit vectors in the hub frame at azimuth ψ and flap β: e_r radial in the disc
/// plane, e_t the direction of motion (∂e_r/∂ψ), e_s along the flapped blade and e_n normal
/// to it.
#[derive(Debug, Clone, Copy, Default)]
struct BladeAxes {
    e_r: Vector3<f64>,
    e_t: Vector3<f64>,
    e_s: Vector3<f64>,
    e_n: Vector3<f64>,
}

impl BladeAxes {
    /// The axes of a rotor of rotation sense `s` (±1) from (sin ψ, cos ψ) and (sin β, cos β).
    #[inline(always)]
    fn new(s: f64, (sp, cp): (f64, f64), (sb, cb): (f64, f64)) -> Self {
        let z_h = Vector3::z();
        let e_r = Vector3::new(-cp, s * sp, 0.0);
        Self {
            e_r,
            e_t: Vector3::new(sp, s * cp, 0.0),
            e_s: e_r * cb - z_h * sb,
            e_n: -e_r * sb - z_h * cb,
        }
    }
}

/// What a rotor needs to know at one instant.
#[derive(Debug, Clone, Copy)]
pub struct RotorInput<'a> {
    pub air: &'a AirData,
    /// Gravity in body axes (m/s²).
    pub gravity_body: Vector3<f64>,
    /// Drivetrain azimuth (rad); the rotor's is `gear_ratio` times it.
    pub drivetrain_azimuth_rad: f64,
    /// Drivetrain speed (rad/s).
    pub drivetrain_speed_rad_s: f64,
    pub theta0_rad: f64,
    pub a1_rad: f64,
    pub b1_rad: f64,
    /// Flap angle of each blade (rad).
    pub flap: &'a [f64],
    /// Flap rate of each blade (rad/s).
    pub flap_rate: &'a [f64],
    /// Inflow state [λ0, λ1s, λ1c].
    pub inflow: [f64; 3],
    /// Height of the hub above the ground (m), for ground effect; infinite in free air.
    pub hub_height_m: f64,
}

/// A rotor's contribution at one instant.
#[derive(Debug, Clone, Default)]
pub struct RotorOutput {
    /// Aerodynamic force and moment about the CG (body axes).
    pub aero: Loads,
    /// Inertial reaction of the blades' motion relative to the body, flap accelerations
    /// excluded (body axes, about the CG).
    pub inertial: Loads,
    /// Per blade: flap acceleration when the body acceleration is zero (rad/s²) …
    pub flap_free: [f64; MAX_BLADES],
    /// … and its sensitivity to the body acceleration y = [a_cg (inertial, body axes); ω̇]:
    /// β̈_k = flap_free[k] + flap_coupling[k]·y. The blade's reaction on the body is
    /// Iβ·flap_coupling[k]·β̈_k (force; moment about the CG).
    pub flap_coupling: [Vector6<f64>; MAX_BLADES],
    pub flap_inertia_kg_m2: f64,
    /// The blades as rigid bodies at their present azimuth and flap: first mass moment about
    /// the CG (kg m) and inertia tensor about the CG (kg m²), body axes. The plant adds them to
    /// the airframe's.
    pub blades_first_moment_body: Vector3<f64>,
    pub blades_inertia_body: Matrix3<f64>,
    /// Thrust along the shaft, upward (N).
    pub thrust_n: f64,
    /// Aerodynamic torque resisting rotation (N m).
    pub torque_n_m: f64,
    pub power_w: f64,
    pub rotor_speed_rad_s: f64,
    pub forcing: inflow::InflowForcing,
    /// d/dt of [λ0, λ1s, λ1c] (1/s).
    pub inflow_rates: [f64; 3],
    pub wake: Wake,
}
