//! Pitt–Peters three-state dynamic inflow (Pitt & Peters 1981; Peters & HaQuang 1988):
//! λi(r̄, ψ) = λ0 + r̄ (λ1s sin ψ + λ1c cos ψ), driven by the rotor's aerodynamic thrust and
//! first-harmonic moment coefficients, with wake skew.
//!
//! In wind axes (azimuth ψ' measured from the downwind direction):
//!
//! M dλ'/dτ + V L⁻¹ λ' = C',  τ = Ω t,
//!
//! - M = diag(8/(3π), 16/(45π), 16/(45π)) (apparent-mass terms);
//! - L = [[½, 0, k], [0, 4cosχ/(1+cosχ), 0], [k, 0, 4/(1+cosχ)]], k = (15π/64) tan(χ/2), for the
//!   order (λ0, λ1s, λ1c), i.e. L = [[½, 0, 15πX/64], [0, 2(1−X²), 0], [15πX/64, 0, 2(1+X²)]]
//!   with X = tan(χ/2) (Peters & He's form). The λ0–λ1c block is positive definite for every
//!   skew angle; the alternative reading with cos χ on the λ1c entry loses definiteness above
//!   χ ≈ 78°, which would make the inflow itself unstable in cruise, so it is not used;
//! - V = diag(V_T, V_m, V_m), V_T = √(μ² + λ²) (mass-flow parameter), V_m = (μ² + λ(λ + λ0))/V_T,
//!   λ = μz + λ0 the total inflow;
//! - χ = atan(μ/λ), the wake skew angle (0 in hover, π/2 edgewise), limited to [0, π/2];
//! - C' = (CT, C_s, C_c): thrust coefficient and the sin ψ / cos ψ harmonics of the normal
//!   load's moment, each normalised by ρπR²(ΩR)² (×R for the moments).
//!
//! Because the forcing harmonics are *defined* as the sin ψ / cos ψ weighted moments of the disc
//! load, the sign of every coupling is fixed by construction, independent of rotation direction
//! and body-axis conventions: more lift on one side draws more inflow on that side.
//!
//! Checks (tests): hover steady λ0 = √(CT/2); hover inflow time constant 0.849/(4λ0Ω); forward
//! flight steady λ1c/λ0 = (15π/32) tan(χ/2) (more inflow at the rear of the disc).

use std::f64::consts::PI;

/// Apparent mass of the uniform inflow, 8/(3π).
pub const M0: f64 = 8.0 / (3.0 * PI);
/// Apparent mass of the harmonic inflow, 16/(45π).
pub const M1: f64 = 16.0 / (45.0 * PI);
/// Floor on the mass-flow parameter so that a rotor at zero thrust from rest stays regular.
const VT_FLOOR: f64 = 1e-3;
/// Floor on the lateral L entry 2(1 − X²) (see [`rates_per_rev`]).
const LATERAL_GAIN_FLOOR: f64 = 0.25;

/// The inputs of the inflow equations at one instant (all non-dimensional by ΩR).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InflowForcing {
    /// In-plane advance ratio μ ≥ 0.
    pub mu: f64,
    /// Axial inflow of the free stream through the disc, positive downward (climb).
    pub mu_z: f64,
    /// Azimuth of the downwind direction in the rotor's own ψ convention (rad).
    pub downwind_azimuth_rad: f64,
    /// Aerodynamic thrust coefficient.
    pub ct: f64,
    /// sin ψ harmonic of the normal-load moment, /ρπR²(ΩR)²R.
    pub c_s: f64,
    /// cos ψ harmonic of the normal-load moment, /ρπR²(ΩR)²R.
    pub c_c: f64,
}

/// Wake geometry derived from the inflow state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WakeParameters {
    /// Total inflow λ = μz + λ0.
    pub lambda: f64,
    /// Mass-flow parameter V_T.
    pub v_t: f64,
    /// Wake skew angle χ (rad).
    pub skew_rad: f64,
}

/// Wake parameters for uniform inflow `lambda0`.
pub fn wake(lambda0: f64, mu: f64, mu_z: f64) -> WakeParameters {
    let lambda = mu_z + lambda0;
    let v_t = (mu * mu + lambda * lambda).sqrt().max(VT_FLOOR);
    let skew_rad = if lambda > 0.0 {
        mu.atan2(lambda)
    } else {
        PI / 2.0
    };
    WakeParameters {
        lambda,
        v_t,
        skew_rad,
    }
}

/// dλ/dτ for the hub-axes inflow state `[λ0, λ1s, λ1c]` (multiply by Ω for 1/s).
pub fn rates_per_rev(state: [f64; 3], f: &InflowForcing) -> [f64; 3] {
    let [l0, l1s, l1c] = state;
    let w = wake(l0, f.mu, f.mu_z);
    let v_m = ((f.mu * f.mu + w.lambda * (w.lambda + l0)) / w.v_t).max(VT_FLOOR);
    // Rotate the harmonics into wind axes (ψ' = ψ − ψw).
    let (sn, c) = f.downwind_azimuth_rad.sin_cos();
    let to_wind = |s: f64, cc: f64| (s * c - cc * sn, s * sn + cc * c);
    let (l1s_w, l1c_w) = to_wind(l1s, l1c);
    let (cs_w, cc_w) = to_wind(f.c_s, f.c_c);
    // L⁻¹ λ' with L = [[a, 0, k], [0, b, 0], [k, 0, d]].
    let x = (w.skew_rad / 2.0).tan();
    let a = 0.5;
    let k = 15.0 * PI / 64.0 * x;
    let b = 2.0 * (1.0 - x * x);
    let d = 2.0 * (1.0 + x * x);
    let det = a * d - k * k;
    let li0 = (d * l0 - k * l1c_w) / det;
    let li2 = (a * l1c_w - k * l0) / det;
    // b → 0 as χ → π/2 makes the lateral harmonic infinitely stiff; the floor keeps its rate
    // within what a 2 ms RK4 step integrates (it acts only above χ ≈ 82°).
    let li1 = l1s_w / b.max(LATERAL_GAIN_FLOOR);
    let d0 = (f.ct - w.v_t * li0) / M0;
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
    fn forward_flight_longitudinal_gradient_follows_wake_skew() {
        let f = InflowForcing {
            mu: 0.2,
            mu_z: 0.01,
            ct: 0.0075,
            ..Default::default()
        };
        let s = settle(&f, [0.02, 0.0, 0.0]);
        let w = wake(s[0], f.mu, f.mu_z);
        let expected = 15.0 * PI / 32.0 * (w.skew_rad / 2.0).tan();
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
            downwind_azimuth_rad: PI / 2.0,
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
