//! Blade-element propeller (also a conventional tail rotor, with a sideways shaft) geared to the
//! main rotor, with a dynamic uniform induced inflow.
//!
//! # Blade elements
//! The blades are rigid and unflapped. Each blade is cut into `elements` radial strips
//! (midpoint rule between the root cut-out and the tip) and the disc is sampled at
//! `azimuth_stations` equally spaced azimuths; the loads of one blade are averaged over the
//! azimuths and multiplied by the number of blades. At an element at radius r and azimuth ψ the
//! velocity of the element relative to the air is the hub velocity, plus ω_body × r, plus the
//! blade's own rotation Ωp·r, and the induced velocity −λi·Ωp·R along the thrust axis is added to
//! the air. It is resolved into UT (along the blade's direction of motion) and UP (through the
//! disc, against the thrust axis); the radial component is ignored (independence principle for
//! yawed blades). With the inflow angle φ = atan2(UP, UT) the angle of attack is α = θ(r) − φ,
//! θ(r) = θ0.75 + θtw·(r/R − 0.75), and the section lift (normal to the relative wind in the
//! blade-element plane) and drag (along it) come from [`Aerofoil::coefficients`] at the element
//! Mach number, over the whole ±180° circle so that reverse and windmilling flow are covered
//! (Leishman, *Principles of Helicopter Aerodynamics*, ch. 3; Glauert's blade-element theory).
//!
//! Every element force is applied at the element (`Loads::at_point`), so the thrust, the
//! in-plane H/Y forces in edgewise flow, the torque reaction and the moments of the hub offset
//! from the CG all appear without special cases. The sum is factored: with hub position h, blade
//! direction r̂ and direction of motion t̂ = n̂ × r̂ (n̂ the rotation-vector direction),
//! Σ (h + r r̂) × (dT n̂t + dF t̂) = h × F + Σ r dT (r̂ × n̂t) + Σ r dF n̂. To that is added the
//! gyroscopic moment on the body −ω_body × (Ip Ωp n̂) (Padfield, *Helicopter Flight Dynamics*,
//! ch. 3).
//!
//! # Inflow
//! The uniform induced inflow λi = vi/(Ωp R), positive along the thrust axis through the disc
//! (air pushed backwards for positive thrust), is a state. Its derivative is the uniform part of
//! the Pitt–Peters dynamic-inflow model (Pitt & Peters 1981; Padfield ch. 3):
//!
//! M dλi/dτ = CT − 2 λi V_T,  M = 8/(3π),  τ = Ωp t,  CT = T / (ρ π R² (Ωp R)²),
//!
//! with Glauert's mass-flow parameter V_T = √(μ² + (μz + λi)²) (μ the in-plane and μz the axial
//! hub air speed through the disc, over Ωp R), floored at [`MASS_FLOW_MIN`]. At steady state this
//! is momentum theory, T = 2ρA vi √(V∥² + (V⊥ + vi)²), with vi of the sign of T.
//!
//! In descent along the thrust axis momentum theory fails: the wake meets the rotor (vortex-ring
//! and turbulent-wake states) and the climb solution is no longer what is measured. With
//! `empirical_vortex_ring` the steady inflow follows the empirical curve of
//! [`crate::vortex_ring`] there instead, weighted in only in a real descent (below 0.2 vh) and
//! at low edgewise speed, so that at and near hover the inflow is Glauert's momentum solution,
//! smooth through V⊥ = 0: thrust and torque have no slope kink at hover. (An earlier form
//! switched to the fit at x = 0 itself, so that the steady dvi/dx jumped from −0.5 to −1.1
//! there.)
//!
//! # Numerical guards
//! The non-dimensional quantities use a tip speed of at least [`TIP_SPEED_MIN_M_S`] so that a
//! stopped rotor is not singular (the inflow state then means vi / that speed).

use crate::aerofoil::Aerofoil;
use crate::blade_element::{self, BladeElements, BladeFlow};
use crate::loads::{AirData, Loads};
use crate::validate::{self, ConfigError};
use crate::vortex_ring;
use nalgebra::Vector3;
use serde::Deserialize;
use std::f64::consts::PI;

/// Floor on the non-dimensional mass-flow parameter V_T (keeps zero thrust from rest regular).
pub const MASS_FLOW_MIN: f64 = 1e-3;
/// Floor on the tip speed used to make thrust and inflow non-dimensional (m/s).
pub const TIP_SPEED_MIN_M_S: f64 = 1.0;
/// Most azimuth stations a propeller may have (fixed-size per-station scratch in the hot
/// path).
pub const MAX_AZIMUTH_STATIONS: usize = 24;
/// Apparent-mass coefficient of the uniform Pitt–Peters inflow, 8/(3π).
const APPARENT_MASS: f64 = 8.0 / (3.0 * PI);

/// Sense of rotation about the thrust axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rotation {
    /// Rotation vector along +thrust_axis.
    RightHand,
    /// Rotation vector along −thrust_axis.
    LeftHand,
}

/// A `[[propeller]]` section of the aircraft file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPropeller {
    pub name: String,
    /// Hub position from the CG, body axes (m).
    pub position_m: [f64; 3],
    /// Direction of positive thrust, body axes (normalised on load).
    pub thrust_axis: [f64; 3],
    pub rotation: Rotation,
    pub blades: u32,
    pub radius_m: f64,
    pub chord_m: f64,
    pub root_cutout_m: f64,
    /// Linear twist, tip minus root, over the full radius (deg).
    pub twist_deg: f64,
    /// Name of the blade section.
    pub aerofoil: String,
    /// Propeller speed / main-rotor speed.
    pub gear_ratio: f64,
    pub polar_inertia_kg_m2: f64,
    /// Blade pitch at 0.75 R = bias + pitch_from_pa·Pa + pitch_from_pd·Pd, then clamped.
    pub pitch_bias_deg: f64,
    pub pitch_from_pa: f64,
    pub pitch_from_pd: f64,
    pub pitch_min_deg: f64,
    pub pitch_max_deg: f64,
    #[serde(default = "default_elements")]
    pub elements: u32,
    #[serde(default = "default_azimuth_stations")]
    pub azimuth_stations: u32,
    #[serde(default = "default_true")]
    pub empirical_vortex_ring: bool,
}

fn default_elements() -> u32 {
    8
}
fn default_azimuth_stations() -> u32 {
    4
}
fn default_true() -> bool {
    true
}

/// The mean propeller pitch Pa at which the 0.75 R sections of the Pa-driven propellers meet
/// the axial flow of `airspeed_m_s` at zero angle of attack, pitch = atan(V / (Ωp·0.75 R)),
/// with Ωp the propeller's geared speed at main-rotor speed `rotor_speed_rad_s`: about zero
/// thrust and so about no power drawn from the drive (rad). The mean over the propellers that
/// Pa drives; 0 when there are none.
pub fn zero_thrust_pa_rad(
    propellers: &[Propeller],
    airspeed_m_s: f64,
    rotor_speed_rad_s: f64,
) -> f64 {
    let driven: Vec<f64> = propellers
        .iter()
        .filter(|p| p.pitch_from_pa != 0.0)
        .map(|p| {
            let axial_m_s = airspeed_m_s * p.thrust_axis_body.x;
            let section_m_s = p.gear_ratio * rotor_speed_rad_s * 0.75 * p.radius_m;
            (axial_m_s.atan2(section_m_s) - p.pitch_bias_rad) / p.pitch_from_pa
        })
        .collect();
    if driven.is_empty() {
        0.0
    } else {
        driven.iter().sum::<f64>() / driven.len() as f64
    }
}

/// One azimuth station: unit vectors in body axes.
#[derive(Debug, Clone, PartialEq)]
struct Station {
    /// Along the blade, outward.
    radial_body: Vector3<f64>,
    /// Direction of blade motion, n̂ × r̂.
    tangential_body: Vector3<f64>,
    /// r̂ × n̂t, the lever direction of thrust at unit radius.
    thrust_lever_body: Vector3<f64>,
}

/// A validated propeller.
#[derive(Debug, Clone, PartialEq)]
pub struct Propeller {
    pub name: String,
    pub position_body: Vector3<f64>,
    /// Unit thrust direction, body axes.
    pub thrust_axis_body: Vector3<f64>,
    /// Unit rotation-vector direction (± thrust axis), body axes.
    pub spin_axis_body: Vector3<f64>,
    pub blades: u32,
    pub radius_m: f64,
    pub gear_ratio: f64,
    pub polar_inertia_kg_m2: f64,
    pub pitch_bias_rad: f64,
    pub pitch_from_pa: f64,
    pub pitch_from_pd: f64,
    pub pitch_min_rad: f64,
    pub pitch_max_rad: f64,
    pub empirical_vortex_ring: bool,
    /// Disc area πR² (m²).
    pub disc_area_m2: f64,
    aerofoil: Aerofoil,
    /// The radial strips of a blade: radius from the shaft (m), twist θtw·(r/R − 0.75) added
    /// to the 0.75 R pitch (rad), lift fraction 1, and weight chord × strip width (m²).
    elements: BladeElements,
    stations: Vec<Station>,
    /// blades / azimuth_stations.
    blade_weight: f64,
}

/// What one evaluation of a propeller gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PropellerOutput {
    /// Force and moment about the CG, body axes.
    pub loads: Loads,
    /// Thrust along the thrust axis (N).
    pub thrust_n: f64,
    /// Aerodynamic torque resisting the rotation, at the propeller shaft (N m).
    pub torque_n_m: f64,
    /// Shaft power absorbed, torque × speed (W).
    pub power_w: f64,
    /// dλi/dt of the inflow state (1/s).
    pub inflow_rate_per_s: f64,
    /// Propeller speed (rad/s).
    pub speed_rad_s: f64,
}

impl Propeller {
    /// Validates a raw section; `section` is its path in the file (`propeller[1]`) and
    /// `aerofoil` the section that `raw.aerofoil` names.
    pub fn from_raw(
        section: &str,
        raw: &RawPropeller,
        aerofoil: Aerofoil,
    ) -> Result<Self, ConfigError> {
        let k = |n: &str| validate::key(section, n);
        let position_body = validate::vec3(&k("position_m"), raw.position_m, 100.0)?;
        let axis = validate::vec3(&k("thrust_axis"), raw.thrust_axis, 1e6)?;
        let norm = axis.norm();
        if norm < 1e-9 {
            return Err(ConfigError::invalid(
                k("thrust_axis"),
                "must be a non-zero vector",
            ));
        }
        let thrust_axis_body = axis / norm;
        let spin_axis_body = match raw.rotation {
            Rotation::RightHand => thrust_axis_body,
            Rotation::LeftHand => -thrust_axis_body,
        };
        let blades = validate::in_range(&k("blades"), f64::from(raw.blades), 2.0, 8.0)? as u32;
        let radius_m = validate::positive(&k("radius_m"), raw.radius_m, 20.0)?;
        let chord_m = validate::positive(&k("chord_m"), raw.chord_m, radius_m)?;
        let root_cutout_m =
            validate::in_range(&k("root_cutout_m"), raw.root_cutout_m, 0.0, 0.9 * radius_m)?;
        let twist_rad =
            validate::in_range(&k("twist_deg"), raw.twist_deg, -60.0, 60.0)?.to_radians();
        if aerofoil.name != raw.aerofoil {
            return Err(ConfigError::invalid(
                k("aerofoil"),
                format!(
                    "names `{}` but section `{}` was supplied",
                    raw.aerofoil, aerofoil.name
                ),
            ));
        }
        let gear_ratio = validate::positive(&k("gear_ratio"), raw.gear_ratio, 50.0)?;
        let polar_inertia_kg_m2 =
            validate::in_range(&k("polar_inertia_kg_m2"), raw.polar_inertia_kg_m2, 0.0, 1e4)?;
        let pitch_bias_rad =
            validate::in_range(&k("pitch_bias_deg"), raw.pitch_bias_deg, -90.0, 90.0)?.to_radians();
        let pitch_from_pa =
            validate::in_range(&k("pitch_from_pa"), raw.pitch_from_pa, -10.0, 10.0)?;
        let pitch_from_pd =
            validate::in_range(&k("pitch_from_pd"), raw.pitch_from_pd, -10.0, 10.0)?;
        let pitch_min_deg =
            validate::in_range(&k("pitch_min_deg"), raw.pitch_min_deg, -90.0, 90.0)?;
        let pitch_max_deg =
            validate::in_range(&k("pitch_max_deg"), raw.pitch_max_deg, pitch_min_deg, 90.0)?;
        let n_el = validate::in_range(&k("elements"), f64::from(raw.elements), 6.0, 40.0)? as usize;
        let n_az = validate::in_range(
            &k("azimuth_stations"),
            f64::from(raw.azimuth_stations),
            3.0,
            MAX_AZIMUTH_STATIONS as f64,
        )? as usize;

        let dr = (radius_m - root_cutout_m) / n_el as f64;
        let radius: Vec<f64> = (0..n_el)
            .map(|i| root_cutout_m + (i as f64 + 0.5) * dr)
            .collect();
        let twist: Vec<f64> = radius
            .iter()
            .map(|r| twist_rad * (r / radius_m - 0.75))
            .collect();
        let elements = BladeElements::new(radius, twist, vec![1.0; n_el], vec![chord_m * dr; n_el]);
        // In-plane basis: any unit vector normal to the thrust axis, and the third of the triad.
        let helper = if thrust_axis_body.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::z()
        };
        let e1 = thrust_axis_body.cross(&helper).normalize();
        let e2 = thrust_axis_body.cross(&e1);
        let stations = (0..n_az)
            .map(|j| {
                let (s, c) = (2.0 * PI * j as f64 / n_az as f64).sin_cos();
                let radial_body = e1 * c + e2 * s;
                Station {
                    radial_body,
                    tangential_body: spin_axis_body.cross(&radial_body),
                    thrust_lever_body: radial_body.cross(&thrust_axis_body),
                }
            })
            .collect();
        Ok(Self {
            name: raw.name.clone(),
            position_body,
            thrust_axis_body,
            spin_axis_body,
            blades,
            radius_m,
            gear_ratio,
            polar_inertia_kg_m2,
            pitch_bias_rad,
            pitch_from_pa,
            pitch_from_pd,
            pitch_min_rad: pitch_min_deg.to_radians(),
            pitch_max_rad: pitch_max_deg.to_radians(),
            empirical_vortex_ring: raw.empirical_vortex_ring,
            disc_area_m2: PI * radius_m * radius_m,
            aerofoil,
            elements,
            stations,
            blade_weight: f64::from(blades) / n_az as f64,
        })
    }

    /// Blade pitch at 0.75 R from the pilot's (or autopilot's) Pa and Pd: mixed, then clamped.
    pub fn pitch_rad(&self, pa_rad: f64, pd_rad: f64) -> f64 {
        self.mixed_pitch_rad(pa_rad, pd_rad)
            .clamp(self.pitch_min_rad, self.pitch_max_rad)
    }

    /// Blade pitch at 0.75 R from the mixing law alone, before the limits (rad).
    pub fn mixed_pitch_rad(&self, pa_rad: f64, pd_rad: f64) -> f64 {
        self.pitch_bias_rad + self.pitch_from_pa * pa_rad + self.pitch_from_pd * pd_rad
    }

    /// Loads, thrust, torque and the inflow derivative at one instant: a pure function of its
    /// arguments. `pitch_rad` is the blade pitch at 0.75 R, `inflow` the state λi.
    pub fn evaluate(
        &self,
        air: &AirData,
        main_rotor_speed_rad_s: f64,
        pitch_rad: f64,
        inflow: f64,
    ) -> PropellerOutput {
        let speed = self.gear_ratio * main_rotor_speed_rad_s;
        let tip_speed = (speed * self.radius_m).max(TIP_SPEED_MIN_M_S);
        let n_t = &self.thrust_axis_body;
        let n_s = &self.spin_axis_body;
        let vel_hub_body = air.point_vel_air_body(&self.position_body);
        let vel_axial = vel_hub_body.dot(n_t);
        let induced = inflow * tip_speed;
        // Element rotational speed: the blade's own plus the body's rate about the shaft.
        let spin = speed + air.omega_body.dot(n_s);
        let up_hub = vel_axial + induced;
        let half_rho = 0.5 * air.density_kg_m3;
        let inv_a = 1.0 / air.sound_speed_m_s.max(1.0);

        let mut force_body = Vector3::zeros();
        let mut lever_moment_body = Vector3::zeros();
        let mut thrust_sum = 0.0;
        let mut torque_sum = 0.0;
        // Per station, the sums over the blade's elements of thrust, tangential force and
        // radius times thrust.
        let mut sums = [[0.0; 3]; MAX_AZIMUTH_STATIONS];
        let radius = self.elements.radius_m();
        blade_element::section_forces(
            &self.aerofoil,
            &self.elements,
            (self.stations.len(), |k| {
                let st = &self.stations[k];
                BladeFlow {
                    along_m_s: vel_hub_body.dot(&st.tangential_body),
                    along_per_m: spin,
                    normal_m_s: up_hub,
                    normal_per_m: air.omega_body.dot(&st.thrust_lever_body),
                    pitch_rad,
                    inv_sound_s_m: inv_a,
                    scale: half_rho,
                }
            }),
            |k, start, d_tangential, d_thrust| {
                let mut sum = sums[k];
                for ((&r, &ft), &fn_) in radius[start..].iter().zip(d_tangential).zip(d_thrust) {
                    sum[0] += fn_;
                    sum[1] += ft;
                    sum[2] += r * fn_;
                    torque_sum -= r * ft;
                }
                sums[k] = sum;
            },
        );
        for (st, &[t, f, rt]) in self.stations.iter().zip(&sums) {
            thrust_sum += t;
            force_body += st.tangential_body * f;
            lever_moment_body += st.thrust_lever_body * rt;
        }
        let w = self.blade_weight;
        let thrust_n = w * thrust_sum;
        let torque_n_m = w * torque_sum;
        force_body = force_body * w + n_t * thrust_n;
        let angular_momentum_body = n_s * (self.polar_inertia_kg_m2 * speed);
        let moment_body = self.position_body.cross(&force_body) + lever_moment_body * w
            - n_s * torque_n_m
            - air.omega_body.cross(&angular_momentum_body);

        // Uniform Pitt–Peters inflow with Glauert's (or the vortex-ring) mass flow.
        let ct = thrust_n / (air.density_kg_m3 * self.disc_area_m2 * tip_speed * tip_speed);
        let mu_z = vel_axial / tip_speed;
        let mu2 = (vel_hub_body - n_t * vel_axial).norm_squared() / (tip_speed * tip_speed);
        let mass_flow = self.mass_flow(ct, mu2, mu_z, inflow);
        let inflow_rate_per_s =
            speed.max(tip_speed / self.radius_m) * (ct - 2.0 * inflow * mass_flow) / APPARENT_MASS;

        PropellerOutput {
            loads: Loads {
                force_body,
                moment_body,
            },
            thrust_n,
            torque_n_m,
            power_w: torque_n_m * speed,
            inflow_rate_per_s,
            speed_rad_s: speed,
        }
    }

    /// The mass-flow parameter V_T (see the module docs), floored at [`MASS_FLOW_MIN`].
    fn mass_flow(&self, ct: f64, mu2: f64, mu_z: f64, inflow: f64) -> f64 {
        let v_t = if self.empirical_vortex_ring {
            vortex_ring::mass_flow(ct, mu2, mu_z, inflow)
        } else {
            (mu2 + (mu_z + inflow).powi(2)).sqrt()
        };
        v_t.max(MASS_FLOW_MIN)
    }

    /// The inflow λi at which the inflow derivative is zero for these conditions, found by a
    /// bracketing root search (for trimming; not used inside [`Self::evaluate`]). `guess` is a
    /// starting point (the hover value √(CT/2) is good). `None` if no root was bracketed.
    pub fn steady_inflow(
        &self,
        air: &AirData,
        main_rotor_speed_rad_s: f64,
        pitch_rad: f64,
        guess: f64,
    ) -> Option<f64> {
        let rate = |l: f64| {
            self.evaluate(air, main_rotor_speed_rad_s, pitch_rad, l)
                .inflow_rate_per_s
        };
        // The rate falls as λi rises (more inflow, less thrust, more mass flow): bracket it.
        let mut step = 0.02;
        let (mut lo, mut hi) = (guess - step, guess + step);
        let (mut f_lo, mut f_hi) = (rate(lo), rate(hi));
        let mut expansions = 0;
        while !(f_lo >= 0.0 && f_hi <= 0.0) {
            expansions += 1;
            if expansions > 60 || !f_lo.is_finite() || !f_hi.is_finite() {
                return None;
            }
            step *= 1.6;
            if f_lo < 0.0 {
                lo -= step;
                f_lo = rate(lo);
            }
            if f_hi > 0.0 {
                hi += step;
                f_hi = rate(hi);
            }
        }
        // Illinois regula falsi.
        let mut side = 0;
        for _ in 0..200 {
            let x = if f_lo == f_hi {
                0.5 * (lo + hi)
            } else {
                (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
            };
            let fx = rate(x);
            if fx == 0.0 || (hi - lo).abs() < 1e-13 {
                return Some(x);
            }
            if fx > 0.0 {
                lo = x;
                f_lo = fx;
                if side == 1 {
                    f_hi *= 0.5;
                }
                side = 1;
            } else {
                hi = x;
                f_hi = fx;
                if side == -1 {
                    f_lo *= 0.5;
                }
                side = -1;
            }
        }
        Some(0.5 * (lo + hi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fastmath;
    use crate::vortex_ring::*;
    use approx::assert_relative_eq;

    const RHO: f64 = 1.225;
    const SOUND: f64 = 340.3;
    const ROTOR: f64 = 33.3;
    const CD0: f64 = 0.009;

    fn section() -> Aerofoil {
        crate::aerofoil::test_section("prop_section", 5.9, 1.3, CD0, 0.0, 1.0, true)
    }

    const LEFT: &str = r#"
        name = "left"
        position_m = [0.0, -4.5, 0.0]
        thrust_axis = [1.0, 0.0, 0.0]
        rotation = "right_hand"
        blades = 5
        radius_m = 1.22
        chord_m = 0.20
        root_cutout_m = 0.25
        twist_deg = -30.0
        aerofoil = "prop_section"
        gear_ratio = 6.29
        polar_inertia_kg_m2 = 12.0
        pitch_bias_deg = 0.0
        pitch_from_pa = 1.0
        pitch_from_pd = -1.0
        pitch_min_deg = -15.0
        pitch_max_deg = 40.0
    "#;

    fn raw_left() -> RawPropeller {
        toml::from_str(LEFT).unwrap()
    }

    fn prop(raw: &RawPropeller) -> Propeller {
        Propeller::from_raw("propeller[0]", raw, section()).unwrap()
    }

    fn still() -> AirData {
        AirData::sea_level(Vector3::zeros(), Vector3::zeros())
    }

    /// Steady thrust and induced velocity (m/s).
    fn steady(p: &Propeller, a: &AirData, pitch_deg: f64) -> (PropellerOutput, f64) {
        let pitch = pitch_deg.to_radians();
        let l = p.steady_inflow(a, ROTOR, pitch, 0.05).unwrap();
        let out = p.evaluate(a, ROTOR, pitch, l);
        assert!(
            out.inflow_rate_per_s.abs() < 1e-6,
            "{}",
            out.inflow_rate_per_s
        );
        (out, l * ROTOR * p.gear_ratio * p.radius_m)
    }

    #[test]
    fn static_thrust_matches_momentum_theory_and_power_splits() {
        let p = prop(&raw_left());
        let (out, vi) = steady(&p, &still(), 12.0);
        assert!(out.thrust_n > 1000.0, "thrust {}", out.thrust_n);
        let area = p.disc_area_m2;
        let vi_momentum = (out.thrust_n / (2.0 * RHO * area)).sqrt();
        assert_relative_eq!(vi, vi_momentum, max_relative = 0.02);
        // Profile power σ Cd0 / 8 ρ A (ΩR)³ (uniform Cd0, blades from the root cut-out).
        let tip = out.speed_rad_s * p.radius_m;
        let sigma = 5.0 * 0.20 / (PI * p.radius_m);
        let cutout = 1.0 - (0.25f64 / p.radius_m).powi(4);
        let profile = sigma * CD0 / 8.0 * RHO * area * tip.powi(3) * cutout;
        let induced = out.thrust_n * vi;
        assert_relative_eq!(out.power_w - profile, induced, max_relative = 0.05);
        assert_relative_eq!(out.power_w, out.torque_n_m * out.speed_rad_s);
    }

    #[test]
    fn axial_flight_inflow_matches_momentum_theory() {
        let p = prop(&raw_left());
        let v = 40.0;
        let (out, vi) = steady(
            &p,
            &AirData::sea_level(Vector3::new(v, 0.0, 0.0), Vector3::zeros()),
            25.0,
        );
        assert!(out.thrust_n > 500.0, "thrust {}", out.thrust_n);
        let vh2 = out.thrust_n / (2.0 * RHO * p.disc_area_m2);
        let vi_momentum = -v / 2.0 + ((v / 2.0).powi(2) + vh2).sqrt();
        assert_relative_eq!(vi, vi_momentum, max_relative = 0.02);
        // The static value would be much larger: the climb term matters.
        assert!(vi < 0.8 * vh2.sqrt());
    }

    #[test]
    fn negative_pitch_gives_reverse_thrust_and_inflow() {
        let p = prop(&raw_left());
        let (out, vi) = steady(&p, &still(), -10.0);
        assert!(out.thrust_n < -500.0, "thrust {}", out.thrust_n);
        assert!(vi < 0.0);
        let vi_momentum = -(-out.thrust_n / (2.0 * RHO * p.disc_area_m2)).sqrt();
        assert_relative_eq!(vi, vi_momentum, max_relative = 0.02);
        // Thrust force points along −x.
        assert!(out.loads.force_body.x < 0.0);
    }

    #[test]
    fn vortex_ring_inflow_follows_the_empirical_fit() {
        let raw = raw_left();
        let p = prop(&raw);
        // Descend along the thrust axis at about one hover induced velocity.
        let (hover, vh) = steady(&p, &still(), 12.0);
        let a = AirData::sea_level(Vector3::new(-vh, 0.0, 0.0), Vector3::zeros());
        let (out, vi) = steady(&p, &a, 12.0);
        let vh_here = (out.thrust_n / (2.0 * RHO * p.disc_area_m2)).sqrt();
        let x = -vh / vh_here;
        // Deep enough for the full weight: the steady inflow is the curve itself.
        assert!(x < VRS_FULL, "x {x}");
        assert_relative_eq!(vi / vh_here, vortex_ring_ratio(x), max_relative = 1e-6);
        // Leishman's fit there, shifted by 0.15 + 0.013·(−x) (module docs).
        let leishman = VRS_FIT.iter().rev().fold(0.0, |acc, &k| acc * x + k);
        assert_relative_eq!(
            vi / vh_here,
            leishman - 0.15 - 0.0130 * (-x),
            max_relative = 2e-3
        );
        assert!(vi > 1.5 * vh_here, "vi/vh {}", vi / vh_here);
        assert!(hover.thrust_n > 0.0);
        // Without the fit, the momentum (climb-branch) solution is much smaller.
        let mut plain = raw.clone();
        plain.empirical_vortex_ring = false;
        let (_, vi_plain) = steady(&prop(&plain), &a, 12.0);
        assert!(vi_plain < vi);
    }

    /// One-sided difference quotients of `f` at `x` with step `h`: (backward, forward).
    fn one_sided(f: &dyn Fn(f64) -> f64, x: f64, h: f64) -> (f64, f64) {
        let f0 = f(x);
        ((f0 - f(x - h)) / h, (f(x + h) - f0) / h)
    }

    #[test]
    fn vortex_ring_curve_joins_with_continuous_value_and_slope() {
        // The closed forms it is built from, away from the joins.
        let leishman = |x: f64| VRS_FIT.iter().rev().fold(0.0, |acc, &k| acc * x + k);
        assert_relative_eq!(vortex_ring_ratio(-1.0), 1.966 - 0.163, max_relative = 1e-3);
        assert_relative_eq!(
            vortex_ring_ratio(-1.2),
            leishman(-1.2) - 0.15 - 0.013 * 1.2,
            max_relative = 1e-3
        );
        for x in [-2.2f64, -3.0, -10.0] {
            let windmill = -x / 2.0 - (x * x / 4.0 - 1.0).sqrt();
            assert_relative_eq!(vortex_ring_ratio(x), windmill, max_relative = 1e-9);
        }
        // Value and slope continuous at both joins: the two one-sided slopes at a join agree
        // as closely as they do at an ordinary point nearby (curvature only).
        let g = |x: f64| vortex_ring_ratio(x);
        let h = 1e-5;
        for join in [VRS_FIT_END, VRS_WINDMILL_START] {
            let (back, fwd) = one_sided(&g, join, h);
            assert!(
                (fwd - back).abs() <= 1e-3 * back.abs().max(1.0),
                "slope at x = {join}: {back} below, {fwd} above"
            );
        }
        // The bridge is monotone (inflow falls as the descent deepens towards the windmill).
        let mut prev = vortex_ring_ratio(VRS_WINDMILL_START);
        for i in 1..=40 {
            let x = VRS_WINDMILL_START + (VRS_FIT_END - VRS_WINDMILL_START) * i as f64 / 40.0;
            let v = vortex_ring_ratio(x);
            assert!(v > prev, "not monotone at x = {x}");
            prev = v;
        }
        // The weight: none above the onset or beyond the edgewise limit, full in slow descent,
        // and zero slope at every end of its ramps.
        assert_eq!(vortex_ring_weight(0.0, 0.0), 0.0);
        assert_eq!(vortex_ring_weight(VRS_ONSET + 1e-9, 0.0), 0.0);
        assert_eq!(vortex_ring_weight(-1.0, VRS_EDGEWISE_END), 0.0);
        assert_eq!(vortex_ring_weight(-1.0, 0.0), 1.0);
        let h = 1e-6;
        for (x, m) in [(VRS_ONSET, 0.0), (VRS_FULL, 0.0)] {
            let (back, fwd) = one_sided(&|x| vortex_ring_weight(x, m), x, h);
            assert!(
                back.abs() < 1e-4 && fwd.abs() < 1e-4,
                "{back} {fwd} at x {x}"
            );
        }
        for m in [0.0, VRS_EDGEWISE_END] {
            let (back, fwd) = one_sided(&|m| vortex_ring_weight(-1.0, m.abs()), m, h);
            assert!(
                back.abs() < 1e-4 && fwd.abs() < 1e-4,
                "{back} {fwd} at m {m}"
            );
        }
    }

    /// Steady vi/vh of the inflow law alone at x = Vc/vh and edgewise m = V∥/vh: the λi with
    /// CT = 2 λi V_T for CT = 2 (λh = 1), by bisection on the branch through hover.
    fn steady_ratio(p: &Propeller, x: f64, m: f64) -> f64 {
        let ct = 2.0;
        let residual = |v: f64| ct - 2.0 * v * p.mass_flow(ct, m * m, x, v);
        let (mut lo, mut hi) = (1e-6, 4.0);
        assert!(residual(lo) > 0.0 && residual(hi) < 0.0, "x {x} m {m}");
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if residual(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    #[test]
    fn steady_inflow_is_momentum_theory_through_hover_and_slope_continuous() {
        let p = prop(&raw_left());
        // Climb, hover and mild descent: Glauert's momentum solution, closed form in axial flow.
        for x in [1.0, 0.3, 0.0, -0.1, VRS_ONSET] {
            let momentum = -x / 2.0 + (x * x / 4.0 + 1.0).sqrt();
            assert_relative_eq!(steady_ratio(&p, x, 0.0), momentum, max_relative = 1e-9);
        }
        // Glauert's forward-flight solution at hover height, vi⁴ + V∥² vi² = vh⁴.
        let m: f64 = 0.7;
        let glauert = (-(m * m) / 2.0 + ((m.powi(4)) / 4.0 + 1.0).sqrt()).sqrt();
        assert_relative_eq!(steady_ratio(&p, 0.0, m), glauert, max_relative = 1e-9);
        // Deep in the vortex ring at zero edgewise speed: the empirical curve.
        assert_relative_eq!(
            steady_ratio(&p, -1.0, 0.0),
            vortex_ring_ratio(-1.0),
            max_relative = 1e-9
        );
        // Slope continuous where the weight's ramp starts and ends, where the curve's pieces
        // join, and at hover itself, in axial flow and at an edgewise speed inside the ramp.
        let h = 1e-4;
        for m in [0.0, 0.4] {
            for x in [0.0, VRS_ONSET, VRS_FULL, VRS_FIT_END, VRS_WINDMILL_START] {
                let (back, fwd) = one_sided(&|x| steady_ratio(&p, x, m), x, h);
                assert!(
                    (fwd - back).abs() <= 0.01 * back.abs().max(0.1),
                    "dv/dx at x = {x}, m = {m}: {back} below, {fwd} above"
                );
            }
        }
    }

    /// Every steady-state derivative of thrust, torque and the two in-plane force components
    /// with respect to axial speed, the two in-plane speeds, the body rate about the shaft and
    /// the rotor speed is continuous at hover: the one-sided difference quotients either side
    /// of the hover point agree within 5 %, and the derivatives taken just above and just
    /// below zero axial speed agree within 5 %. (With the vortex-ring fit starting at zero
    /// axial speed, dT/dV⊥ of the Lynx tail rotor changed sign across hover.) A derivative is
    /// compared relatively where its signal (derivative × step) carries at least a fifth of its
    /// row's largest; smaller ones, zero by symmetry in hover, against a fifth of the row.
    #[test]
    fn aircraft_propeller_derivatives_are_continuous_through_hover() {
        use crate::aircraft::Aircraft;
        const TOL: f64 = 0.05;
        // Pitches at 0.75 R about and either side of each hover trim's (X3: left −7.3°, right
        // 10.0°; Lynx 8.8°, Bo105 8.3°).
        let cases = [
            ("x3", vec![-7.3, 10.0, 20.0]),
            ("lynx", vec![4.0, 8.8, 16.0]),
            ("bo105", vec![4.0, 8.3, 16.0]),
        ];
        for (name, pitches_deg) in cases {
            let ac = Aircraft::builtin(name).unwrap();
            let omega0 = ac.drivetrain.reference_rad_s(0.0);
            for p in &ac.propellers {
                let n = p.thrust_axis_body;
                let e1 = p.stations[0].radial_body;
                let e2 = n.cross(&e1);
                for &deg in &pitches_deg {
                    let pitch = f64::to_radians(deg);
                    // (axial, in-plane 1, in-plane 2, rate about the shaft, rotor speed).
                    let outputs = |z: [f64; 5]| -> [f64; 4] {
                        let a = AirData::sea_level(
                            n * z[0] + e1 * z[1] + e2 * z[2],
                            p.spin_axis_body * z[3],
                        );
                        let omega = omega0 + z[4];
                        let l = p.steady_inflow(&a, omega, pitch, 0.05).unwrap();
                        let out = p.evaluate(&a, omega, pitch, l);
                        let f = out.loads.force_body;
                        [out.thrust_n, out.torque_n_m, f.dot(&e1), f.dot(&e2)]
                    };
                    // Small enough that the curvature of a derivative that is zero by symmetry
                    // (thrust against in-plane speed) stays well inside the tolerance.
                    let steps = [0.05, 0.05, 0.05, 0.005, 0.05];
                    let at = |base: [f64; 5], j: usize, d: f64| {
                        let mut z = base;
                        z[j] += d;
                        outputs(z)
                    };
                    let hover = [0.0; 5];
                    let y0 = outputs(hover);
                    let label = format!("{name} {} at {deg}°", p.name);
                    // Signals (difference quotient × step) per output row, for the scale.
                    let mut checks: Vec<(usize, usize, f64, f64, &str)> = Vec::new();
                    for (j, &h) in steps.iter().enumerate() {
                        let (yp, ym) = (at(hover, j, h), at(hover, j, -h));
                        for k in 0..4 {
                            let fwd = yp[k] - y0[k];
                            let back = y0[k] - ym[k];
                            checks.push((k, j, back, fwd, "one-sided at hover"));
                        }
                    }
                    // The derivatives in the other variables just above and below V⊥ = 0.
                    let ha = steps[0];
                    for (j, &h) in steps.iter().enumerate().skip(1) {
                        let central = |base: [f64; 5]| {
                            let (yp, ym) = (at(base, j, h), at(base, j, -h));
                            [0, 1, 2, 3].map(|k| 0.5 * (yp[k] - ym[k]))
                        };
                        let above = central([ha, 0.0, 0.0, 0.0, 0.0]);
                        let below = central([-ha, 0.0, 0.0, 0.0, 0.0]);
                        for k in 0..4 {
                            checks.push((k, j, below[k], above[k], "either side of V⊥ = 0"));
                        }
                    }
                    for k in 0..4 {
                        let row = checks
                            .iter()
                            .filter(|c| c.0 == k)
                            .map(|c| c.2.abs().max(c.3.abs()))
                            .fold(0.0, f64::max);
                        assert!(row > 0.0, "{label}: output {k} does not move");
                        for &(_, j, a, b, what) in checks.iter().filter(|c| c.0 == k) {
                            let scale = a.abs().max(b.abs()).max(0.2 * row);
                            let err = (a - b).abs() / scale;
                            assert!(
                                err <= TOL,
                                "{label}: output {k} by input {j} ({what}): {a} against {b}, \
                                 {:.1} % (row signal {row})",
                                100.0 * err
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn x3_mixing_and_clamp() {
        let left = prop(&raw_left());
        let mut raw_right = raw_left();
        raw_right.pitch_from_pd = 1.0;
        let right = prop(&raw_right);
        let (pa, pd) = (10f64.to_radians(), 4f64.to_radians());
        assert_relative_eq!(left.pitch_rad(pa, pd), 6f64.to_radians(), epsilon = 1e-12);
        assert_relative_eq!(right.pitch_rad(pa, pd), 14f64.to_radians(), epsilon = 1e-12);
        let big = 50f64.to_radians();
        assert_relative_eq!(
            left.pitch_rad(big, 0.0),
            40f64.to_radians(),
            epsilon = 1e-12
        );
        assert_relative_eq!(
            left.pitch_rad(0.0, big),
            (-15f64).to_radians(),
            epsilon = 1e-12
        );
        assert_relative_eq!(
            right.pitch_rad(0.0, -big),
            (-15f64).to_radians(),
            epsilon = 1e-12
        );
    }

    #[test]
    fn torque_reaction_opposes_rotation() {
        let p = prop(&raw_left());
        let (out, _) = steady(&p, &still(), 12.0);
        assert!(out.torque_n_m > 0.0);
        let mx = out.loads.moment_body.x;
        assert!(mx < 0.0);
        assert_relative_eq!(mx, -out.torque_n_m, max_relative = 0.01);
        // Thrust at y = −4.5 m gives a positive yaw moment (nose right) about the CG.
        assert_relative_eq!(
            out.loads.moment_body.z,
            4.5 * out.thrust_n,
            max_relative = 1e-6
        );
        // Left-hand rotation reverses the reaction.
        let mut raw = raw_left();
        raw.rotation = Rotation::LeftHand;
        let (out_l, _) = steady(&prop(&raw), &still(), 12.0);
        assert_relative_eq!(
            out_l.loads.moment_body.x,
            out_l.torque_n_m,
            max_relative = 0.01
        );
    }

    #[test]
    fn gyroscopic_moment_for_pitch_rate() {
        let raw = raw_left();
        let mut raw0 = raw.clone();
        raw0.polar_inertia_kg_m2 = 0.0;
        let (p, p0) = (prop(&raw), prop(&raw0));
        let q = 0.5;
        let a = AirData::sea_level(Vector3::new(30.0, 0.0, 0.0), Vector3::new(0.0, q, 0.0));
        let pitch = 15f64.to_radians();
        let out = p.evaluate(&a, ROTOR, pitch, 0.03);
        let out0 = p0.evaluate(&a, ROTOR, pitch, 0.03);
        let gyro = out.loads.moment_body - out0.loads.moment_body;
        // Spin along +x, nose-up pitch rate: −ω × h = +q Ip Ωp about z (nose right).
        let expected = q * 12.0 * ROTOR * 6.29;
        assert_relative_eq!(gyro.z, expected, max_relative = 1e-9);
        assert!(gyro.x.abs() < 1e-9 && gyro.y.abs() < 1e-9);
    }

    #[test]
    fn edgewise_flow_gives_drag_like_in_plane_force() {
        let p = prop(&raw_left());
        // Sideslip: air comes from the right, i.e. the hub moves to +y.
        let a = AirData::sea_level(Vector3::new(0.0, 20.0, 0.0), Vector3::zeros());
        let out = p.evaluate(&a, ROTOR, 12f64.to_radians(), 0.05);
        assert!(out.loads.force_body.y < -1.0, "{}", out.loads.force_body.y);
        // Zero thrust from rest at zero inflow is regular.
        let z = p.evaluate(&still(), 0.0, 0.0, 0.0);
        assert!(
            z.inflow_rate_per_s.is_finite() && z.loads.force_body.iter().all(|v| v.is_finite())
        );
    }

    #[test]
    fn bad_values_are_refused_with_their_key() {
        let check = |edit: &dyn Fn(&mut RawPropeller), key: &str| {
            let mut raw = raw_left();
            edit(&mut raw);
            let e = Propeller::from_raw("propeller[1]", &raw, section()).unwrap_err();
            assert_eq!(e.key(), Some(key), "{e}");
        };
        check(&|r| r.radius_m = -1.0, "propeller[1].radius_m");
        check(&|r| r.root_cutout_m = 1.22, "propeller[1].root_cutout_m");
        check(&|r| r.thrust_axis = [0.0; 3], "propeller[1].thrust_axis");
        check(&|r| r.chord_m = f64::NAN, "propeller[1].chord_m");
        check(&|r| r.blades = 1, "propeller[1].blades");
        check(&|r| r.pitch_max_deg = -20.0, "propeller[1].pitch_max_deg");
        check(&|r| r.aerofoil = "other".into(), "propeller[1].aerofoil");
        let msg = Propeller::from_raw(
            "propeller[1]",
            &RawPropeller {
                radius_m: -1.0,
                ..raw_left()
            },
            section(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            msg.contains("-1") && msg.contains("greater than 0"),
            "{msg}"
        );
        assert!(toml::from_str::<RawPropeller>(&format!("{LEFT}\nradius_ft = 4.0")).is_err());
    }

    /// Loads summed element by element with `Loads::at_point`, with the lift and drag
    /// directions built from the relative-wind vector, against the factored sum in `evaluate`.
    fn brute_force_loads(p: &Propeller, a: &AirData, pitch: f64, inflow: f64) -> Loads {
        let speed = p.gear_ratio * ROTOR;
        let tip = speed * p.radius_m;
        let sense = p.spin_axis_body.dot(&p.thrust_axis_body);
        let mut total = Loads::default();
        for st in &p.stations {
            for (j, &radius) in p.elements.radius_m().iter().enumerate() {
                let point = p.position_body + st.radial_body * radius;
                let vel_el = a.point_vel_air_body(&point)
                    + (p.spin_axis_body * speed).cross(&(st.radial_body * radius));
                let wind = -vel_el - p.thrust_axis_body * (inflow * tip);
                let wind = wind - st.radial_body * wind.dot(&st.radial_body);
                let u = wind.norm();
                let drag_dir = wind / u;
                let lift_dir = drag_dir.cross(&st.radial_body) * sense;
                let ut = -wind.dot(&st.tangential_body);
                let up = -wind.dot(&p.thrust_axis_body);
                let alpha = pitch + p.elements.twist_rad()[j] - fastmath::atan2(up, ut);
                let (cl, cd) = p.aerofoil.coefficients(alpha, u / SOUND);
                let f = (lift_dir * cl + drag_dir * cd)
                    * (0.5 * RHO * u * u * p.elements.weight()[j] * p.blade_weight);
                total += Loads::at_point(f, &point);
            }
        }
        let h = p.spin_axis_body * (p.polar_inertia_kg_m2 * speed);
        total.moment_body -= a.omega_body.cross(&h);
        total
    }

    #[test]
    fn factored_loads_equal_the_element_by_element_sum() {
        let a = AirData::sea_level(Vector3::new(45.0, -8.0, 6.0), Vector3::new(0.3, -0.2, 0.4));
        for rotation in [Rotation::RightHand, Rotation::LeftHand] {
            let mut raw = raw_left();
            raw.rotation = rotation;
            raw.thrust_axis = [0.9, 0.2, -0.1];
            raw.position_m = [1.0, -4.5, 0.7];
            let p = prop(&raw);
            let pitch = 20f64.to_radians();
            let out = p.evaluate(&a, ROTOR, pitch, 0.02);
            let bf = brute_force_loads(&p, &a, pitch, 0.02);
            let scale = out.loads.force_body.norm();
            assert!((out.loads.force_body - bf.force_body).norm() < 1e-9 * scale);
            assert!((out.loads.moment_body - bf.moment_body).norm() < 1e-9 * bf.moment_body.norm());
            // Edgewise flow makes in-plane force and hub moments: the check is not trivial.
            let in_plane = out.loads.force_body - p.thrust_axis_body * out.thrust_n;
            assert!(in_plane.norm() > 10.0, "{in_plane:?}");
        }
    }
}
