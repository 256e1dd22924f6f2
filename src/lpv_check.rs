//! The measurement of `lpv check`, as a typed report ([`CheckReport`]): at the grid nodes the
//! qLPV plant's own Jacobian against the tabulated point models; at each swept speed the
//! interpolated trim (X0, U0) against a fresh nonlinear trim and the eigenvalues of the
//! interpolated A against a fresh point model, with, for scale, the point models' own change
//! across that speed (the eigenvalues either side, one against the other: where the modes
//! reorganise within a cell, at a lift curve's corner or the wake skew's kink at hover, no
//! interpolation of the matrices follows them); and the doublets of [`crate::lpv_doublets`].
//! The report judges itself against [`Tolerances`] ([`CheckReport::failures`]); the command
//! prints and plots it ([`crate::lpv_check_output`]).

use crate::lpv_doublets::{self, Doublet};
use crate::progress;
use anyhow::Result;
use nalgebra::{Complex, DMatrix};
use sim::linearize::{LinearizeOptions, central_differences};
use sim::lpv::{EdgePolicy, INPUTS, STATES};
use sim::lpv_plant::{LpvPlant, point_derivative};
use sim::nonlinear::NonlinearPlant;
use sim::plant::{Environment, Schedule};
use sim::point_state::PointState;
use sim::trim::TrimCondition;

/// Eigenvalue errors are relative to |λ| but never to less than this (1/s), so that the
/// heading mode's λ = 0 is compared absolutely.
pub const EIGEN_SCALE_FLOOR_PER_S: f64 = 0.1;
/// Step of every state and input of the Jacobian of the LPV plant.
const JACOBIAN_STEP: f64 = 1e-5;
/// Largest accepted row-relative difference of the plant's Jacobian at a node from its tables
/// (ρ frozen): some ten times the central differences' truncation and round-off there.
pub const GRID_TOLERANCE: f64 = 1e-6;
/// The compared trim quantities: the attitude φ, θ, then the six controls (rad).
pub const TRIM_NAMES: [&str; 8] = ["phi", "theta", "a1", "b1", "pd", "theta0", "pa", "delta_r"];

/// The thresholds of the check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Largest off-grid trim error of any attitude angle or control (deg).
    pub trim_deg: f64,
    /// Largest eigenvalue error, relative to max(|λ|, [`EIGEN_SCALE_FLOOR_PER_S`]) (fraction),
    /// unless the point models' own change across the speed is larger.
    pub eigen: f64,
    /// Largest judged doublet error, relative to the nonlinear on-axis peak (fraction).
    pub doublet: f64,
}

impl Tolerances {
    /// The command's defaults.
    pub const DEFAULT: Tolerances = Tolerances {
        trim_deg: 0.5,
        eigen: 0.1,
        doublet: 0.1,
    };
}

/// Where and how large the doublets of the check are.
#[derive(Debug, Clone, Copy)]
pub struct DoubletPlan<'a> {
    /// Trim speeds (m/s).
    pub speeds: &'a [f64],
    /// Amplitude of the judged doublets (deg).
    pub amplitude_deg: f64,
    /// Amplitude of a second set, reported but not judged (deg), if any.
    pub reported_amplitude_deg: Option<f64>,
}

/// A largest value and the airspeed (m/s) it is at.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Worst {
    pub value: f64,
    pub airspeed_m_s: f64,
}

impl Worst {
    /// Keeps `value` at `airspeed_m_s` when it is larger.
    fn update(&mut self, value: f64, airspeed_m_s: f64) {
        if value > self.value {
            *self = Worst {
                value,
                airspeed_m_s,
            };
        }
    }
}

/// How well the plant reproduces its tables at the grid nodes: the largest row-relative
/// difference of its Jacobian from [A B] ([`sim::lpv::row_relative_difference`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridFit {
    /// With ρ frozen at the node: the tables themselves.
    pub frozen: Worst,
    /// With ρ following the state: also the trim tables' slopes (their consistency with A, B).
    pub free: Worst,
}

/// One swept speed: the interpolated model against a fresh nonlinear trim and point model.
#[derive(Debug, Clone, PartialEq)]
pub struct OffGrid {
    pub airspeed_m_s: f64,
    /// Rotor speed of the fresh trim, on the governor schedule (rad/s).
    pub rotor_speed_rad_s: f64,
    /// LPV and nonlinear trims in the order of [`TRIM_NAMES`] (rad).
    pub lpv: [f64; 8],
    pub nonlinear: [f64; 8],
    /// Largest eigenvalue error of the interpolated A (fraction, see [`eigen_error`]; infinite
    /// when either set of eigenvalues did not converge) and that eigenvalue (1/s).
    pub eigen_error: f64,
    pub eigen_worst: Complex<f64>,
    /// Eigenvalues of the fresh point model (1/s; empty when they did not converge).
    pub eigenvalues: Vec<Complex<f64>>,
    /// The point models' own change across this speed; None at the sweep's ends or without
    /// both neighbours' eigenvalues.
    pub eigen_change: Option<EigenChange>,
}

impl OffGrid {
    /// The eigenvalue error this speed is judged against: the larger of `tolerance` and the
    /// point models' own change across it (the tolerance alone at the sweep's ends).
    pub fn eigen_limit(&self, tolerance: f64) -> f64 {
        self.eigen_change
            .map_or(tolerance, |c| c.fraction.max(tolerance))
    }

    /// The largest trim error (deg) and its quantity.
    pub fn trim_error_deg(&self) -> (f64, &'static str) {
        TRIM_NAMES
            .iter()
            .zip(self.lpv.iter().zip(&self.nonlinear))
            .map(|(name, (l, n))| ((l - n).abs().to_degrees(), *name))
            .fold((0.0, ""), |w, e| if e.0 > w.0 { e } else { w })
    }
}

/// The point models' eigenvalue change across a swept speed: [`eigen_error`] of the models at
/// the speeds either side, one against the other.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EigenChange {
    pub fraction: f64,
    pub below_m_s: f64,
    pub above_m_s: f64,
}

/// The swept speeds: those that trimmed, and why the others did not.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sweep {
    pub rows: Vec<OffGrid>,
    /// (airspeed m/s, the trim's error) of each speed without a nonlinear trim.
    pub untrimmed: Vec<(f64, String)>,
}

/// The doublets of the check: the judged set and the reported one.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Doublets {
    /// Amplitude of the judged set (deg).
    pub amplitude_deg: f64,
    pub judged: Vec<Doublet>,
    /// Amplitude of the reported set (deg) and its doublets (empty without one).
    pub reported_amplitude_deg: Option<f64>,
    pub reported: Vec<Doublet>,
}

impl Doublets {
    /// The largest judged error and its doublet.
    /// (None when no judged error is above zero.)
    pub fn worst_judged(&self) -> Option<&Doublet> {
        let mut worst: Option<&Doublet> = None;
        for d in self.judged.iter().filter(|d| d.judged) {
            if d.error > worst.map_or(0.0, |w| w.error) {
                worst = Some(d);
            }
        }
        worst
    }
}

/// The whole check of a model: what `lpv check` measures.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    pub aircraft_name: String,
    pub grid: GridFit,
    pub sweep: Sweep,
    pub doublets: Doublets,
}

/// The worst eigenvalue error against its limit (see [`OffGrid::eigen_limit`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JudgedEigen {
    /// Error / limit: above 1 fails.
    pub ratio: f64,
    pub airspeed_m_s: f64,
    pub error: f64,
    pub limit: f64,
}

impl Sweep {
    /// The largest trim error (deg), its speed and quantity.
    pub fn worst_trim(&self) -> (Worst, &'static str) {
        let mut worst = (Worst::default(), "");
        for r in &self.rows {
            let (e, name) = r.trim_error_deg();
            if e > worst.0.value {
                worst = (
                    Worst {
                        value: e,
                        airspeed_m_s: r.airspeed_m_s,
                    },
                    name,
                );
            }
        }
        worst
    }

    /// The speed of the largest eigenvalue error (None when no error is above zero).
    pub fn worst_eigen(&self) -> Option<&OffGrid> {
        let mut worst: Option<&OffGrid> = None;
        for r in &self.rows {
            if r.eigen_error > worst.map_or(0.0, |w| w.eigen_error) {
                worst = Some(r);
            }
        }
        worst
    }

    /// The eigenvalue error closest to (or furthest beyond) its limit.
    pub fn worst_judged_eigen(&self, tolerance: f64) -> JudgedEigen {
        let mut worst = JudgedEigen {
            ratio: 0.0,
            airspeed_m_s: 0.0,
            error: 0.0,
            limit: tolerance,
        };
        for r in &self.rows {
            let limit = r.eigen_limit(tolerance);
            if r.eigen_error / limit > worst.ratio {
                worst = JudgedEigen {
                    ratio: r.eigen_error / limit,
                    airspeed_m_s: r.airspeed_m_s,
                    error: r.eigen_error,
                    limit,
                };
            }
        }
        worst
    }
}

impl CheckReport {
    /// Every exceeded threshold, in words (empty: the check passes).
    pub fn failures(&self, tol: &Tolerances) -> Vec<String> {
        let mut failures = Vec::new();
        if self.grid.frozen.value > GRID_TOLERANCE {
            failures.push(format!(
                "grid reproduction error {:.2e} > {GRID_TOLERANCE:e}",
                self.grid.frozen.value
            ));
        }
        let (trim, _) = self.sweep.worst_trim();
        if trim.value > tol.trim_deg {
            failures.push(format!("trim error {:.3}° > {}°", trim.value, tol.trim_deg));
        }
        let eigen = self.sweep.worst_judged_eigen(tol.eigen);
        if eigen.ratio > 1.0 {
            failures.push(format!(
                "eigenvalue error {:.1} % > {:.1} % at {} m/s (the larger of {} % and the point \
                 models' own change there)",
                100.0 * eigen.error,
                100.0 * eigen.limit,
                eigen.airspeed_m_s,
                100.0 * tol.eigen
            ));
        }
        if let Some(d) = self.doublets.worst_judged()
            && d.error > tol.doublet
        {
            failures.push(format!(
                "doublet error {:.1} % > {} %",
                100.0 * d.error,
                100.0 * tol.doublet
            ));
        }
        if !self.sweep.untrimmed.is_empty() {
            let tried = self.sweep.rows.len() + self.sweep.untrimmed.len();
            failures.push(format!(
                "{} of {tried} speeds did not trim",
                self.sweep.untrimmed.len()
            ));
        }
        failures
    }
}

/// One-to-one nearest matching (greedy over all pairs by distance); the largest error of a
/// reference eigenvalue, relative to max(|λ|, [`EIGEN_SCALE_FLOOR_PER_S`]), and that λ.
pub fn eigen_error(reference: &[Complex<f64>], other: &[Complex<f64>]) -> (f64, Complex<f64>) {
    let mut worst = (0.0, Complex::new(0.0, 0.0));
    for (i, j) in sim::modes::match_nearest(reference, other) {
        let e = (reference[i] - other[j]).norm() / reference[i].norm().max(EIGEN_SCALE_FLOOR_PER_S);
        if e > worst.0 {
            worst = (e, reference[i]);
        }
    }
    worst
}

/// The plant's own Jacobian at every grid node against its tables, at frozen and at free
/// scheduling.
pub fn grid_fit(lpv: &LpvPlant) -> Result<GridFit> {
    let mut fit = GridFit {
        frozen: Worst::default(),
        free: Worst::default(),
    };
    for (k, n) in lpv.model.nodes.iter().enumerate() {
        let (x0, ta, tb) = lpv.node_tables(k);
        let env = Environment {
            rotor_speed_reference_rad_s: Some(n.rotor_speed_rad_s),
            ..Environment::free_air()
        };
        let rho = Schedule {
            airspeed_m_s: n.airspeed_m_s,
            rotor_speed_rad_s: n.rotor_speed_rad_s,
        };
        for (frozen, worst) in [(true, &mut fit.frozen), (false, &mut fit.free)] {
            let (a, b) = central_differences(
                |z, u| point_derivative(lpv, z, u, &env, frozen.then_some(&rho)),
                &x0,
                n.u0.as_slice(),
                &vec![JACOBIAN_STEP; x0.len()],
                &[JACOBIAN_STEP; INPUTS],
            )?;
            worst.update(
                sim::lpv::row_relative_difference(&ta, &tb, &a, &b),
                n.airspeed_m_s,
            );
        }
    }
    Ok(fit)
}

/// A trim in the order of [`TRIM_NAMES`]: φ, θ (rad), then the six controls (rad).
fn trim_row(roll_rad: f64, pitch_rad: f64, controls: &[f64]) -> [f64; 8] {
    let mut row = [0.0; 8];
    row[0] = roll_rad;
    row[1] = pitch_rad;
    row[2..].copy_from_slice(controls);
    row
}

/// Fresh nonlinear trims and point models at `speeds` (on the rotor-speed schedule) against
/// the model interpolated there.
pub fn sweep(lpv: &LpvPlant, plant: &NonlinearPlant, speeds: &[f64]) -> Result<Sweep> {
    let m = &lpv.model;
    let conditions: Vec<TrimCondition> = speeds.iter().map(|&v| TrimCondition::level(v)).collect();
    let fresh = progress::point_models(
        plant,
        &conditions,
        &LinearizeOptions::default(),
        "lpv check",
    );
    let mut out = Sweep::default();
    for (c, r) in conditions.iter().zip(fresh) {
        let v = c.airspeed_m_s;
        let pm = match r {
            Ok(pm) => pm,
            Err(e) => {
                out.untrimmed.push((v, e.to_string()));
                continue;
            }
        };
        let omega = pm
            .trim
            .environment
            .rotor_speed_reference_rad_s
            .unwrap_or_else(|| plant.aircraft.drivetrain.reference_rad_s(v.abs()));
        // The grid's rotor speeds are the schedule's ends: clamp the last-bit excursions there.
        let i = m.interpolate(v, omega, EdgePolicy::Clamp)?;
        let l = trim_row(
            i.x0[PointState::ROLL],
            i.x0[PointState::PITCH],
            i.u0.as_slice(),
        );
        let nl = trim_row(
            pm.trim.roll_rad,
            pm.trim.pitch_rad,
            &pm.trim.controls.to_array(),
        );
        let ev_lpv =
            sim::linearize::eigenvalues(&DMatrix::from_fn(STATES, STATES, |r, c| i.a[(r, c)]));
        let ev_nl = pm.model.eigenvalues();
        let (eigen_error, eigen_worst) = match (&ev_nl, ev_lpv) {
            (Some(a), Some(b)) => eigen_error(a, &b),
            _ => (f64::INFINITY, Complex::new(f64::NAN, f64::NAN)),
        };
        out.rows.push(OffGrid {
            airspeed_m_s: v,
            rotor_speed_rad_s: omega,
            lpv: l,
            nonlinear: nl,
            eigen_error,
            eigen_worst,
            eigenvalues: ev_nl.unwrap_or_default(),
            eigen_change: None,
        });
    }
    let rows = &mut out.rows;
    for i in 1..rows.len().saturating_sub(1) {
        let (below, above) = (&rows[i - 1], &rows[i + 1]);
        if !below.eigenvalues.is_empty() && !above.eigenvalues.is_empty() {
            rows[i].eigen_change = Some(EigenChange {
                fraction: eigen_error(&below.eigenvalues, &above.eigenvalues).0,
                below_m_s: below.airspeed_m_s,
                above_m_s: above.airspeed_m_s,
            });
        }
    }
    Ok(out)
}

/// Doublets, LPV against nonlinear, open loop from trim: the judged set, then the reported one.
pub fn doublets(lpv: &LpvPlant, plant: &NonlinearPlant, plan: &DoubletPlan) -> Result<Doublets> {
    Ok(Doublets {
        amplitude_deg: plan.amplitude_deg,
        judged: lpv_doublets::compare(plant, lpv, plan.speeds, plan.amplitude_deg)?,
        reported_amplitude_deg: plan.reported_amplitude_deg,
        reported: match plan.reported_amplitude_deg {
            Some(a) => lpv_doublets::compare(plant, lpv, plan.speeds, a)?,
            None => Vec::new(),
        },
    })
}

/// The whole check of an LPV plant: grid nodes, the sweep at `speeds`, the doublets of `plan`.
pub fn run(lpv: &LpvPlant, speeds: &[f64], plan: &DoubletPlan) -> Result<CheckReport> {
    let grid = grid_fit(lpv)?;
    let plant = NonlinearPlant::new(lpv.aircraft.clone());
    let sweep = sweep(lpv, &plant, speeds)?;
    let doublets = doublets(lpv, &plant, plan)?;
    Ok(CheckReport {
        aircraft_name: lpv.model.provenance.aircraft_name.clone(),
        grid,
        sweep,
        doublets,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::aircraft::Aircraft;
    use sim::grid::{Grid, RawGrid};
    use sim::lpv::{LpvModel, Provenance};

    #[test]
    fn eigenvalues_are_matched_one_to_one() {
        let r = [
            Complex::new(-1.0, 2.0),
            Complex::new(-1.0, -2.0),
            Complex::new(0.0, 0.0),
        ];
        let o = [
            Complex::new(-1.0, -2.2),
            Complex::new(0.01, 0.0),
            Complex::new(-1.0, 2.2),
        ];
        let (e, at) = eigen_error(&r, &o);
        assert!((e - 0.1).abs() < 1e-12, "{e} at {at}");
        // Two reference values near one other value: the second must take the far one.
        let r = [Complex::new(-1.0, 0.0), Complex::new(-1.01, 0.0)];
        let o = [Complex::new(-1.0, 0.0), Complex::new(-3.0, 0.0)];
        assert!(eigen_error(&r, &o).0 > 1.9);
    }

    /// A report with every figure just inside its threshold passes; each one moved just past
    /// it fails, naming it; an eigenvalue error above the tolerance passes where the point
    /// models change more across the speed, and fails where they change less.
    #[test]
    fn the_judgement_names_each_exceeded_threshold() {
        let tol = Tolerances::DEFAULT;
        let row = |v: f64, theta0_deg: f64, eigen: f64, change: Option<f64>| OffGrid {
            airspeed_m_s: v,
            rotor_speed_rad_s: 33.3,
            lpv: [0.0, 0.0, 0.0, 0.0, 0.0, theta0_deg.to_radians(), 0.0, 0.0],
            nonlinear: [0.0; 8],
            eigen_error: eigen,
            eigen_worst: Complex::new(-1.0, 0.0),
            eigenvalues: Vec::new(),
            eigen_change: change.map(|fraction| EigenChange {
                fraction,
                below_m_s: v - 1.0,
                above_m_s: v + 1.0,
            }),
        };
        let doublet = |error: f64, judged: bool| Doublet {
            airspeed_m_s: 15.0,
            control: "theta0",
            response: "w",
            peak: 0.1,
            error,
            frozen_error: 0.01,
            judged,
            authority: true,
            time_s: Vec::new(),
            nonlinear: Vec::new(),
            lpv: Vec::new(),
        };
        let good = CheckReport {
            aircraft_name: "x3".into(),
            grid: GridFit {
                frozen: Worst {
                    value: 0.9e-6,
                    airspeed_m_s: 5.0,
                },
                free: Worst {
                    value: 0.3,
                    airspeed_m_s: 5.0,
                },
            },
            sweep: Sweep {
                rows: vec![
                    row(4.0, 0.49, 0.09, None),
                    row(5.0, 0.1, 0.3, Some(0.31)),
                    row(6.0, 0.1, 0.05, None),
                ],
                untrimmed: Vec::new(),
            },
            doublets: Doublets {
                amplitude_deg: 0.25,
                judged: vec![doublet(0.099, true), doublet(0.5, false)],
                reported_amplitude_deg: None,
                reported: Vec::new(),
            },
        };
        assert_eq!(good.failures(&tol), Vec::<String>::new());
        let fails = |f: &dyn Fn(&mut CheckReport), what: &str| {
            let mut r = good.clone();
            f(&mut r);
            let failures = r.failures(&tol);
            assert_eq!(failures.len(), 1, "{failures:?}");
            assert!(failures[0].starts_with(what), "{failures:?}");
        };
        fails(&|r| r.grid.frozen.value = 1.1e-6, "grid reproduction");
        fails(
            &|r| r.sweep.rows[0].lpv[5] = 0.51_f64.to_radians(),
            "trim error",
        );
        fails(&|r| r.sweep.rows[2].eigen_error = 0.11, "eigenvalue error");
        fails(
            &|r| r.sweep.rows[1].eigen_change.as_mut().unwrap().fraction = 0.29,
            "eigenvalue",
        );
        fails(&|r| r.doublets.judged[0].error = 0.101, "doublet error");
        fails(
            &|r| r.sweep.untrimmed.push((7.0, "no".into())),
            "1 of 4 speeds",
        );
        // The judged eigenvalue is the one nearest its limit, not the largest error.
        let judged = good.sweep.worst_judged_eigen(tol.eigen);
        assert_eq!((judged.airspeed_m_s, judged.limit), (5.0, 0.31));
        assert_eq!(good.sweep.worst_eigen().unwrap().airspeed_m_s, 5.0);
    }

    /// The check on a small grid of the default grid's nodes (hover to 10 m/s, where the rotor
    /// speed is constant), swept every 1 m/s, with doublets between nodes: within the
    /// command's thresholds (the default grid's nodes there are 5 m/s apart, as these).
    #[test]
    fn the_check_passes_its_thresholds_on_a_reduced_grid() {
        let plant = NonlinearPlant::new(Aircraft::default_aircraft());
        let grid = Grid::from_raw(&RawGrid {
            airspeed_m_s: vec![0.0, 5.0, 10.0],
            rotor_speed_rpm: vec![318.0],
        })
        .unwrap();
        let model = LpvModel::build(
            &plant,
            &grid,
            Provenance::new("x3", "test", "2026-01-01"),
            sim::parallel::available_threads(),
            &|| {},
        )
        .unwrap();
        let lpv = LpvPlant::new(model, plant.aircraft);
        let speeds: Vec<f64> = (0..=10).map(f64::from).collect();
        let report = run(
            &lpv,
            &speeds,
            &DoubletPlan {
                speeds: &[7.0],
                amplitude_deg: lpv_doublets::DEFAULT_AMPLITUDE_DEG,
                reported_amplitude_deg: None,
            },
        )
        .unwrap();
        let failures = report.failures(&Tolerances::DEFAULT);
        assert!(
            failures.is_empty(),
            "{failures:?}\n{}",
            crate::lpv_check_output::text(&report, &Tolerances::DEFAULT)
        );
        // Every speed trimmed and compared; the point models' change across every speed but
        // the sweep's ends; six doublets, the judged ones with authority.
        assert_eq!(report.sweep.rows.len(), speeds.len());
        for (i, r) in report.sweep.rows.iter().enumerate() {
            let end = i == 0 || i == speeds.len() - 1;
            assert_eq!(r.eigen_change.is_none(), end, "{} m/s", r.airspeed_m_s);
            assert_eq!(r.eigenvalues.len(), STATES, "{} m/s", r.airspeed_m_s);
        }
        assert_eq!(report.doublets.judged.len(), 6);
        assert!(report.doublets.worst_judged().is_some());
        // The figures: the tables and one figure of doublet time histories per speed.
        let dir = std::env::temp_dir().join(format!("lpv-check-{}", std::process::id()));
        crate::lpv_check_output::write(&report, &dir).unwrap();
        let csv_rows = csv::Reader::from_path(dir.join("lpv_check.csv"))
            .unwrap()
            .records()
            .count();
        assert_eq!(csv_rows, speeds.len());
        for f in [
            "lpv_doublets.csv",
            "lpv_check.png",
            "lpv_doublets_7_m_s.svg",
        ] {
            assert!(dir.join(f).is_file(), "{f}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
