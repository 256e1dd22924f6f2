//! The air mass: a steady wind plus optional Dryden turbulence (MIL-F-8785C low-altitude
//! model), seeded and advanced by the run loop.
//!
//! The plant derivative does not own the wind: the run loop calls [`Wind::step`] once per
//! control period and hands [`Wind::steady_ned`] and [`Wind::gust_body`] to the derivative,
//! which keeps the derivative a pure function of state and inputs (every RK4 stage of every
//! step in the period sees one wind), and a seed the same gusts whatever step the plant
//! takes.
//!
//! Turbulence (MIL-F-8785C, *Flying Qualities of Piloted Airplanes*, 1980, continuous random
//! turbulence, Dryden form and low-altitude model; the same in MIL-HDBK-1797), at true airspeed
//! V and height above ground h in feet:
//!
//! - scales: L_w = h, L_u = L_v = h/(0.177 + 0.000823·h)^1.2;
//! - intensities: σ_w = 0.1·W20, σ_u = σ_v = σ_w/(0.177 + 0.000823·h)^0.4, with the wind speed
//!   at 20 ft W20 = 15, 30, 45 kt for light, moderate and severe turbulence;
//! - h is floored at 10 ft and capped at 1000 ft (above it the 1000-ft values are kept: the
//!   medium/high-altitude model is not implemented), V is floored at 5 m/s so that the filters
//!   stay defined in hover.
//!
//! The Dryden forms H_u = σ_u·√(2L_u/(πV))/(1 + (L_u/V)s) and
//! H_v,w = σ·√(L/(πV))·(1 + √3(L/V)s)/(1 + (L/V)s)² driven by unit white noise are realised with
//! normalised states whose stationary covariance is the identity, and discretised exactly (zero
//! approximation for a held V and h):
//!
//! - u: z ← a·z + √(1 − a²)·n with a = e^(−ε), ε = V·dt/L_u, output u = σ_u·z (autocorrelation
//!   e^(−V·τ/L_u));
//! - v, w: with ε = V·dt/L, the 2-state transition Φ = e^(−ε)·[[1+ε, ε], [−ε, 1−ε]] and the
//!   noise covariance Q = I − Φ·Φᵀ (exact for a stationary process), output
//!   σ·(½·z₁ + (√3/2)·z₂), whose spectrum is the Dryden transverse spectrum.
//!
//! Because the states are normalised, a change of V, h or intensity rescales the output without
//! a transient. The states start from their stationary distribution, so the turbulence is
//! statistically steady from the first step. The three Dryden components are applied along the
//! body axes (u along x, v along y, w along z, FRD), a common simplification of the standard,
//! which defines them along the mean wind axes.
//!
//! Randomness: a ChaCha8 generator seeded with the run's seed, standard normal draws. The same
//! seed gives the same gust sequence; with turbulence off nothing is drawn and the gusts are
//! exactly zero.

use crate::validate::{self, ConfigError};
use nalgebra::{Matrix2, Vector2, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Metres per foot (international foot, exact).
const M_PER_FT: f64 = 0.3048;
/// Metres per second per knot (international nautical mile per hour, exact).
const M_S_PER_KT: f64 = 1852.0 / 3600.0;
/// Height floor of the low-altitude model (ft), MIL-F-8785C.
const MIN_HEIGHT_FT: f64 = 10.0;
/// Top of the low-altitude model (ft), MIL-F-8785C; the scales are held above it.
const MAX_HEIGHT_FT: f64 = 1000.0;
/// Airspeed floor of the turbulence filters (m/s), so that hover has finite time scales.
const MIN_AIRSPEED_M_S: f64 = 5.0;
/// Accepted steady wind speed (m/s).
const MAX_WIND_SPEED_M_S: f64 = 60.0;
/// Accepted vertical wind (m/s, either direction).
const MAX_VERTICAL_WIND_M_S: f64 = 20.0;

/// Turbulence severity of MIL-F-8785C, by the wind speed at 20 ft.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Turbulence {
    #[default]
    Off,
    /// W20 = 15 kt.
    Light,
    /// W20 = 30 kt.
    Moderate,
    /// W20 = 45 kt.
    Severe,
}

impl Turbulence {
    /// Wind speed at 20 ft, W20 (m/s): 0, 15, 30, 45 kt.
    pub fn w20_m_s(self) -> f64 {
        let kt = match self {
            Self::Off => 0.0,
            Self::Light => 15.0,
            Self::Moderate => 30.0,
            Self::Severe => 45.0,
        };
        kt * M_S_PER_KT
    }
}

/// The wind of a run, as given in a scenario.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WindConfig {
    /// Horizontal steady wind speed (m/s).
    pub speed_m_s: f64,
    /// Direction the wind blows from, degrees clockwise from true north.
    pub from_deg: f64,
    /// Vertical steady wind, positive up (m/s).
    pub vertical_m_s: f64,
    /// Dryden turbulence severity.
    pub turbulence: Turbulence,
}

impl WindConfig {
    /// Checks the ranges: speed 0…60 m/s, direction 0…360°, vertical ±20 m/s.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let k = |n: &str| validate::key("wind", n);
        validate::in_range(&k("speed_m_s"), self.speed_m_s, 0.0, MAX_WIND_SPEED_M_S)?;
        validate::in_range(&k("from_deg"), self.from_deg, 0.0, 360.0)?;
        validate::in_range(
            &k("vertical_m_s"),
            self.vertical_m_s,
            -MAX_VERTICAL_WIND_M_S,
            MAX_VERTICAL_WIND_M_S,
        )?;
        Ok(())
    }
}

/// Steady wind and Dryden turbulence state.
#[derive(Debug, Clone)]
pub struct Wind {
    steady_ned: Vector3<f64>,
    turbulence: Turbulence,
    seed: u64,
    rng: ChaCha8Rng,
    /// Normalised state of the u filter.
    z_u: f64,
    /// Normalised states of the v and w filters.
    z_v: Vector2<f64>,
    z_w: Vector2<f64>,
    /// Intensities σ_u, σ_v, σ_w of the last step (m/s); zero before the first step.
    sigma_m_s: Vector3<f64>,
}

impl Wind {
    /// The wind of `cfg` (already validated) with its turbulence seeded by `seed`.
    pub fn new(cfg: &WindConfig, seed: u64) -> Self {
        let from_rad = cfg.from_deg.to_radians();
        // Blowing from ψ means moving towards ψ + 180°; up is −z in NED.
        let steady_ned = Vector3::new(
            -cfg.speed_m_s * from_rad.cos(),
            -cfg.speed_m_s * from_rad.sin(),
            -cfg.vertical_m_s,
        );
        let mut wind = Self {
            steady_ned,
            turbulence: cfg.turbulence,
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
            z_u: 0.0,
            z_v: Vector2::zeros(),
            z_w: Vector2::zeros(),
            sigma_m_s: Vector3::zeros(),
        };
        wind.reset();
        wind
    }

    /// Restarts the turbulence from the beginning of its seeded sequence.
    pub fn reset(&mut self) {
        self.rng = ChaCha8Rng::seed_from_u64(self.seed);
        self.sigma_m_s = Vector3::zeros();
        if self.turbulence == Turbulence::Off {
            self.z_u = 0.0;
            self.z_v = Vector2::zeros();
            self.z_w = Vector2::zeros();
        } else {
            // Stationary start: the normalised states have unit covariance.
            self.z_u = self.normal();
            self.z_v = Vector2::new(self.normal(), self.normal());
            self.z_w = Vector2::new(self.normal(), self.normal());
        }
    }

    /// Advances the turbulence by `dt_s` at height above ground `height_m` and true airspeed
    /// `airspeed_m_s` (both floored as the module doc says). A `dt_s` that is not positive
    /// leaves the state unchanged.
    pub fn step(&mut self, dt_s: f64, height_m: f64, airspeed_m_s: f64) {
        if self.turbulence == Turbulence::Off || dt_s.is_nan() || dt_s <= 0.0 {
            return;
        }
        let s = DrydenScales::new(self.turbulence, height_m, airspeed_m_s);
        let a_u = (-s.speed_m_s * dt_s / s.length_u_m).exp();
        let noise_u = self.normal();
        self.z_u = a_u * self.z_u + (1.0 - a_u * a_u).sqrt() * noise_u;
        let step_v = TransverseStep::new(s.speed_m_s * dt_s / s.length_v_m);
        let noise_v = Vector2::new(self.normal(), self.normal());
        self.z_v = step_v.transition * self.z_v + step_v.noise_factor * noise_v;
        let step_w = TransverseStep::new(s.speed_m_s * dt_s / s.length_w_m);
        let noise_w = Vector2::new(self.normal(), self.normal());
        self.z_w = step_w.transition * self.z_w + step_w.noise_factor * noise_w;
        self.sigma_m_s = Vector3::new(s.sigma_u_m_s, s.sigma_v_m_s, s.sigma_w_m_s);
    }

    /// Steady air-mass velocity in NED (m/s): a wind from the north moves towards −x.
    pub fn steady_ned(&self) -> Vector3<f64> {
        self.steady_ned
    }

    /// Turbulence velocity (u, v, w) of the air mass along the body axes (m/s): the Dryden
    /// components are applied along body x, y, z (a common simplification). Zero before the
    /// first [`Wind::step`] and always zero with turbulence off.
    pub fn gust_body(&self) -> Vector3<f64> {
        let transverse = |z: &Vector2<f64>| 0.5 * z.x + 0.5 * 3f64.sqrt() * z.y;
        Vector3::new(
            self.sigma_m_s.x * self.z_u,
            self.sigma_m_s.y * transverse(&self.z_v),
            self.sigma_m_s.z * transverse(&self.z_w),
        )
    }

    fn normal(&mut self) -> f64 {
        StandardNormal.sample(&mut self.rng)
    }
}

/// Scale lengths, intensities and the airspeed of the low-altitude Dryden model, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
struct DrydenScales {
    length_u_m: f64,
    length_v_m: f64,
    length_w_m: f64,
    sigma_u_m_s: f64,
    sigma_v_m_s: f64,
    sigma_w_m_s: f64,
    speed_m_s: f64,
}

impl DrydenScales {
    fn new(turbulence: Turbulence, height_m: f64, airspeed_m_s: f64) -> Self {
        // A NaN height or speed falls back to the floor rather than poisoning the filter
        // states, which outlive the step.
        let h_ft = if height_m.is_nan() {
            MIN_HEIGHT_FT
        } else {
            (height_m / M_PER_FT).clamp(MIN_HEIGHT_FT, MAX_HEIGHT_FT)
        };
        let base = 0.177 + 0.000823 * h_ft;
        let length_w_m = h_ft * M_PER_FT;
        let length_u_m = length_w_m / base.powf(1.2);
        let sigma_w_m_s = 0.1 * turbulence.w20_m_s();
        let sigma_u_m_s = sigma_w_m_s / base.powf(0.4);
        Self {
            length_u_m,
            length_v_m: length_u_m,
            length_w_m,
            sigma_u_m_s,
            sigma_v_m_s: sigma_u_m_s,
            sigma_w_m_s,
            speed_m_s: airspeed_m_s.max(MIN_AIRSPEED_M_S),
        }
    }
}

/// Exact one-step discretisation of the normalised transverse Dryden filter for ε = V·dt/L.
struct TransverseStep {
    transition: Matrix2<f64>,
    /// Lower Cholesky factor of the step's noise covariance I − Φ·Φᵀ.
    noise_factor: Matrix2<f64>,
}

impl TransverseStep {
    fn new(eps: f64) -> Self {
        let decay = (-eps).exp();
        let transition = Matrix2::new(1.0 + eps, eps, -eps, 1.0 - eps) * decay;
        let x = 2.0 * eps;
        // Q11 = 1 − e^(−x)(1 + x + x²/2) is the Poisson tail P(N ≥ 3; x) ≈ x³/6, summed as a
        // series for small x where the direct form loses its digits to cancellation.
        let q11 = if x < 0.1 {
            let mut term = x * x * x / 6.0;
            let mut sum = 0.0;
            for n in 4..12 {
                sum += term;
                term *= x / n as f64;
            }
            sum * (-x).exp()
        } else {
            1.0 - (-x).exp() * (1.0 + x + 0.5 * x * x)
        };
        let q12 = 0.5 * x * x * (-x).exp();
        let q22 = -(-x).exp_m1() + (-x).exp() * (x - 0.5 * x * x);
        let l11 = q11.sqrt();
        let l21 = q12 / l11;
        let l22 = (q22 - l21 * l21).max(0.0).sqrt();
        Self {
            transition,
            noise_factor: Matrix2::new(l11, 0.0, l21, l22),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const DT_S: f64 = 0.002;

    fn moderate() -> WindConfig {
        WindConfig {
            turbulence: Turbulence::Moderate,
            ..WindConfig::default()
        }
    }

    fn gusts(cfg: &WindConfig, seed: u64, steps: usize) -> Vec<Vector3<f64>> {
        let mut w = Wind::new(cfg, seed);
        (0..steps)
            .map(|_| {
                w.step(DT_S, 100.0, 30.0);
                w.gust_body()
            })
            .collect()
    }

    #[test]
    fn steady_wind_from_the_east_blows_towards_west() {
        let cfg = WindConfig {
            speed_m_s: 10.0,
            from_deg: 90.0,
            vertical_m_s: 2.0,
            turbulence: Turbulence::Off,
        };
        let mut w = Wind::new(&cfg, 1);
        assert_relative_eq!(
            w.steady_ned(),
            Vector3::new(0.0, -10.0, -2.0),
            epsilon = 1e-12
        );
        let north = WindConfig {
            from_deg: 0.0,
            ..cfg
        };
        assert_relative_eq!(Wind::new(&north, 1).steady_ned().x, -10.0);
        // Turbulence off: gusts are exactly zero, before and after steps.
        assert_eq!(w.gust_body(), Vector3::zeros());
        w.step(DT_S, 100.0, 30.0);
        assert_eq!(w.gust_body(), Vector3::zeros());
    }

    #[test]
    fn same_seed_same_gusts_other_seed_other_gusts_and_reset_restarts() {
        let a = gusts(&moderate(), 7, 1000);
        let b = gusts(&moderate(), 7, 1000);
        let c = gusts(&moderate(), 8, 1000);
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert!(a.iter().all(|g| g.norm() > 0.0));

        let mut w = Wind::new(&moderate(), 7);
        for _ in 0..500 {
            w.step(DT_S, 100.0, 30.0);
        }
        w.reset();
        w.step(DT_S, 100.0, 30.0);
        assert_eq!(w.gust_body(), a[0]);
    }

    #[test]
    fn long_run_matches_dryden_intensities_and_u_correlation() {
        // 10 000 s of flight: the u scale L_u/V is ≈ 8.7 s here, so a long record is needed for
        // the sample σ to be within a few per cent (its relative error is ≈ √(L/(2·V·T))).
        let (h_m, v_m_s) = (100.0, 30.0);
        let steps = 5_000_000;
        let s = DrydenScales::new(Turbulence::Moderate, h_m, v_m_s);
        let mut w = Wind::new(&moderate(), 42);
        let decimation = 10;
        let mut u = Vec::with_capacity(steps / decimation);
        let mut sum_sq = Vector3::zeros();
        for i in 0..steps {
            w.step(DT_S, h_m, v_m_s);
            let g = w.gust_body();
            sum_sq += g.component_mul(&g);
            if i % decimation == 0 {
                u.push(g.x);
            }
        }
        let sigma = (sum_sq / steps as f64).map(f64::sqrt);
        assert_relative_eq!(sigma.x, s.sigma_u_m_s, max_relative = 0.1);
        assert_relative_eq!(sigma.y, s.sigma_v_m_s, max_relative = 0.1);
        assert_relative_eq!(sigma.z, s.sigma_w_m_s, max_relative = 0.1);
        // σ_w = 0.1·W20 and σ_u = σ_w/(0.177 + 0.000823 h)^0.4 at h = 328 ft.
        assert_relative_eq!(s.sigma_w_m_s, 0.1 * 30.0 * M_S_PER_KT, max_relative = 1e-12);
        assert_relative_eq!(s.sigma_u_m_s / s.sigma_w_m_s, 1.379, max_relative = 1e-3);

        let lag = (s.length_u_m / v_m_s / (DT_S * decimation as f64)).round() as usize;
        let mean = u.iter().sum::<f64>() / u.len() as f64;
        let var = u.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / u.len() as f64;
        let cov = u
            .iter()
            .zip(&u[lag..])
            .map(|(a, b)| (a - mean) * (b - mean))
            .sum::<f64>()
            / (u.len() - lag) as f64;
        let rho = cov / var;
        assert!((rho - (-1f64).exp()).abs() < 0.1, "ρ(L_u/V) = {rho}");
    }

    #[test]
    fn transverse_filter_is_the_exact_dryden_process() {
        let c = Vector2::new(0.5, 0.5 * 3f64.sqrt());
        // Autocorrelation cᵀΦ(ξ)c of the normalised process is Dryden's (1 − ξ/2)e^(−ξ).
        for xi in [0.01, 0.3, 1.0, 2.5] {
            let phi = TransverseStep::new(xi).transition;
            assert_relative_eq!(
                c.dot(&(phi * c)),
                (1.0 - xi / 2.0) * (-xi).exp(),
                max_relative = 1e-12
            );
        }
        // Exactness: one step of 2ε equals two steps of ε, in transition and noise covariance,
        // including tiny ε where the series form of the covariance is used.
        for eps in [1e-6, 3e-4, 0.04, 0.7] {
            let one = TransverseStep::new(eps);
            let two = TransverseStep::new(2.0 * eps);
            let q1 = one.noise_factor * one.noise_factor.transpose();
            let q2 = two.noise_factor * two.noise_factor.transpose();
            let composed = one.transition * q1 * one.transition.transpose() + q1;
            assert_relative_eq!(
                one.transition * one.transition,
                two.transition,
                max_relative = 1e-12
            );
            assert_relative_eq!(composed, q2, max_relative = 1e-9);
            assert!(q1[(0, 0)] > 0.0);
        }
    }

    #[test]
    fn low_altitude_scales_follow_the_standard_and_its_limits() {
        let s = DrydenScales::new(Turbulence::Light, 1000.0 * M_PER_FT, 50.0);
        // At 1000 ft the model is isotropic: L_u = L_v = L_w = 1000 ft, σ_u = σ_w.
        assert_relative_eq!(s.length_u_m, 304.8, max_relative = 1e-9);
        assert_relative_eq!(s.length_w_m, 304.8, max_relative = 1e-9);
        assert_relative_eq!(s.sigma_u_m_s, s.sigma_w_m_s, max_relative = 1e-9);
        assert_eq!(DrydenScales::new(Turbulence::Light, 2000.0, 50.0), s);
        // Floors: 10 ft and 5 m/s.
        let hover = DrydenScales::new(Turbulence::Light, 0.0, 0.0);
        assert_relative_eq!(hover.length_w_m, 3.048, max_relative = 1e-9);
        assert_eq!(hover.speed_m_s, MIN_AIRSPEED_M_S);
        assert_eq!(
            DrydenScales::new(Turbulence::Light, f64::NAN, f64::NAN),
            hover
        );
        assert_relative_eq!(Turbulence::Severe.w20_m_s(), 23.15, max_relative = 1e-3);
        assert_relative_eq!(Turbulence::Light.w20_m_s(), 7.717, max_relative = 1e-3);
    }

    #[test]
    fn config_file_form_and_validation() {
        let cfg: WindConfig = toml::from_str(
            r#"
            speed_m_s = 12.0
            from_deg = 270.0
            turbulence = "severe"
            "#,
        )
        .unwrap();
        assert_eq!(cfg.turbulence, Turbulence::Severe);
        assert_eq!(cfg.vertical_m_s, 0.0);
        assert!(cfg.validate().is_ok());
        assert!(toml::from_str::<WindConfig>("gust_m_s = 1.0").is_err());
        assert!(toml::from_str::<WindConfig>(r#"turbulence = "Heavy""#).is_err());

        let nan = WindConfig {
            speed_m_s: f64::NAN,
            ..WindConfig::default()
        };
        assert_eq!(nan.validate().unwrap_err().key(), Some("wind.speed_m_s"));
        let negative = WindConfig {
            speed_m_s: -3.0,
            ..WindConfig::default()
        };
        let e = negative.validate().unwrap_err();
        assert_eq!(e.key(), Some("wind.speed_m_s"));
        assert!(e.to_string().contains("0 to 60"), "{e}");
        let bad_dir = WindConfig {
            from_deg: 361.0,
            ..WindConfig::default()
        };
        assert_eq!(bad_dir.validate().unwrap_err().key(), Some("wind.from_deg"));
        let bad_up = WindConfig {
            vertical_m_s: -25.0,
            ..WindConfig::default()
        };
        assert_eq!(
            bad_up.validate().unwrap_err().key(),
            Some("wind.vertical_m_s")
        );
    }
}
