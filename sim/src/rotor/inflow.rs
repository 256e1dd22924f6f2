//! Pitt–Peters three-state dynamic inflow (Pitt & Peters 1981; Peters & HaQuang 1988) in the
//! form of Peters, "How Dynamic Inflow Survives in the Competitive World of Rotorcraft
//! Aerodynamics", JAHS 54(1), 2009: λi(r̄, ψ) = λ0 + r̄ (λ1s sin ψ + λ1c cos ψ), driven by the
//! rotor's aerodynamic thrust and first-harmonic moment coefficients, with wake skew.
//!
//! In wind axes (azimuth ψ' measured from the downwind direction, the direction the in-plane
//! air velocity at the hub carries the wake — forward, sideways or rearward flight alike):
//!
//! M dλ'/dτ + V L⁻¹ λ' = C',  τ = Ω t,
//!
//! - M = diag(8/(3π), 16/(45π), 16/(45π)) (apparent-mass terms);
//! - L, for the order (λ0, λ1s, λ1c), with X = tan(χ/2):
//!
//!   L = [[½, 0, −15πX/64], [0, 2(1 + X²), 0], [15πX/64, 0, 2(1 − X²)]],
//!
//!   i.e. 4/(1 + cos χ) on the sine (lateral) harmonic and 4 cos χ/(1 + cos χ) on the cosine
//!   (longitudinal) one. The (λ1c, λ0) entry +15πX/64 is the skewed-cylinder result of Coleman
//!   et al.: with no moment forcing the steady gradient is λ1c/λ0 = 2·(15πX/64)/1 =
//!   (15π/32) tan(χ/2), more inflow at the rear of the disc. The (λ0, λ1c) entry is its
//!   negative (Peters 2009; the symmetric form of 1981 is the older, reciprocal assumption).
//!   Derivation of why the sign matters: the λ0–λ1c block [[½, −k], [k, d]] has the inverse
//!   [[d, k], [−k, ½]]/(d/2 + k²), whose symmetric part diag(d, ½)/(d/2 + k²) is positive
//!   semi-definite for every χ in [0, π/2] (d = 2(1 − X²) ≥ 0), so V L⁻¹ with V positive has
//!   eigenvalues of positive real part and the inflow is stable at every skew angle. With the
//!   symmetric coupling +k the block's determinant d/2 − k² = 1 − (1 + (15π/64)²) X² turns
//!   negative above X = 0.805 (χ = 77.7°) and the inflow diverges in cruise. No floor or
//!   limit is needed on any entry;
//! - V = diag(V_T, V_m, V_m), V_T = √(μ² + λ²) (mass-flow parameter), V_m = (μ² + λ(λ + λ0))/V_T,
//!   λ = μz + λ0 the total inflow; in a real descent through the vortex-ring state V_T is the
//!   empirical one of [`crate::vortex_ring`];
//! - χ = atan(μ/|λ|), the wake skew angle (0 in hover, π/2 edgewise), in [0, π/2];
//! - C' = (CT, C_s, C_c): thrust coefficient and the sin ψ / cos ψ harmonics of the normal
//!   load's moment, each normalised by ρπR²(ΩR)² (×R for the moments).
//!
//! Because the forcing harmonics are *defined* as the sin ψ / cos ψ weighted moments of the disc
//! load, the sign of every coupling is fixed by construction, independent of rotation direction
//! and body-axis conventions: more lift on one side draws more inflow on that side.
//!
//! The equations are smooth through hover: in hub axes the skew coupling is 15πX/64 times the
//! unit downwind vector, and X ≈ μ/(2λ) for small μ, so it is linear in the in-plane velocity's
//! components; the diagonal terms carry X² (quadratic).
//!
//! Checks (tests): hover steady λ0 = √(CT/2); hover inflow time constants 0.849/(4λ0Ω) (uniform)
//! and 16/(45π λ0 Ω) (harmonics); forward flight steady λ1c/λ0 = (15π/32) tan(χ/2); every
//! eigenvalue of the linearised inflow stable for χ from 0 to 90°.

use std::f64::consts::PI;

/// Apparent mass of the uniform inflow, 8/(3π).
pub const M0: f64 = 8.0 / (3.0 * PI);
/// Apparent mass of the harmonic inflow, 16/(45π).
pub const M1: f64 = 16.0 / (45.0 * PI);
/// Floor on the mass-flow parameter so that a rotor at zero thrust from rest stays regular.
const VT_FLOOR: f64 = 1e-3;

/// The inputs of the inflow equations at one instant (all non-dimensional by ΩR).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InflowForcing {
    /// In-plane advance ratio μ ≥ 0.
    pub mu: f64,
    /// Axial inflow of the free stream through the disc, positive downward (climb).
    pub mu_z: f64,
    /// The azimuth ψw of the downwind direction in the rotor's own ψ convention, as
    /// (sin ψw, cos ψw): the in-plane air velocity's components over its magnitude, with no
    /// angle taken and turned back.
    pub downwind_sin_cos: (f64, f64),
    /// Aerodynamic thrust coefficient.
    pub ct: f64,
    /// sin ψ harmonic of the normal-load moment, /ρπR²(ΩR)²R.
    pub c_s: f64,
    /// cos ψ harmonic of the normal-load moment, /ρπR²(ΩR)²R.
    pub c_c: f64,
}

impl Default for InflowForcing {
    /// No free stream and no load, the downwind azimuth at 0.
    fn default() -> Self {
        Self {
            mu: 0.0,
            mu_z: 0.0,
            downwind_sin_cos: (0.0, 1.0),
            ct: 0.0,
            c_s: 0.0,
            c_c: 0.0,
        }
    }
}

/// Wake geometry derived from the inflow state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WakeParameters {
    /// Total inflow λ = μz + λ0.
    pub lambda: f64,
    /// Mass-flow parameter V_T.
    pub v_t: f64,
    /// Wake skew angle χ as (sin χ, cos χ): (μ, |λ|) over their norm.
    pub skew_sin_cos: (f64, f64),
}

impl WakeParameters {
    /// tan(χ/2) = sin χ / (1 + cos χ).
    pub fn tan_half_skew(&self) -> f64 {
        self.skew_sin_cos.0 / (1.0 + self.skew_sin_cos.1)
    }
}

/// Wake parameters for uniform inflow `lambda0`.
pub fn wake(lambda0: f64, mu: f64, mu_z: f64) -> WakeParameters {
    let lambda = mu_z + lambda0;
    let norm = (mu * mu + lambda * lambda).sqrt();
    // Measured from the wake's axis whichever way the flow passes the disc (up through it in
    // the windmill-brake state), so χ is continuous through λ = 0 (edgewise, π/2); 0 with no
    // flow at all.
    let skew_sin_cos = if norm > 0.0 {
        (mu / norm, lambda.abs() / norm)
    } else {
        (0.0, 1.0)
    };
    WakeParameters {
        lambda,
        v_t: norm.max(VT_FLOOR),
        skew_sin_cos,
    }
}

/// dλ/dτ for the hub-axes inflow state `[λ0, λ1s, λ1c]` (multiply by Ω for 1/s).
pub fn rates_per_rev(state: [f64; 3], f: &InflowForcing) -> [f64; 3] {
    let [l0, l1s, l1c] = state;
    let w = wake(l0, f.mu, f.mu_z);
    let v_t = crate::vortex_ring::mass_flow(f.ct, f.mu * f.mu, f.mu_z, l0).max(VT_FLOOR);
    let v_m = ((f.mu * f.mu + w.lambda * (w.lambda + l0)) / w.v_t).max(VT_FLOOR);
    // Rotate the harmonics into wind axes (ψ' = ψ − ψw).
    let (sn, c) = f.downwind_sin_cos;
    let to_wind = |s: f64, cc: f64| (s * c - cc * sn, s * sn + cc * c);
    let (l1s_w, l1c_w) = to_wind(l1s, l1c);
    let (cs_w, cc_w) = to_wind(f.c_s, f.c_c);
    // L⁻¹ λ' with L = [[a, 0, −k], [0, b, 0], [k, 0, d]] (see the module docs).
    let x = w.tan_half_skew();
    let a = 0.5;
    let k = 15.0 * PI / 64.0 * x;
    let b = 2.0 * (1.0 + x * x);
    let d = 2.0 * (1.0 - x * x);
    let det = a * d + k * k;
    let li0 = (d * l0 + k * l1c_w) / det;
    let li2 = (a * l1c_w - k * l0) / det;
    let li1 = l1s_w / b;
    let d0 = (f.ct - v_t * li0) / M0;
    let d1s_w = (cs_w - v_m * li1) / M1;
    let d1c_w = (cc_w - v_m * li2) / M1;
    // Back to hub axes (inverse rotation).
    let d1s = d1s_w * c + d1c_w * sn;
    let d1c = -d1s_w * sn + d1c_w * c;
    [d0, d1s, d1c]
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn settle(f: &InflowForcing, mut s: [f64; 3]) -> [f64; 3] {
        // Steady state by pseudo-time integration (explicit Euler in τ, small step).
        for _ in 0..200_000 {
            let d = rates_per_rev(s, f);
            for i in 0..3 {
                s[i] += 0.01 * d[i];
            }
        }
        s
    }

    #[test]
    fn hover_steady_inflow_is_momentum_theory() {
        let ct: f64 = 0.0077;
        let f = InflowForcing {
            ct,
            ..Default::default()
        };
        let s = settle(&f, [0.05, 0.0, 0.0]);
        assert_relative_eq!(s[0], (ct / 2.0).sqrt(), max_relative = 1e-6);
        assert!(s[1].abs() < 1e-9 && s[2].abs() < 1e-9);
    }

    #[test]
    fn hover_time_constant() {
        let ct: f64 = 0.0077;
        let l0 = (ct / 2.0).sqrt();
        let f = InflowForcing {
            ct,
            ..Default::default()
        };
        // Linearised decay rate of a small perturbation: dλ̇/dλ in 1/τ.
        let h = 1e-7;
        let r_plus = rates_per_rev([l0 + h, 0.0, 0.0], &f)[0];
        let r_minus = rates_per_rev([l0 - h, 0.0, 0.0], &f)[0];
        let rate = -(r_plus - r_minus) / (2.0 * h);
        let tau_rev = 1.0 / rate;
        assert_relative_eq!(tau_rev, 0.849 / (4.0 * l0), max_relative = 0.01);
        // In seconds for the default rotor (Ω = 33.3 rad/s): about 0.1 s.
        let omega = 33.3;
        let tau_s = tau_rev / omega;
        assert!((0.09..0.12).contains(&tau_s), "τ = {tau_s} s");
    }

    #[test]
    fn hover_harmonic_time_constant() {
        // In hover V_m = 2λ0 and L's harmonic entries are 2, so a λ1s or λ1c perturbation decays
        // with τ = M1/λ0 = 16/(45π λ0) per revolution.
        let ct: f64 = 0.0077;
        let l0 = (ct / 2.0).sqrt();
        let f = InflowForcing {
            ct,
            ..Default::default()
        };
        for i in 1..3 {
            let h = 1e-7;
            let mut plus = [l0, 0.0, 0.0];
            plus[i] = h;
            let rate = -rates_per_rev(plus, &f)[i] / h;
            assert_relative_eq!(1.0 / rate, 16.0 / (45.0 * PI * l0), max_relative = 1e-5);
        }
    }

    /// Jacobian of the inflow rates by central differences.
    fn jacobian(s: [f64; 3], f: &InflowForcing) -> nalgebra::Matrix3<f64> {
        let mut j = nalgebra::Matrix3::zeros();
        let h = 1e-7;
        for c in 0..3 {
            let (mut p, mut m) = (s, s);
            p[c] += h;
            m[c] -= h;
            let (dp, dm) = (rates_per_rev(p, f), rates_per_rev(m, f));
            for r in 0..3 {
                j[(r, c)] = (dp[r] - dm[r]) / (2.0 * h);
            }
        }
        j
    }

    #[test]
    fn every_inflow_eigenvalue_is_stable_from_hover_to_edgewise() {
        // Equilibria at skew angles 0…90°: total inflow speed 0.1 split by χ, λ0 = 0.03, the
        // steady gradient λ1c = 2kλ0 and CT = 2 V_T λ0 (no moment forcing).
        let l0 = 0.03;
        for chi_deg in (0..=90).step_by(5) {
            let chi = (chi_deg as f64).to_radians();
            let (mu, lambda) = (0.1 * chi.sin(), 0.1 * chi.cos());
            let x = (chi / 2.0).tan();
            let f = InflowForcing {
                mu,
                mu_z: lambda - l0,
                ct: 2.0 * 0.1 * l0,
                ..Default::default()
            };
            let s = [l0, 0.0, 2.0 * 15.0 * PI / 64.0 * x * l0];
            let r = rates_per_rev(s, &f);
            assert!(
                r.iter().all(|d| d.abs() < 1e-12),
                "χ = {chi_deg}°: not steady {r:?}"
            );
            for e in jacobian(s, &f).complex_eigenvalues().iter() {
                assert!(e.re < 0.0, "χ = {chi_deg}°: eigenvalue {e}");
            }
        }
    }

    #[test]
    fn descent_follows_the_empirical_vortex_ring_curve_and_hover_is_smooth() {
        let ct: f64 = 0.0077;
        let lh = (ct / 2.0).sqrt();
        let steady = |mu_z: f64| {
            let f = InflowForcing {
                mu_z,
                ct,
                ..Default::default()
            };
            settle(&f, [lh, 0.0, 0.0])[0]
        };
        // In the core of the vortex-ring band the steady inflow is the empirical curve.
        for x in [-0.8, -1.2, -1.6] {
            assert_relative_eq!(
                steady(x * lh) / lh,
                crate::vortex_ring::vortex_ring_ratio(x),
                max_relative = 1e-6
            );
        }
        // Beyond it, momentum theory's windmill-brake branch v(v + x) = −1.
        let x = -3.0;
        let v = steady(x * lh) / lh;
        assert_relative_eq!(v * (v + x), -1.0, max_relative = 1e-6);
        // Through hover the slope is momentum theory's dλ0/dμz = −1/2 on both sides.
        let h = 1e-3 * lh;
        let up = (steady(h) - steady(0.0)) / h;
        let down = (steady(0.0) - steady(-h)) / h;
        assert_relative_eq!(up, -0.5, max_relative = 0.01);
        assert_relative_eq!(down, -0.5, max_relative = 0.01);
    }

    #[test]
    fn forward_flight_longitudinal_gradient_follows_wake_skew() {
        let f = InflowForcing {
            mu: 0.2,
            mu_z: 0.01,
            ct: 0.0075,
            ..Default::default()
        };
        let s = settle(&f, [0.02, 0.0, 0.0]);
        let w = wake(s[0], f.mu, f.mu_z);
        let skew_rad = w.skew_sin_cos.0.atan2(w.skew_sin_cos.1);
        let expected = 15.0 * PI / 32.0 * (skew_rad / 2.0).tan();
        assert_relative_eq!(s[2] / s[0], expected, max_relative = 1e-6);
        assert!(s[2] > 0.0, "more inflow at the rear");
        // Momentum theory in forward flight: CT = 2 λ0 V_T.
        assert_relative_eq!(f.ct, 2.0 * s[0] * w.v_t, max_relative = 1e-6);
    }

    #[test]
    fn gradient_follows_the_wind_direction() {
        // Wind from the side: the skew gradient appears on the sin ψ harmonic instead.
        let f = InflowForcing {
            mu: 0.2,
            mu_z: 0.01,
            ct: 0.0075,
            downwind_sin_cos: (PI / 2.0).sin_cos(),
            ..Default::default()
        };
        let s = settle(&f, [0.02, 0.0, 0.0]);
        assert!(s[1] > 0.0 && s[2].abs() < 1e-9, "{s:?}");
    }

    #[test]
    fn inflow_is_stable_at_every_skew() {
        // Eigenvalues of the linearised system must have negative real parts from hover to
        // edgewise flight; check the Jacobian's trace and a decaying perturbation.
        for mu in [0.0, 0.1, 0.2, 0.3, 0.4, 0.5] {
            let f = InflowForcing {
                mu,
                mu_z: 0.0,
                ct: 0.007,
                ..Default::default()
            };
            let s0 = settle(&f, [0.03, 0.0, 0.0]);
            let mut s = [s0[0] + 0.005, s0[1] + 0.005, s0[2] - 0.005];
            for _ in 0..20_000 {
                let d = rates_per_rev(s, &f);
                for i in 0..3 {
                    s[i] += 0.01 * d[i];
                }
            }
            for i in 0..3 {
                assert!((s[i] - s0[i]).abs() < 1e-6, "μ={mu}: {s:?} vs {s0:?}");
            }
        }
    }
}
