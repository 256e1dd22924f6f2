//! Doublet time responses of the LPV plant against the nonlinear plant, for `lpv check`: from
//! trim at several speeds on and off the grid, a doublet in each of the six controls, both
//! plants flown open loop with their actuators, and the on-axis response compared over the
//! first seconds.
//!
//! A doublet is +A for [`PULSE_S`] starting at [`DOUBLET_START_S`], then −A for as long,
//! then zero. The compared quantity is the perturbation of the control's on-axis response
//! (A1 → p, B1 → q, Pd → r, θ0 → w, Pa → u, δr → r) from the same plant flown undisturbed
//! from the same trim, so that the nonlinear trim's residual drift (the airframe is
//! unstable, the rotor periodic) cancels. The error is max|Δy_LPV − Δy_NL| / max|Δy_NL| over
//! the window. The rate and heave responses are well damped (subsidences in the paper's
//! Fig. 4); the speed response to Pa integrates into the lightly damped speed mode and is
//! reported but not judged, as is a control without authority at that speed (the rudder in
//! hover, an on-axis peak below [`AUTHORITY_FLOOR`]).
//!
//! Beside each LPV error stands, for scale, that of the same tables with the scheduling frozen
//! at the doublet's trim speed (a linear model about that trim, gravity and kinematics exact):
//! what no interpolation in ρ can remove, the nonlinear plant's own nonlinearity at that
//! amplitude.

use anyhow::{Context, Result};
use sim::controls::Controls;
use sim::integrator::{Propagator, Rk4};
use sim::lpv::EdgePolicy;
use sim::lpv_plant::LpvPlant;
use sim::nonlinear::NonlinearPlant;
use sim::plant::{Environment, Plant, Schedule, TrimFailure};
use sim::trim::{self, TrimCondition};

/// Speeds of the doublets (m/s): hover, cruise and the design speed, and two between nodes of
/// the default grid.
pub const DOUBLET_SPEEDS_M_S: [f64; 5] = [0.0, 15.0, 30.0, 50.0, 68.0];
/// Default amplitude of the judged doublets (deg): small enough that the nonlinear plant's own
/// nonlinearity stays well inside the threshold, as a linear model is judged.
pub const DEFAULT_AMPLITUDE_DEG: f64 = 0.25;
/// Amplitude of the doublets reported beside the judged ones (deg): the size a pilot's input
/// has, where the frozen-linear error shows how far any linear model can follow.
pub const REPORTED_AMPLITUDE_DEG: f64 = 1.0;
/// Largest doublet amplitude accepted (deg).
pub const MAX_AMPLITUDE_DEG: f64 = 5.0;
/// Start of the doublet (s).
const DOUBLET_START_S: f64 = 0.5;
/// Length of each half of the doublet (s).
const PULSE_S: f64 = 1.0;
/// Compared window (s).
pub const WINDOW_S: f64 = 5.0;
/// On-axis peaks below this (m/s or rad/s, per degree of doublet) mean the control has no
/// authority at that speed (the rudder in hover): such a doublet is reported but not judged.
pub(crate) const AUTHORITY_FLOOR: f64 = 0.005;
/// On-axis peaks below this (SI) are round-off (the rudder in hover): their error, a ratio of
/// round-off, is not printed.
const ROUND_OFF_PEAK: f64 = 1e-9;
/// Integration step of both plants (s).
const STEP_S: f64 = 0.002;

/// The on-axis response of each control (index into the rigid-body state u v w p q r) and
/// whether it is judged.
pub(crate) const ON_AXIS: [(usize, &str, bool); 6] = [
    (3, "p", true),  // A1
    (4, "q", true),  // B1
    (5, "r", true),  // Pd
    (2, "w", true),  // θ0
    (0, "u", false), // Pa
    (5, "r", true),  // δr
];

/// One compared doublet.
#[derive(Debug, Clone, PartialEq)]
pub struct Doublet {
    pub airspeed_m_s: f64,
    pub control: &'static str,
    pub response: &'static str,
    /// Peak of the nonlinear on-axis perturbation (m/s or rad/s).
    pub peak: f64,
    /// max|Δy_LPV − Δy_NL| / max|Δy_NL|.
    pub error: f64,
    /// The same with the LPV tables frozen at the trim's ρ (a linear model about the trim).
    pub frozen_error: f64,
    /// Whether the error counts against the threshold.
    pub judged: bool,
    /// The control moves its on-axis response at this speed (peak at least [`AUTHORITY_FLOOR`]
    /// per degree).
    pub authority: bool,
    /// Sample times (s) of the histories, every [`HISTORY_EVERY`] steps.
    pub time_s: Vec<f64>,
    /// On-axis perturbation of the nonlinear and the LPV plant at those times (SI).
    pub nonlinear: Vec<f64>,
    pub lpv: Vec<f64>,
}

/// Steps between the samples kept for the figures (20 Hz).
const HISTORY_EVERY: usize = 25;

/// The doublet value at time `t` for amplitude `amplitude_rad` (rad).
fn doublet(t: f64, amplitude_rad: f64) -> f64 {
    if (DOUBLET_START_S..DOUBLET_START_S + PULSE_S).contains(&t) {
        amplitude_rad
    } else if (DOUBLET_START_S + PULSE_S..DOUBLET_START_S + 2.0 * PULSE_S).contains(&t) {
        -amplitude_rad
    } else {
        0.0
    }
}

/// The body velocity and rates (u v w p q r) after every step of `step_s` (s) over the window,
/// and at its start, flown from `x0` with `trim` controls plus a doublet of `amplitude_rad` on
/// `control` (`None`: undisturbed), the doublet's value at the middle of each step held over it.
pub(crate) fn fly<P: Plant + ?Sized>(
    plant: &P,
    x0: &[f64],
    trim: &Controls,
    env: &Environment,
    control: Option<usize>,
    amplitude_rad: f64,
    step_s: f64,
) -> Vec<[f64; 6]> {
    let mut x = x0.to_vec();
    let mut rk = Rk4::new(x.len());
    let steps = (WINDOW_S / step_s).round() as usize;
    let mut out = Vec::with_capacity(steps + 1);
    let sample = |x: &[f64]| {
        let rb = plant.rigid_body(x);
        [
            rb.vel_body.x,
            rb.vel_body.y,
            rb.vel_body.z,
            rb.omega_body.x,
            rb.omega_body.y,
            rb.omega_body.z,
        ]
    };
    out.push(sample(&x));
    for k in 0..steps {
        let mut u = trim.to_array();
        if let Some(i) = control {
            u[i] += doublet((k as f64 + 0.5) * step_s, amplitude_rad);
        }
        rk.step(plant, &mut x, &Controls::from_array(u), env, step_s);
        out.push(sample(&x));
    }
    out
}

/// The LPV plant with its scheduling frozen at one ρ: a linear model about the trim there
/// (gravity and kinematics exact), integrated by classic RK4.
struct Frozen<'a> {
    lpv: &'a LpvPlant,
    rho: Schedule,
}

impl Plant for Frozen<'_> {
    fn state_len(&self) -> usize {
        self.lpv.state_len()
    }
    fn state_names(&self) -> Vec<String> {
        self.lpv.state_names()
    }
    fn derivative(&self, x: &[f64], u: &Controls, env: &Environment, dx: &mut [f64]) {
        self.lpv.derivative_at(x, u, env, &self.rho, dx);
    }
    fn actuator_positions(&self, x: &[f64]) -> Controls {
        self.lpv.actuator_positions(x)
    }
    fn set_actuator_positions(&self, x: &mut [f64], controls: &Controls) {
        self.lpv.set_actuator_positions(x, controls);
    }
    fn initial_state(
        &self,
        rb: &sim::rigid_body::RigidBodyState,
        controls: &Controls,
        env: &Environment,
    ) -> Vec<f64> {
        self.lpv.initial_state(rb, controls, env)
    }
    fn level_trim(&self, airspeed_m_s: f64) -> Result<(Vec<f64>, Controls), TrimFailure> {
        self.lpv.level_trim(airspeed_m_s)
    }
    fn power_fraction(&self, x: &[f64]) -> Option<f64> {
        self.lpv.power_fraction(x)
    }
    fn schedule(&self, _x: &[f64], _env: &Environment) -> Schedule {
        self.rho
    }
    fn step_s(&self, x: &[f64], env: &Environment) -> f64 {
        self.lpv.step_s(x, env)
    }
}

/// The largest on-axis perturbation of `flown` from `base` against the nonlinear one's, and
/// the perturbation's history at the figure samples.
pub(crate) fn on_axis_error(
    axis: usize,
    nl: &[[f64; 6]],
    nl_base: &[[f64; 6]],
    flown: &[[f64; 6]],
    base: &[[f64; 6]],
) -> (f64, f64, Vec<f64>) {
    let (mut peak, mut diff) = (0.0f64, 0.0f64);
    let mut history = Vec::new();
    for k in 0..nl.len() {
        let d_nl = nl[k][axis] - nl_base[k][axis];
        let d = flown[k][axis] - base[k][axis];
        peak = peak.max(d_nl.abs());
        diff = diff.max((d - d_nl).abs());
        if k % HISTORY_EVERY == 0 {
            history.push(d);
        }
    }
    let error = if peak > 0.0 {
        diff / peak
    } else {
        f64::INFINITY
    };
    (peak, error, history)
}

/// The doublets at one speed.
fn at_speed(
    plant: &NonlinearPlant,
    lpv: &LpvPlant,
    v: f64,
    amplitude_deg: f64,
) -> Result<Vec<Doublet>> {
    let amplitude_rad = amplitude_deg.to_radians();
    let t = trim::trim(plant, &TrimCondition::level(v), None)
        .with_context(|| format!("nonlinear trim at {v} m/s for the doublets"))?;
    let env = t.environment;
    let omega = env
        .rotor_speed_reference_rad_s
        .unwrap_or_else(|| plant.aircraft.drivetrain.reference_rad_s(v.abs()));
    let rho = Schedule {
        airspeed_m_s: v,
        rotor_speed_rad_s: omega,
    };
    let (lpv_x0, lpv_trim) = lpv.trim_at(&rho, EdgePolicy::Clamp)?;
    let frozen = Frozen { lpv, rho };
    let lpv_env = Environment {
        rotor_speed_reference_rad_s: Some(omega),
        ..env
    };
    // The nonlinear plant from its trim, the LPV plant and its frozen copy from theirs.
    let starts: [(&dyn Plant, &[f64], &Controls, &Environment); 3] = [
        (plant, &t.state, &t.controls, &env),
        (lpv, &lpv_x0, &lpv_trim, &lpv_env),
        (&frozen, &lpv_x0, &lpv_trim, &lpv_env),
    ];
    let fly_all = |control: Option<usize>, amplitude_rad: f64| {
        starts.map(|(p, x0, u, e)| fly(p, x0, u, e, control, amplitude_rad, STEP_S))
    };
    let [nl_base, lpv_base, frozen_base] = fly_all(None, 0.0);
    let mut out = Vec::new();
    for (c, &(axis, response, judged)) in ON_AXIS.iter().enumerate() {
        let [nl, lp, fr] = fly_all(Some(c), amplitude_rad);
        let (peak, _, nonlinear) = on_axis_error(axis, &nl, &nl_base, &nl, &nl_base);
        let (_, error, lpv_history) = on_axis_error(axis, &nl, &nl_base, &lp, &lpv_base);
        let (_, frozen_error, _) = on_axis_error(axis, &nl, &nl_base, &fr, &frozen_base);
        let time_s = (0..nl.len())
            .step_by(HISTORY_EVERY)
            .map(|k| k as f64 * STEP_S)
            .collect();
        out.push(Doublet {
            airspeed_m_s: v,
            control: Controls::NAMES[c],
            response,
            peak,
            error,
            frozen_error,
            judged: judged && peak >= AUTHORITY_FLOOR * amplitude_deg,
            authority: peak >= AUTHORITY_FLOOR * amplitude_deg,
            time_s,
            nonlinear,
            lpv: lpv_history,
        });
    }
    Ok(out)
}

impl Doublet {
    /// The error as printed (a percentage, "—" when the peak is round-off) and its remark
    /// (why it is not judged, if it is not).
    pub fn error_text(&self) -> (String, &'static str) {
        let remark = match (self.judged, self.authority) {
            (true, _) => "",
            (false, true) => " (not judged)",
            (false, false) => " (no authority, not judged)",
        };
        if self.peak < ROUND_OFF_PEAK {
            ("—".into(), remark)
        } else {
            (format!("{:.1} %", 100.0 * self.error), remark)
        }
    }
}

/// One figure per speed of `doublets` in `dir`, `lpv_doublets_<V>_m_s.png` / `.svg`: the
/// on-axis perturbation of both plants against time for every control. Returns the paths.
pub fn write_figures(
    dir: &std::path::Path,
    aircraft: &str,
    doublets: &[Doublet],
    amplitude_deg: f64,
) -> Result<Vec<std::path::PathBuf>> {
    use crate::plot::{self, Panel, PanelKind, Series};
    let mut speeds: Vec<f64> = doublets.iter().map(|d| d.airspeed_m_s).collect();
    speeds.dedup();
    let mut written = Vec::new();
    for v in speeds {
        let panels: Vec<Panel> = doublets
            .iter()
            .filter(|d| d.airspeed_m_s == v)
            .map(|d| {
                // Rates in deg/s, velocities in m/s.
                let (scale, unit) = if matches!(d.response, "p" | "q" | "r") {
                    (1f64.to_degrees(), "deg/s")
                } else {
                    (1.0, "m/s")
                };
                let series = |label: &str, y: &[f64]| Series {
                    label: label.into(),
                    x: d.time_s.clone(),
                    y: y.iter().map(|v| v * scale).collect(),
                };
                Panel {
                    title: {
                        let (error, remark) = d.error_text();
                        format!("{} → {}: error {error}{remark}", d.control, d.response)
                    },
                    x_label: "time (s)".into(),
                    y_label: format!("Δ{} ({unit})", d.response),
                    series: vec![series("nonlinear", &d.nonlinear), series("LPV", &d.lpv)],
                    kind: PanelKind::Lines,
                }
            })
            .collect();
        written.extend(plot::write_figure(
            &dir.join(format!("lpv_doublets_{v}_m_s")),
            &format!(
                "{aircraft}: {amplitude_deg}° doublets from trim at {v} m/s, LPV against nonlinear"
            ),
            &panels,
            3,
        )?);
    }
    Ok(written)
}

/// The doublets at every speed of `speeds`, in parallel over speeds.
pub fn compare(
    plant: &NonlinearPlant,
    lpv: &LpvPlant,
    speeds: &[f64],
    amplitude_deg: f64,
) -> Result<Vec<Doublet>> {
    let per_speed = sim::parallel::chunked(speeds, sim::parallel::available_threads(), |chunk| {
        chunk
            .iter()
            .map(|&v| at_speed(plant, lpv, v, amplitude_deg))
            .collect()
    });
    let mut out = Vec::new();
    for r in per_speed {
        out.extend(r?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_doublet_has_zero_mean_and_ends() {
        let dt = 1e-3;
        let n = (WINDOW_S / dt) as usize;
        let a = 0.02;
        let mean: f64 = (0..n).map(|k| doublet(k as f64 * dt, a)).sum::<f64>() * dt;
        assert!(mean.abs() < 1e-9, "{mean}");
        assert_eq!(doublet(DOUBLET_START_S + 0.5 * PULSE_S, a), a);
        assert_eq!(doublet(DOUBLET_START_S + 1.5 * PULSE_S, a), -a);
        assert_eq!(doublet(DOUBLET_START_S + 2.5 * PULSE_S, a), 0.0);
    }

    #[test]
    fn an_error_of_a_round_off_peak_is_not_printed_and_unjudged_ones_say_why() {
        let mut d = Doublet {
            airspeed_m_s: 0.0,
            control: "delta_r",
            response: "r",
            peak: 1e-12,
            error: 1.5e6,
            frozen_error: 1.5e6,
            judged: false,
            authority: false,
            time_s: Vec::new(),
            nonlinear: Vec::new(),
            lpv: Vec::new(),
        };
        assert_eq!(d.error_text(), ("—".into(), " (no authority, not judged)"));
        (d.peak, d.error) = (0.001, 0.009);
        assert_eq!(
            d.error_text(),
            ("0.9 %".into(), " (no authority, not judged)")
        );
        d.authority = true;
        assert_eq!(d.error_text(), ("0.9 %".into(), " (not judged)"));
        d.judged = true;
        assert_eq!(d.error_text(), ("0.9 %".into(), ""));
    }
}
