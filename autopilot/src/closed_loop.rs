//! Frozen-point analysis of the SCAS: closed-loop eigenvalues and damping, and the classical
//! broken-loop gain and phase margins of every command channel.
//!
//! The plant is a design model ([`DesignModel`]: point model, first-order actuators, yaw split,
//! integrators) and the law v = G x the gains at that point ([`law_matrix`]). Loop j is broken at
//! the input of channel j's actuators with every other channel closed: with A_j = A + Σ_{k≠j}
//! b_k g_k, the loop transfer is L_j(s) = −g_j (sI − A_j)⁻¹ b_j (negative-feedback convention,
//! closing gives 1 + L_j = 0). Its frequency response is sampled on a logarithmic grid and the
//! crossings interpolated: the gain margin is the smallest |20 log₁₀ |L|| where L crosses the
//! negative real axis (upward or downward, whichever is nearer), the phase margin the smallest
//! angle between L and −1 where |L| = 1. A loop that never crosses has an infinite margin.
//!
//! [`law_matrix`]: crate::design::law_matrix

use crate::design::{DesignModel, law_matrix};
use crate::gains::{CHANNEL_COUNT, CHANNELS, GainSchedule};
use nalgebra::{Complex, DMatrix, DVector, SVector};
use sim::aircraft::Aircraft;
use sim::lpv::{InputMatrix, STATES, StateMatrix};

/// Frequency range of the margin sweep (rad/s).
const FREQUENCY_RANGE_RAD_S: (f64, f64) = (1e-3, 1e3);
/// Samples of the sweep (log-spaced).
const FREQUENCY_SAMPLES: usize = 900;
/// Eigenvalues with |Im| below this (rad/s) count as real (not oscillatory).
const OSCILLATORY_IM_FLOOR_RAD_S: f64 = 1e-6;
/// A pole whose real part is above −this (1/s) is on the imaginary axis, not stable: an
/// uncontrollable integrator of the closed loop computes as ±1e-12 by rounding alone, on either
/// side of zero (a time constant of 10⁶ s is no stability a flight can use).
pub const ON_AXIS_PER_S: f64 = 1e-6;

/// Pass/fail thresholds of the closed-loop check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    /// Smallest damping ratio of any oscillatory closed-loop mode.
    pub min_damping: f64,
    /// Smallest gain margin of any loop (dB).
    pub min_gain_margin_db: f64,
    /// Smallest phase margin of any loop (deg).
    pub min_phase_margin_deg: f64,
}

impl Default for Thresholds {
    /// The thresholds: ζ ≥ 0.35, 6 dB, 45°.
    fn default() -> Self {
        Self {
            min_damping: 0.35,
            min_gain_margin_db: 6.0,
            min_phase_margin_deg: 45.0,
        }
    }
}

/// The margins of one broken loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopMargins {
    /// Smallest |gain margin| (dB); +∞ when L never crosses the negative real axis.
    pub gain_margin_db: f64,
    /// Where (rad/s); NaN when infinite.
    pub gain_crossover_rad_s: f64,
    /// Smallest phase margin (deg); +∞ when |L| never crosses 1.
    pub phase_margin_deg: f64,
    /// Where (rad/s); NaN when infinite.
    pub phase_crossover_rad_s: f64,
}

/// The analysis of one frozen point.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoop {
    pub eigenvalues: Vec<Complex<f64>>,
    /// Largest real part (1/s).
    pub spectral_abscissa: f64,
    /// Smallest damping ratio of the oscillatory modes (1 when there are none).
    pub min_damping: f64,
    /// The eigenvalue with that damping.
    pub least_damped: Complex<f64>,
    /// Per channel, in [`CHANNELS`] order.
    pub margins: [LoopMargins; CHANNEL_COUNT],
}

impl ClosedLoop {
    /// Smallest gain margin over the loops (dB) and its channel.
    pub fn worst_gain_margin(&self) -> (f64, &'static str) {
        self.margins
            .iter()
            .zip(CHANNELS)
            .map(|(m, c)| (m.gain_margin_db, c))
            .fold(
                (f64::INFINITY, CHANNELS[0]),
                |a, b| if b.0 < a.0 { b } else { a },
            )
    }

    /// Smallest phase margin over the loops (deg) and its channel.
    pub fn worst_phase_margin(&self) -> (f64, &'static str) {
        self.margins
            .iter()
            .zip(CHANNELS)
            .map(|(m, c)| (m.phase_margin_deg, c))
            .fold(
                (f64::INFINITY, CHANNELS[0]),
                |a, b| if b.0 < a.0 { b } else { a },
            )
    }

    /// What fails the thresholds, in words (empty: passes).
    pub fn failures(&self, t: &Thresholds) -> Vec<String> {
        let mut out = Vec::new();
        if self.spectral_abscissa.is_nan() || self.spectral_abscissa >= -ON_AXIS_PER_S {
            out.push(format!(
                "unstable: max Re λ = {:.4} 1/s",
                self.spectral_abscissa
            ));
        }
        if self.min_damping.is_nan() || self.min_damping < t.min_damping {
            out.push(format!(
                "damping ζ = {:.3} < {} at λ = {:.3}{:+.3}i",
                self.min_damping, t.min_damping, self.least_damped.re, self.least_damped.im
            ));
        }
        for (m, c) in self.margins.iter().zip(CHANNELS) {
            if m.gain_margin_db.is_nan() || m.gain_margin_db < t.min_gain_margin_db {
                out.push(format!(
                    "{c} loop: gain margin {:.2} dB < {} dB at {:.3} rad/s",
                    m.gain_margin_db, t.min_gain_margin_db, m.gain_crossover_rad_s
                ));
            }
            if m.phase_margin_deg.is_nan() || m.phase_margin_deg < t.min_phase_margin_deg {
                out.push(format!(
                    "{c} loop: phase margin {:.1}° < {}° at {:.3} rad/s",
                    m.phase_margin_deg, t.min_phase_margin_deg, m.phase_crossover_rad_s
                ));
            }
        }
        out
    }
}

/// Damping ratio of an eigenvalue (1 for λ = 0).
pub fn damping(l: Complex<f64>) -> f64 {
    let n = l.norm();
    if n == 0.0 { 1.0 } else { -l.re / n }
}

/// The closed-loop poles of `model` under the law v = `g` x: the spectral abscissa (1/s) and
/// the least damped oscillatory pole with its damping (1 and 0 when none is oscillatory).
/// `None` when the eigenvalues cannot be computed (non-finite entries).
pub fn poles(model: &DesignModel, g: &DMatrix<f64>) -> Option<(f64, f64, Complex<f64>)> {
    let eigenvalues = sim::linearize::eigenvalues(&model.closed(g))?;
    Some(pole_figures(&eigenvalues))
}

fn pole_figures(eigenvalues: &[Complex<f64>]) -> (f64, f64, Complex<f64>) {
    let spectral_abscissa = eigenvalues
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max);
    let (min_damping, least_damped) = eigenvalues
        .iter()
        .filter(|l| l.im.abs() > OSCILLATORY_IM_FLOOR_RAD_S)
        .map(|&l| (damping(l), l))
        .fold(
            (1.0, Complex::new(0.0, 0.0)),
            |a, b| if b.0 < a.0 { b } else { a },
        );
    (spectral_abscissa, min_damping, least_damped)
}

/// Closed-loop eigenvalues and broken-loop margins of `model` under the law v = `g` x.
/// `None` when the eigenvalues cannot be computed (non-finite entries).
pub fn analyse(model: &DesignModel, g: &DMatrix<f64>) -> Option<ClosedLoop> {
    let acl = model.closed(g);
    let eigenvalues = sim::linearize::eigenvalues(&acl)?;
    let (spectral_abscissa, min_damping, least_damped) = pole_figures(&eigenvalues);
    let margins = std::array::from_fn(|j| loop_margins(model, g, j));
    Some(ClosedLoop {
        eigenvalues,
        spectral_abscissa,
        min_damping,
        least_damped,
        margins,
    })
}

/// A frozen point of the LPV model or of a fresh linearisation: (A, B) about the trim x0 at
/// rotor speed Ω; the SCAS's gains are read at x0's scheduling speed
/// ([`sim::schedule::of_point_trim`]), as in flight.
#[derive(Debug, Clone, Copy)]
pub struct FrozenPoint<'a> {
    pub a: &'a StateMatrix,
    pub b: &'a InputMatrix,
    pub x0: &'a SVector<f64, STATES>,
    pub rotor_speed_rad_s: f64,
}

/// The SCAS with `gains` on a frozen point model of `aircraft`, with every actuator or
/// re-allocated without the `lost` one.
pub fn analyse_point(
    point: FrozenPoint,
    aircraft: &Aircraft,
    gains: &GainSchedule,
    lost: Option<usize>,
) -> Option<ClosedLoop> {
    let model = DesignModel::new(point.a, point.b, point.x0, aircraft, lost);
    let s = gains.at_without(lost, model.airspeed_m_s, point.rotor_speed_rad_s);
    analyse(&model, &law_matrix(&s.feedback_gain, &s.integral_gain))
}

/// The frequency response L_j(jω) of loop j at the sweep's frequencies.
pub fn loop_response(model: &DesignModel, g: &DMatrix<f64>, j: usize) -> Vec<(f64, Complex<f64>)> {
    let n = model.a.nrows();
    let bj = model.b.column(j).clone_owned();
    let gj = g.row(j).clone_owned();
    // A_j: every channel but j closed.
    let aj = &acl_without(model, g, j);
    let (lo, hi) = FREQUENCY_RANGE_RAD_S;
    let bjc: DVector<Complex<f64>> = bj.map(|v| Complex::new(v, 0.0));
    (0..FREQUENCY_SAMPLES)
        .map(|k| {
            let w = lo * (hi / lo).powf(k as f64 / (FREQUENCY_SAMPLES - 1) as f64);
            let m = DMatrix::from_fn(n, n, |r, c| {
                let d = if r == c {
                    Complex::new(0.0, w)
                } else {
                    Complex::new(0.0, 0.0)
                };
                d - Complex::new(aj[(r, c)], 0.0)
            });
            let l = match m.lu().solve(&bjc) {
                Some(x) => -(0..n).map(|i| x[i] * gj[i]).sum::<Complex<f64>>(),
                None => Complex::new(f64::INFINITY, 0.0),
            };
            (w, l)
        })
        .collect()
}

fn acl_without(model: &DesignModel, g: &DMatrix<f64>, j: usize) -> DMatrix<f64> {
    let mut gj = g.clone();
    gj.row_mut(j).fill(0.0);
    model.closed(&gj)
}

/// Gain and phase margins of loop j (see the module docs).
pub fn loop_margins(model: &DesignModel, g: &DMatrix<f64>, j: usize) -> LoopMargins {
    margins_of(&loop_response(model, g, j))
}

/// Margins from a sampled frequency response (ω ascending).
pub fn margins_of(response: &[(f64, Complex<f64>)]) -> LoopMargins {
    let mut m = LoopMargins {
        gain_margin_db: f64::INFINITY,
        gain_crossover_rad_s: f64::NAN,
        phase_margin_deg: f64::INFINITY,
        phase_crossover_rad_s: f64::NAN,
    };
    for pair in response.windows(2) {
        let ((w0, l0), (w1, l1)) = (pair[0], pair[1]);
        if !(l0.is_finite() && l1.is_finite()) {
            continue;
        }
        // Negative real axis crossing.
        if (l0.im <= 0.0) != (l1.im <= 0.0) {
            let t = l0.im / (l0.im - l1.im);
            let l = l0 + (l1 - l0) * t;
            if l.re < 0.0 {
                let gm = (20.0 * l.norm().log10()).abs();
                if gm < m.gain_margin_db {
                    m.gain_margin_db = gm;
                    m.gain_crossover_rad_s = w0 + (w1 - w0) * t;
                }
            }
        }
        // Unit-circle crossing (interpolated in log |L|).
        let (a0, a1) = (l0.norm().ln(), l1.norm().ln());
        if (a0 <= 0.0) != (a1 <= 0.0) {
            let t = a0 / (a0 - a1);
            let l = l0 + (l1 - l0) * t;
            let pm = 180.0 - l.arg().to_degrees().abs();
            if pm < m.phase_margin_deg {
                m.phase_margin_deg = pm;
                m.phase_crossover_rad_s = w0 + (w1 - w0) * t;
            }
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// L(s) = k / (s (s + 1)(s + 2)): phase crossover at √2 rad/s with |L| = k/6.
    fn third_order_response(k: f64) -> Vec<(f64, Complex<f64>)> {
        (0..4000)
            .map(|i| {
                let w = 1e-2 * (1e4_f64).powf(i as f64 / 3999.0);
                let s = Complex::new(0.0, w);
                (w, Complex::new(k, 0.0) / (s * (s + 1.0) * (s + 2.0)))
            })
            .collect()
    }

    #[test]
    fn margins_of_a_known_loop() {
        let m = margins_of(&third_order_response(1.5));
        // GM = 20 log10(6 / 1.5) = 12.04 dB at √2 rad/s.
        assert!(
            (m.gain_margin_db - 20.0 * 4.0_f64.log10()).abs() < 1e-3,
            "{m:?}"
        );
        assert!((m.gain_crossover_rad_s - 2.0_f64.sqrt()).abs() < 1e-3);
        // Phase margin: |L(jω)| = 1 where ω² (ω² + 1)(ω² + 4) = k²; PM = 180 − 90 − atan ω − atan(ω/2).
        let wc = {
            let (mut lo, mut hi) = (0.01_f64, 10.0_f64);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                let f = mid * mid * (mid * mid + 1.0) * (mid * mid + 4.0) - 1.5 * 1.5;
                if f > 0.0 { hi = mid } else { lo = mid }
            }
            lo
        };
        let pm = 90.0 - wc.atan().to_degrees() - (wc / 2.0).atan().to_degrees();
        assert!(
            (m.phase_margin_deg - pm).abs() < 0.05,
            "{} vs {pm}",
            m.phase_margin_deg
        );
        // Above k = 6 the loop is unstable: the margin is the downward one, still |GM|.
        let m = margins_of(&third_order_response(12.0));
        assert!((m.gain_margin_db - 20.0 * 2.0_f64.log10()).abs() < 1e-3);
    }

    #[test]
    fn a_loop_that_never_crosses_has_infinite_margins() {
        let resp: Vec<_> = (0..100)
            .map(|i| {
                let w = 0.1 * i as f64 + 0.1;
                (w, Complex::new(0.5, 0.0) / Complex::new(1.0, w))
            })
            .collect();
        let m = margins_of(&resp);
        assert!(m.gain_margin_db.is_infinite() && m.phase_margin_deg.is_infinite());
    }

    #[test]
    fn failures_name_the_quantity_and_the_loop() {
        let good = LoopMargins {
            gain_margin_db: f64::INFINITY,
            gain_crossover_rad_s: f64::NAN,
            phase_margin_deg: 60.0,
            phase_crossover_rad_s: 2.0,
        };
        let mut cl = ClosedLoop {
            eigenvalues: vec![Complex::new(-1.0, 1.0), Complex::new(-1.0, -1.0)],
            spectral_abscissa: -1.0,
            min_damping: std::f64::consts::FRAC_1_SQRT_2,
            least_damped: Complex::new(-1.0, 1.0),
            margins: [good; CHANNEL_COUNT],
        };
        let t = Thresholds::default();
        assert!(cl.failures(&t).is_empty());
        cl.margins[2].phase_margin_deg = 40.0;
        cl.margins[4].gain_margin_db = 5.0;
        cl.min_damping = 0.2;
        cl.spectral_abscissa = 0.01;
        let f = cl.failures(&t);
        assert_eq!(f.len(), 4, "{f:?}");
        assert!(f[0].starts_with("unstable"));
        assert!(f[1].starts_with("damping ζ = 0.200"));
        assert!(
            f.iter()
                .any(|s| s.starts_with("yaw loop: phase margin 40.0°"))
        );
        assert!(
            f.iter()
                .any(|s| s.starts_with("pa loop: gain margin 5.00 dB"))
        );
        assert_eq!(cl.worst_phase_margin(), (40.0, "yaw"));
        assert_eq!(cl.worst_gain_margin(), (5.0, "pa"));
    }

    #[test]
    fn damping_of_eigenvalues() {
        assert!((damping(Complex::new(-1.0, 1.0)) - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
        assert_eq!(damping(Complex::new(0.5, 0.0)), -1.0);
    }
}
