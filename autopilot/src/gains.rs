//! The SCAS gain schedule: the gains the design ([`crate::design`]) computes at every node of the
//! LPV model's (V, Ω) grid, the trim feed-forward (X0, U0) they belong to, the design weights
//! and where it all came from — one TOML file, validated at load, interpolated in flight.
//!
//! # Layout
//! - **Command channels** ([`CHANNELS`]): A1, B1, the yaw command c (split into Pd = k_pd(V)·c
//!   and δr = k_r(V)·c by the aircraft's `[trim]` factors), θ0, Pa.
//! - **Feedback** ([`FEEDBACK`] = 15 columns): the perturbations of the nine point states
//!   [u v w p q r φ θ ψ] (m/s, rad/s, rad) from their targets, then of the six actuator
//!   positions [A1 B1 Pd θ0 Pa δr] (rad) from the trim controls.
//! - **Integrators** ([`TRACKED`] = 4 columns): the tracking errors of the heading-frame forward
//!   and lateral ground speeds (m/s), the climb rate (m/s) and the heading (rad).
//!
//! A node's command increment is `F·[δx; δa] + ζ` with `ζ̇ = H·e` (F = `feedback_gain`,
//! H = `integral_gain`, e the tracking errors), and its forward-acceleration feed-forward
//! `forward_accel_gain` (rad per m/s²). Between nodes every entry is interpolated with the LPV
//! model's own bilinear weights ([`sim::lpv::LpvModel::weights`]), clamped outside the grid.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use sim::controls::Controls;
use sim::lpv::{EdgePolicy, INPUTS, LpvModel, Provenance, STATES};
use thiserror::Error;

/// The SCAS's command channels, in the order of the gain rows.
pub const CHANNELS: [&str; 5] = ["a1", "b1", "yaw", "theta0", "pa"];
/// Number of command channels.
pub const CHANNEL_COUNT: usize = CHANNELS.len();
/// The integrated tracking errors, in the order of the integral-gain columns.
pub const TRACKED: [&str; 4] = [
    "forward_speed_m_s",
    "lateral_speed_m_s",
    "climb_rate_m_s",
    "heading_rad",
];
/// Number of integrated tracking errors.
pub const TRACKED_COUNT: usize = TRACKED.len();
/// Index of the heading-frame forward speed in [`TRACKED`].
pub const FORWARD_SPEED: usize = 0;
/// Index of the heading-frame lateral speed.
pub const LATERAL_SPEED: usize = 1;
/// Index of the climb rate.
pub const CLIMB_RATE: usize = 2;
/// Index of the heading.
pub const HEADING: usize = 3;
/// Feedback columns: point states, then actuator positions.
pub const FEEDBACK: usize = STATES + INPUTS;

/// Channel indices.
pub const A1: usize = 0;
pub const B1: usize = 1;
pub const YAW: usize = 2;
pub const THETA0: usize = 3;
pub const PA: usize = 4;

/// The built-in gain files: (aircraft name, file text).
const BUILTIN: [(&str, &str); 1] = [("x3", include_str!("../gains/x3.toml"))];

/// Largest accepted |gain| (command radians per unit of state, error or acceleration).
const GAIN_LIMIT: f64 = 1.0e4;
/// Accepted grid airspeeds (m/s).
const AIRSPEED_RANGE_M_S: (f64, f64) = (-50.0, 150.0);
/// Accepted grid rotor speeds (rad/s).
const ROTOR_SPEED_RANGE_RAD_S: (f64, f64) = (1.0, 500.0);
/// Accepted |trim state| entries (m/s, rad/s, rad).
const TRIM_STATE_LIMIT: f64 = 200.0;
/// Accepted |trim control| (rad).
const TRIM_CONTROL_LIMIT_RAD: f64 = std::f64::consts::FRAC_PI_2;

/// Why a gain file was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GainsError {
    #[error("gains file: {0}")]
    Parse(String),
    #[error("gains file: `{field}` = {value} is out of range (allowed: {allowed})")]
    OutOfRange {
        field: String,
        value: f64,
        allowed: String,
    },
    #[error("gains file: `{field}` has {found} entries, expected {expected}")]
    Shape {
        field: String,
        found: usize,
        expected: usize,
    },
    #[error("gains file: {field}: {what}")]
    Invalid { field: String, what: String },
}

/// Where a schedule came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainsProvenance {
    pub aircraft_name: String,
    /// FNV-1a 64-bit hash of the aircraft file text the LPV model was built from.
    pub aircraft_hash: String,
    /// Version of the program that designed the gains.
    pub program_version: String,
    /// The design method, in words.
    pub method: String,
}

/// Bryson's-rule weights: each state, integrated error and command is weighted by
/// 1/(largest acceptable value)² in the LQR cost.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignWeights {
    pub u_max_m_s: f64,
    pub v_max_m_s: f64,
    pub w_max_m_s: f64,
    pub p_max_rad_s: f64,
    pub q_max_rad_s: f64,
    pub r_max_rad_s: f64,
    pub phi_max_rad: f64,
    pub theta_max_rad: f64,
    pub psi_max_rad: f64,
    /// Integrated forward-speed error, i.e. along-track position error (m).
    pub forward_integral_max_m: f64,
    /// Integrated lateral-speed error (m).
    pub lateral_integral_max_m: f64,
    /// Integrated climb-rate error, i.e. height error (m).
    pub climb_integral_max_m: f64,
    /// Integrated heading error (rad·s).
    pub heading_integral_max_rad_s: f64,
    pub a1_max_rad: f64,
    pub b1_max_rad: f64,
    pub yaw_max_rad: f64,
    pub theta0_max_rad: f64,
    pub pa_max_rad: f64,
}

impl DesignWeights {
    /// Largest acceptable values of the nine point states.
    pub fn state_max(&self) -> [f64; STATES] {
        [
            self.u_max_m_s,
            self.v_max_m_s,
            self.w_max_m_s,
            self.p_max_rad_s,
            self.q_max_rad_s,
            self.r_max_rad_s,
            self.phi_max_rad,
            self.theta_max_rad,
            self.psi_max_rad,
        ]
    }

    /// Largest acceptable integrated errors, in [`TRACKED`] order.
    pub fn integral_max(&self) -> [f64; TRACKED_COUNT] {
        [
            self.forward_integral_max_m,
            self.lateral_integral_max_m,
            self.climb_integral_max_m,
            self.heading_integral_max_rad_s,
        ]
    }

    /// Largest acceptable command increments, in [`CHANNELS`] order.
    pub fn command_max(&self) -> [f64; CHANNEL_COUNT] {
        [
            self.a1_max_rad,
            self.b1_max_rad,
            self.yaw_max_rad,
            self.theta0_max_rad,
            self.pa_max_rad,
        ]
    }

    fn named(&self) -> Vec<(&'static str, f64)> {
        let names = [
            "u_max_m_s",
            "v_max_m_s",
            "w_max_m_s",
            "p_max_rad_s",
            "q_max_rad_s",
            "r_max_rad_s",
            "phi_max_rad",
            "theta_max_rad",
            "psi_max_rad",
            "forward_integral_max_m",
            "lateral_integral_max_m",
            "climb_integral_max_m",
            "heading_integral_max_rad_s",
            "a1_max_rad",
            "b1_max_rad",
            "yaw_max_rad",
            "theta0_max_rad",
            "pa_max_rad",
        ];
        let values = self
            .state_max()
            .into_iter()
            .chain(self.integral_max())
            .chain(self.command_max());
        names.into_iter().zip(values).collect()
    }

    /// Every weight finite and in (0, 1e6].
    pub fn validate(&self) -> Result<(), GainsError> {
        self.validate_in("weights")
    }

    /// As [`DesignWeights::validate`], an error naming the field within `section`.
    fn validate_in(&self, section: &str) -> Result<(), GainsError> {
        for (name, v) in self.named() {
            if !(v.is_finite() && v > 0.0 && v <= 1e6) {
                return Err(GainsError::OutOfRange {
                    field: format!("{section}.{name}"),
                    value: v,
                    allowed: "greater than 0 and at most 1e6".into(),
                });
            }
        }
        Ok(())
    }
}

/// The gains and trim at one grid node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainNode {
    pub airspeed_m_s: f64,
    pub rotor_speed_rad_s: f64,
    /// X0: trim point states [u v w p q r φ θ ψ] (m/s, rad/s, rad).
    pub trim_state: Vec<f64>,
    /// U0: trim controls [A1 B1 Pd θ0 Pa δr] (rad).
    pub trim_controls_rad: Vec<f64>,
    /// Per control [A1 B1 Pd θ0 Pa δr] held fixed (jammed), its positions [lowest, highest]
    /// (rad) at which this node's level flight is still trimmable by the other channels
    /// ([`crate::held_trim`]); each holds the node's trim position.
    pub held_range_rad: Vec<[f64; 2]>,
    /// F: command increment per feedback perturbation, one row per channel (15 columns).
    pub feedback_gain: Vec<Vec<f64>>,
    /// H: integrator rate per tracking error, one row per channel (4 columns).
    pub integral_gain: Vec<Vec<f64>>,
    /// Command increment per planned forward acceleration (rad per m/s²), per channel.
    pub forward_accel_gain: Vec<f64>,
    /// Design diagnostics: the CARE's relative residual.
    pub care_residual: f64,
    /// Design diagnostics: the largest real part of the design model's closed-loop poles (1/s).
    pub closed_loop_abscissa_per_s: f64,
}

/// The [`LawRef`] of a [`GainNode`] or a [`NodeLaw`] (the same five fields).
macro_rules! law_ref {
    ($n:expr) => {
        LawRef {
            feedback_gain: &$n.feedback_gain,
            integral_gain: &$n.integral_gain,
            forward_accel_gain: &$n.forward_accel_gain,
            care_residual: $n.care_residual,
            closed_loop_abscissa_per_s: $n.closed_loop_abscissa_per_s,
        }
    };
}

impl GainNode {
    /// A node from its trim (X0, U0), the held-control ranges about it and its designed law.
    pub fn with_law(
        trim_state: Vec<f64>,
        trim_controls_rad: Vec<f64>,
        held_range_rad: Vec<[f64; 2]>,
        law: NodeLaw,
    ) -> Self {
        Self {
            airspeed_m_s: law.airspeed_m_s,
            rotor_speed_rad_s: law.rotor_speed_rad_s,
            trim_state,
            trim_controls_rad,
            held_range_rad,
            feedback_gain: law.feedback_gain,
            integral_gain: law.integral_gain,
            forward_accel_gain: law.forward_accel_gain,
            care_residual: law.care_residual,
            closed_loop_abscissa_per_s: law.closed_loop_abscissa_per_s,
        }
    }

    fn law(&self) -> LawRef<'_> {
        law_ref!(self)
    }
}

/// The designed law of one node without its trim: what a re-allocated schedule holds per node
/// (its trim is the nominal node's). The fields are those of [`GainNode`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeLaw {
    pub airspeed_m_s: f64,
    pub rotor_speed_rad_s: f64,
    pub feedback_gain: Vec<Vec<f64>>,
    pub integral_gain: Vec<Vec<f64>>,
    pub forward_accel_gain: Vec<f64>,
    pub care_residual: f64,
    pub closed_loop_abscissa_per_s: f64,
}

impl NodeLaw {
    fn law(&self) -> LawRef<'_> {
        law_ref!(self)
    }
}

/// A node's law as validation and interpolation read it (nominal or re-allocated).
struct LawRef<'a> {
    feedback_gain: &'a [Vec<f64>],
    integral_gain: &'a [Vec<f64>],
    forward_accel_gain: &'a [f64],
    care_residual: f64,
    closed_loop_abscissa_per_s: f64,
}

/// The schedule re-designed without one actuator (jammed or run away): the same grid, weights
/// and design with that actuator's commands removed ([`crate::design::command_mix`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reallocation {
    /// The lost actuator, a name of [`sim::controls::Controls::NAMES`].
    pub lost: String,
    /// The design weights of this schedule where they differ from the nominal ones
    /// ([`crate::design::reallocation_weights`]); `None`: the nominal weights.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<DesignWeights>,
    /// Lowest scheduling speed (m/s) from which up to the grid's top the design's
    /// frozen-point check found this schedule's closed loop stable ([`crate::design`]); below
    /// it the law flies the nominal gains without the lost actuator's row, and a landing runs
    /// on at it. `None`: every speed of the grid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_airspeed_m_s: Option<f64>,
    /// One law per grid node, in the nominal nodes' order.
    pub node: Vec<NodeLaw>,
}

/// The file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSchedule {
    provenance: GainsProvenance,
    weights: DesignWeights,
    airspeed_m_s: Vec<f64>,
    rotor_speed_rad_s: Vec<f64>,
    node: Vec<GainNode>,
    /// The re-allocated schedules, at most one per actuator (none: the nominal gains fly on
    /// after a failure).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    reallocation: Vec<Reallocation>,
}

/// A validated gain schedule.
#[derive(Debug, Clone, PartialEq)]
pub struct GainSchedule {
    raw: RawSchedule,
    /// The grid axes, as an LPV model without nodes (for its interpolation weights).
    axes: LpvModel,
    /// Per actuator ([`sim::controls::Controls::NAMES`] order), the index of its re-allocated
    /// schedule in `raw.reallocation`.
    reallocated: [Option<usize>; INPUTS],
}

/// Gains and trim interpolated at one (V, Ω).
#[derive(Debug, Clone, PartialEq)]
pub struct Scheduled {
    pub trim_state: SVector<f64, STATES>,
    pub trim_controls_rad: SVector<f64, INPUTS>,
    pub feedback_gain: SMatrix<f64, CHANNEL_COUNT, FEEDBACK>,
    pub integral_gain: SMatrix<f64, CHANNEL_COUNT, TRACKED_COUNT>,
    pub forward_accel_gain: SVector<f64, CHANNEL_COUNT>,
    /// Per control held fixed, its trimmable positions (rad, rows [lowest, highest]).
    pub held_range_rad: SMatrix<f64, INPUTS, 2>,
    /// (V, Ω) was outside the grid: the values are those of the nearest edge.
    pub outside: bool,
}

fn check_len(field: String, found: usize, expected: usize) -> Result<(), GainsError> {
    if found == expected {
        Ok(())
    } else {
        Err(GainsError::Shape {
            field,
            found,
            expected,
        })
    }
}

fn check_range(field: String, value: f64, lo: f64, hi: f64) -> Result<(), GainsError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(GainsError::OutOfRange {
            field,
            value,
            allowed: format!("{lo} to {hi}"),
        })
    }
}

fn check_rows(field: &str, rows: &[Vec<f64>], cols: usize) -> Result<(), GainsError> {
    check_len(field.to_string(), rows.len(), CHANNEL_COUNT)?;
    for (i, row) in rows.iter().enumerate() {
        check_len(format!("{field}[{i}]"), row.len(), cols)?;
        for (j, &v) in row.iter().enumerate() {
            check_range(format!("{field}[{i}][{j}]"), v, -GAIN_LIMIT, GAIN_LIMIT)?;
        }
    }
    Ok(())
}

/// The checks of one node's law; `prefix` names the node (`node[3].`).
fn check_law(prefix: &str, law: &LawRef) -> Result<(), GainsError> {
    let f = |name: &str| format!("{prefix}{name}");
    check_rows(&f("feedback_gain"), law.feedback_gain, FEEDBACK)?;
    check_rows(&f("integral_gain"), law.integral_gain, TRACKED_COUNT)?;
    check_len(
        f("forward_accel_gain"),
        law.forward_accel_gain.len(),
        CHANNEL_COUNT,
    )?;
    for (i, &x) in law.forward_accel_gain.iter().enumerate() {
        let name = format!("forward_accel_gain[{i}]");
        check_range(f(&name), x, -GAIN_LIMIT, GAIN_LIMIT)?;
    }
    check_range(f("care_residual"), law.care_residual, 0.0, 1.0)?;
    check_range(
        f("closed_loop_abscissa_per_s"),
        law.closed_loop_abscissa_per_s,
        f64::MIN,
        0.0,
    )
}

impl GainSchedule {
    /// A schedule from its parts (the design's output), validated.
    pub fn new(
        provenance: GainsProvenance,
        weights: DesignWeights,
        airspeed_m_s: Vec<f64>,
        rotor_speed_rad_s: Vec<f64>,
        nodes: Vec<GainNode>,
    ) -> Result<Self, GainsError> {
        Self::from_raw(RawSchedule {
            provenance,
            weights,
            airspeed_m_s,
            rotor_speed_rad_s,
            node: nodes,
            reallocation: Vec::new(),
        })
    }

    /// Parses and validates a gain file.
    pub fn from_toml_str(text: &str) -> Result<Self, GainsError> {
        let raw: RawSchedule =
            toml::from_str(text).map_err(|e| GainsError::Parse(e.to_string()))?;
        Self::from_raw(raw)
    }

    /// The schedule as TOML (what [`GainSchedule::from_toml_str`] reads back).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(&self.raw).expect("a validated schedule of finite numbers serialises")
    }

    /// The built-in schedule of a built-in aircraft (`x3`).
    pub fn builtin(aircraft_name: &str) -> Option<Self> {
        let (_, text) = BUILTIN.iter().find(|(n, _)| *n == aircraft_name)?;
        Some(Self::from_toml_str(text).expect("the built-in gain files are valid (tested)"))
    }

    fn from_raw(raw: RawSchedule) -> Result<Self, GainsError> {
        raw.weights.validate()?;
        for (field, axis, (lo, hi)) in [
            ("airspeed_m_s", &raw.airspeed_m_s, AIRSPEED_RANGE_M_S),
            (
                "rotor_speed_rad_s",
                &raw.rotor_speed_rad_s,
                ROTOR_SPEED_RANGE_RAD_S,
            ),
        ] {
            if axis.is_empty() {
                return Err(GainsError::Invalid {
                    field: field.into(),
                    what: "no grid points".into(),
                });
            }
            for (i, &v) in axis.iter().enumerate() {
                check_range(format!("{field}[{i}]"), v, lo, hi)?;
            }
            if let Some(i) = axis.windows(2).position(|w| w[1] <= w[0]) {
                return Err(GainsError::Invalid {
                    field: format!("{field}[{}]", i + 1),
                    what: "grid points must be strictly increasing".into(),
                });
            }
        }
        if raw.airspeed_m_s.len() < 2 {
            return Err(GainsError::Invalid {
                field: "airspeed_m_s".into(),
                what: "at least two airspeeds are needed".into(),
            });
        }
        let nw = raw.rotor_speed_rad_s.len();
        check_len("node".into(), raw.node.len(), raw.airspeed_m_s.len() * nw)?;
        for (k, n) in raw.node.iter().enumerate() {
            let f = |name: &str| format!("node[{k}].{name}");
            let (v, w) = (raw.airspeed_m_s[k / nw], raw.rotor_speed_rad_s[k % nw]);
            if n.airspeed_m_s != v || n.rotor_speed_rad_s != w {
                return Err(GainsError::Invalid {
                    field: format!("node[{k}]"),
                    what: format!(
                        "at (V {} m/s, Ω {} rad/s), expected grid point (V {v} m/s, Ω {w} \
                         rad/s): nodes run airspeed outer, rotor speed inner",
                        n.airspeed_m_s, n.rotor_speed_rad_s
                    ),
                });
            }
            check_len(f("trim_state"), n.trim_state.len(), STATES)?;
            for (i, &x) in n.trim_state.iter().enumerate() {
                let name = format!("trim_state[{i}]");
                check_range(f(&name), x, -TRIM_STATE_LIMIT, TRIM_STATE_LIMIT)?;
            }
            check_len(f("trim_controls_rad"), n.trim_controls_rad.len(), INPUTS)?;
            for (i, &x) in n.trim_controls_rad.iter().enumerate() {
                let name = format!("trim_controls_rad[{i}]");
                check_range(f(&name), x, -TRIM_CONTROL_LIMIT_RAD, TRIM_CONTROL_LIMIT_RAD)?;
            }
            check_len(f("held_range_rad"), n.held_range_rad.len(), INPUTS)?;
            for (i, &[lo, hi]) in n.held_range_rad.iter().enumerate() {
                let trim = n.trim_controls_rad[i];
                let name = |side: usize| f(&format!("held_range_rad[{i}][{side}]"));
                check_range(name(0), lo, -TRIM_CONTROL_LIMIT_RAD, trim)?;
                check_range(name(1), hi, trim, TRIM_CONTROL_LIMIT_RAD)?;
            }
            check_law(&f(""), &n.law())?;
        }
        let mut reallocated = [None; INPUTS];
        for (r, realloc) in raw.reallocation.iter().enumerate() {
            let field = format!("reallocation[{r}]");
            let Some(lost) = Controls::NAMES.iter().position(|n| *n == realloc.lost) else {
                return Err(GainsError::Invalid {
                    field: format!("{field}.lost"),
                    what: format!(
                        "`{}` is not an actuator (allowed: {})",
                        realloc.lost,
                        Controls::NAMES.join(", ")
                    ),
                });
            };
            if reallocated[lost].replace(r).is_some() {
                return Err(GainsError::Invalid {
                    field: format!("{field}.lost"),
                    what: format!("a second re-allocation without `{}`", realloc.lost),
                });
            }
            if let Some(w) = &realloc.weights {
                w.validate_in(&format!("{field}.weights"))?;
            }
            if let Some(v) = realloc.min_airspeed_m_s {
                let (first, last) = (
                    raw.airspeed_m_s.first().copied().unwrap_or(f64::NAN),
                    raw.airspeed_m_s.last().copied().unwrap_or(f64::NAN),
                );
                if !(v.is_finite() && (first..=last).contains(&v)) {
                    return Err(GainsError::Invalid {
                        field: format!("{field}.min_airspeed_m_s"),
                        what: format!("{v} is outside the grid's airspeeds {first} to {last} m/s"),
                    });
                }
            }
            check_len(format!("{field}.node"), realloc.node.len(), raw.node.len())?;
            for (k, (n, nominal)) in realloc.node.iter().zip(&raw.node).enumerate() {
                let prefix = format!("{field}.node[{k}].");
                if n.airspeed_m_s != nominal.airspeed_m_s
                    || n.rotor_speed_rad_s != nominal.rotor_speed_rad_s
                {
                    return Err(GainsError::Invalid {
                        field: format!("{field}.node[{k}]"),
                        what: format!(
                            "at (V {} m/s, Ω {} rad/s), expected node[{k}]'s (V {} m/s, Ω {} \
                             rad/s)",
                            n.airspeed_m_s,
                            n.rotor_speed_rad_s,
                            nominal.airspeed_m_s,
                            nominal.rotor_speed_rad_s
                        ),
                    });
                }
                check_law(&prefix, &n.law())?;
            }
        }
        let axes = LpvModel {
            provenance: Provenance {
                aircraft_name: raw.provenance.aircraft_name.clone(),
                aircraft_hash: raw.provenance.aircraft_hash.clone(),
                program_version: raw.provenance.program_version.clone(),
                date: String::new(),
            },
            airspeed_m_s: raw.airspeed_m_s.clone(),
            rotor_speed_rad_s: raw.rotor_speed_rad_s.clone(),
            nodes: Vec::new(),
        };
        Ok(Self {
            raw,
            axes,
            reallocated,
        })
    }

    /// The schedule with its re-allocated schedules replaced by `reallocations`, validated.
    pub fn with_reallocations(self, reallocations: Vec<Reallocation>) -> Result<Self, GainsError> {
        let mut raw = self.raw;
        raw.reallocation = reallocations;
        Self::from_raw(raw)
    }

    /// Whether the schedule holds a re-allocated schedule without actuator `lost`
    /// ([`Controls::NAMES`] order).
    pub fn has_reallocation(&self, lost: usize) -> bool {
        self.reallocated.get(lost).copied().flatten().is_some()
    }

    /// The lowest scheduling speed (m/s) at which the schedule re-allocated without `lost`
    /// flies, when it does not fly at every speed ([`Reallocation::min_airspeed_m_s`]).
    pub fn reallocation_min_airspeed_m_s(&self, lost: usize) -> Option<f64> {
        self.reallocation(lost)?.min_airspeed_m_s
    }

    fn reallocation(&self, lost: usize) -> Option<&Reallocation> {
        let r = self.reallocated.get(lost).copied().flatten()?;
        Some(&self.raw.reallocation[r])
    }

    /// The re-allocated schedules.
    pub fn reallocations(&self) -> &[Reallocation] {
        &self.raw.reallocation
    }

    pub fn provenance(&self) -> &GainsProvenance {
        &self.raw.provenance
    }

    pub fn weights(&self) -> &DesignWeights {
        &self.raw.weights
    }

    pub fn nodes(&self) -> &[GainNode] {
        &self.raw.node
    }

    /// Grid airspeeds (m/s).
    pub fn airspeed_m_s(&self) -> &[f64] {
        &self.raw.airspeed_m_s
    }

    /// Grid rotor speeds (rad/s).
    pub fn rotor_speed_rad_s(&self) -> &[f64] {
        &self.raw.rotor_speed_rad_s
    }

    /// Gains and trim at (V, Ω), bilinear between nodes, clamped outside the grid. A
    /// non-finite V or Ω is looked up at the grid's first node (and flagged `outside`).
    pub fn at(&self, airspeed_m_s: f64, rotor_speed_rad_s: f64) -> Scheduled {
        self.at_without(None, airspeed_m_s, rotor_speed_rad_s)
    }

    /// As [`GainSchedule::at`], with the gains of the schedule re-allocated without actuator
    /// `lost` where the file has it and from its lowest airspeed up (else the nominal gains);
    /// the trim is always the nominal nodes'.
    pub fn at_without(
        &self,
        lost: Option<usize>,
        airspeed_m_s: f64,
        rotor_speed_rad_s: f64,
    ) -> Scheduled {
        let realloc = lost
            .and_then(|i| self.reallocation(i))
            .filter(|r| r.min_airspeed_m_s.is_none_or(|floor| airspeed_m_s >= floor));
        let weights = self
            .axes
            .weights(airspeed_m_s, rotor_speed_rad_s, EdgePolicy::Clamp)
            .unwrap_or(sim::lpv::Weights {
                nodes: [(0, 1.0), (0, 0.0), (0, 0.0), (0, 0.0)],
                trim_values: [(0, 1.0), (0, 0.0), (0, 0.0), (0, 0.0)],
                trim_slopes: [(0, 0.0); 4],
                outside: true,
            });
        let mut s = Scheduled {
            trim_state: SVector::zeros(),
            trim_controls_rad: SVector::zeros(),
            feedback_gain: SMatrix::zeros(),
            integral_gain: SMatrix::zeros(),
            forward_accel_gain: SVector::zeros(),
            held_range_rad: SMatrix::zeros(),
            outside: weights.outside,
        };
        for &(k, wk) in &weights.nodes {
            if wk == 0.0 {
                continue;
            }
            let n = &self.raw.node[k];
            for i in 0..STATES {
                s.trim_state[i] += wk * n.trim_state[i];
            }
            for i in 0..INPUTS {
                s.trim_controls_rad[i] += wk * n.trim_controls_rad[i];
                for side in 0..2 {
                    s.held_range_rad[(i, side)] += wk * n.held_range_rad[i][side];
                }
            }
            let law = realloc.map_or_else(|| n.law(), |r| r.node[k].law());
            for c in 0..CHANNEL_COUNT {
                for j in 0..FEEDBACK {
                    s.feedback_gain[(c, j)] += wk * law.feedback_gain[c][j];
                }
                for j in 0..TRACKED_COUNT {
                    s.integral_gain[(c, j)] += wk * law.integral_gain[c][j];
                }
                s.forward_accel_gain[c] += wk * law.forward_accel_gain[c];
            }
        }
        s
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A small synthetic schedule: every entry an affine function of (V, Ω) plus an offset.
    pub(crate) fn synthetic() -> GainSchedule {
        let airspeeds = vec![-10.0, 0.0, 30.0, 68.0];
        let rotor_speeds = vec![25.0, 30.0];
        let value = |v: f64, w: f64, i: usize| 0.01 * v - 0.002 * w + 0.001 * i as f64;
        let mut nodes = Vec::new();
        for &v in &airspeeds {
            for &w in &rotor_speeds {
                nodes.push(GainNode {
                    airspeed_m_s: v,
                    rotor_speed_rad_s: w,
                    trim_state: (0..STATES).map(|i| value(v, w, i)).collect(),
                    trim_controls_rad: (0..INPUTS).map(|i| value(v, w, i)).collect(),
                    held_range_rad: (0..INPUTS)
                        .map(|i| [value(v, w, i) - 0.05, value(v, w, i) + 0.1])
                        .collect(),
                    feedback_gain: (0..CHANNEL_COUNT)
                        .map(|c| (0..FEEDBACK).map(|j| value(v, w, c * 20 + j)).collect())
                        .collect(),
                    integral_gain: (0..CHANNEL_COUNT)
                        .map(|c| (0..TRACKED_COUNT).map(|j| value(v, w, c * 7 + j)).collect())
                        .collect(),
                    forward_accel_gain: (0..CHANNEL_COUNT).map(|c| value(v, w, c)).collect(),
                    care_residual: 1e-15,
                    closed_loop_abscissa_per_s: -0.1,
                });
            }
        }
        GainSchedule::new(
            GainsProvenance {
                aircraft_name: "test".into(),
                aircraft_hash: "0".into(),
                program_version: "0".into(),
                method: "synthetic".into(),
            },
            DesignWeights {
                u_max_m_s: 1.0,
                v_max_m_s: 1.0,
                w_max_m_s: 1.0,
                p_max_rad_s: 1.0,
                q_max_rad_s: 1.0,
                r_max_rad_s: 1.0,
                phi_max_rad: 1.0,
                theta_max_rad: 1.0,
                psi_max_rad: 1.0,
                forward_integral_max_m: 1.0,
                lateral_integral_max_m: 1.0,
                climb_integral_max_m: 1.0,
                heading_integral_max_rad_s: 1.0,
                a1_max_rad: 1.0,
                b1_max_rad: 1.0,
                yaw_max_rad: 1.0,
                theta0_max_rad: 1.0,
                pa_max_rad: 1.0,
            },
            airspeeds,
            rotor_speeds,
            nodes,
        )
        .unwrap()
    }

    /// The synthetic schedule for aircraft `name`, every node edited by `edit`.
    pub(crate) fn synthetic_with(name: &str, edit: impl Fn(&mut GainNode)) -> GainSchedule {
        let g = synthetic();
        let mut nodes = g.nodes().to_vec();
        for n in &mut nodes {
            edit(n);
            // The held ranges about the (edited) trim, as `synthetic` draws them.
            for (range, &trim) in n.held_range_rad.iter_mut().zip(&n.trim_controls_rad) {
                *range = [trim - 0.05, trim + 0.1];
            }
        }
        let mut provenance = g.provenance().clone();
        provenance.aircraft_name = name.into();
        GainSchedule::new(
            provenance,
            *g.weights(),
            g.airspeed_m_s().to_vec(),
            g.rotor_speed_rad_s().to_vec(),
            nodes,
        )
        .unwrap()
    }

    #[test]
    fn interpolation_is_exact_at_nodes_and_bilinear_between() {
        let g = synthetic();
        for n in g.nodes() {
            let s = g.at(n.airspeed_m_s, n.rotor_speed_rad_s);
            assert!(!s.outside);
            assert_eq!(s.feedback_gain[(2, 7)], n.feedback_gain[2][7]);
            assert_eq!(s.integral_gain[(4, 3)], n.integral_gain[4][3]);
            assert_eq!(s.trim_state[7], n.trim_state[7]);
        }
        // The entries are affine in (V, Ω): bilinear interpolation reproduces them.
        let (v, w) = (12.5, 27.0);
        let s = g.at(v, w);
        let exact = 0.01 * v - 0.002 * w + 0.001 * (3 * 20 + 11) as f64;
        assert!((s.feedback_gain[(3, 11)] - exact).abs() < 1e-14);
        // Halfway between two airspeed nodes at a node rotor speed: the mean.
        let (a, b) = (&g.nodes()[2], &g.nodes()[4]);
        let s = g.at(15.0, 25.0);
        let mean = 0.5 * (a.forward_accel_gain[1] + b.forward_accel_gain[1]);
        assert!((s.forward_accel_gain[1] - mean).abs() < 1e-15);
        // Outside: clamped and flagged.
        let s = g.at(90.0, 25.0);
        assert!(s.outside);
        assert_eq!(s.trim_controls_rad[3], g.nodes()[6].trim_controls_rad[3]);
        assert!(g.at(f64::NAN, 25.0).outside);
    }

    #[test]
    fn file_round_trips() {
        let g = synthetic();
        let text = g.to_toml_string();
        let back = GainSchedule::from_toml_str(&text).unwrap();
        assert_eq!(back, g);
    }

    #[test]
    fn bad_files_are_refused_with_the_field_and_range() {
        let text = synthetic().to_toml_string();
        let bad_gain = text.replacen("feedback_gain = [[", "feedback_gain = [[1e9, ", 1);
        let e = GainSchedule::from_toml_str(&bad_gain).unwrap_err();
        assert!(
            e.to_string().contains("node[0].feedback_gain[0]")
                && e.to_string().contains("16 entries, expected 15"),
            "{e}"
        );
        let bad_weight = text.replacen("b1_max_rad = 1.0", "b1_max_rad = -2.0", 1);
        let e = GainSchedule::from_toml_str(&bad_weight).unwrap_err();
        assert_eq!(
            e.to_string(),
            "gains file: `weights.b1_max_rad` = -2 is out of range (allowed: greater than 0 \
             and at most 1e6)"
        );
        let bad_axis = text.replacen("airspeed_m_s = [-10.0, 0.0", "airspeed_m_s = [0.0, 0.0", 1);
        let e = GainSchedule::from_toml_str(&bad_axis).unwrap_err();
        assert!(e.to_string().contains("airspeed_m_s[1]"), "{e}");
        let unknown = format!("{text}\nextra = 1\n");
        assert!(matches!(
            GainSchedule::from_toml_str(&unknown),
            Err(GainsError::Parse(_))
        ));
        let mut g = synthetic();
        g.raw.node[3].trim_controls_rad[4] = 2.0;
        let e = GainSchedule::from_toml_str(&g.to_toml_string()).unwrap_err();
        assert!(
            e.to_string().contains("node[3].trim_controls_rad[4]` = 2"),
            "{e}"
        );
        // A held range must hold the node's own trim position.
        let mut g = synthetic();
        let trim = g.raw.node[2].trim_controls_rad[1];
        g.raw.node[2].held_range_rad[1] = [trim + 0.01, trim + 0.2];
        let e = GainSchedule::from_toml_str(&g.to_toml_string()).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "gains file: `node[2].held_range_rad[1][0]` = {} is out of range (allowed: \
                 -1.5707963267948966 to {trim})",
                trim + 0.01
            )
        );
        let mut g = synthetic();
        g.raw.node[5].held_range_rad.pop();
        let e = GainSchedule::from_toml_str(&g.to_toml_string()).unwrap_err();
        assert!(e.to_string().contains("node[5].held_range_rad"), "{e}");
        let missing = text.replacen("held_range_rad = ", "held_range = ", 1);
        let e = GainSchedule::from_toml_str(&missing).unwrap_err();
        assert!(e.to_string().contains("held_range"), "{e}");
    }

    /// The synthetic schedule with a re-allocation without Pa whose every gain is `gain`.
    fn with_pa_reallocation(gain: f64) -> GainSchedule {
        with_reallocation(synthetic(), "pa", gain, None)
    }

    /// `g` with a re-allocation without `lost` whose every gain is `gain`, flown from
    /// `min_airspeed_m_s` up.
    pub(crate) fn with_reallocation(
        g: GainSchedule,
        lost: &str,
        gain: f64,
        min_airspeed_m_s: Option<f64>,
    ) -> GainSchedule {
        let node = g
            .nodes()
            .iter()
            .map(|n| NodeLaw {
                airspeed_m_s: n.airspeed_m_s,
                rotor_speed_rad_s: n.rotor_speed_rad_s,
                feedback_gain: vec![vec![gain; FEEDBACK]; CHANNEL_COUNT],
                integral_gain: vec![vec![gain; TRACKED_COUNT]; CHANNEL_COUNT],
                forward_accel_gain: vec![gain; CHANNEL_COUNT],
                care_residual: 1e-15,
                closed_loop_abscissa_per_s: -0.1,
            })
            .collect();
        g.with_reallocations(vec![Reallocation {
            lost: lost.into(),
            weights: None,
            min_airspeed_m_s,
            node,
        }])
        .unwrap()
    }

    #[test]
    fn a_reallocated_schedule_has_its_own_gains_and_the_nominal_trim() {
        let g = with_pa_reallocation(0.25);
        assert!(g.has_reallocation(4) && !g.has_reallocation(2));
        let (v, w) = (12.5, 27.0);
        let (nominal, without_pa) = (g.at(v, w), g.at_without(Some(4), v, w));
        let quarter = |x: f64| (x - 0.25).abs() < 1e-15;
        assert!(quarter(without_pa.feedback_gain[(3, 11)]));
        assert!(quarter(without_pa.integral_gain[(0, 2)]));
        assert!(quarter(without_pa.forward_accel_gain[1]));
        assert_eq!(without_pa.trim_controls_rad, nominal.trim_controls_rad);
        assert_eq!(without_pa.trim_state, nominal.trim_state);
        // No schedule without Pd: the nominal gains.
        assert_eq!(g.at_without(Some(2), v, w), nominal);
        let back = GainSchedule::from_toml_str(&g.to_toml_string()).unwrap();
        assert_eq!(back, g);
    }

    /// A schedule re-allocated from 20 m/s up flies the nominal gains below that speed, and a
    /// lowest speed outside the grid's airspeeds is refused naming the field.
    #[test]
    fn a_reallocated_schedule_flies_from_its_lowest_airspeed_up() {
        let mut g = with_pa_reallocation(0.25);
        g.raw.reallocation[0].min_airspeed_m_s = Some(20.0);
        let g = GainSchedule::from_toml_str(&g.to_toml_string()).unwrap();
        assert_eq!(g.reallocation_min_airspeed_m_s(Controls::PA), Some(20.0));
        assert_eq!(g.reallocation_min_airspeed_m_s(Controls::PD), None);
        let w = 27.0;
        assert_eq!(g.at_without(Some(Controls::PA), 19.9, w), g.at(19.9, w));
        assert_eq!(
            g.at_without(Some(Controls::PA), 20.0, w).feedback_gain[(3, 11)],
            0.25
        );
        for bad in [-10.5, 68.5, f64::NAN] {
            let mut e = g.clone();
            e.raw.reallocation[0].min_airspeed_m_s = Some(bad);
            let err = GainSchedule::from_raw(e.raw).unwrap_err().to_string();
            assert!(
                err.contains("reallocation[0].min_airspeed_m_s")
                    && err.contains("outside the grid's airspeeds -10 to 68 m/s"),
                "{err}"
            );
        }
    }

    #[test]
    fn bad_reallocations_are_refused_naming_the_field() {
        let text = with_pa_reallocation(0.25).to_toml_string();
        let e = GainSchedule::from_toml_str(&text.replacen("lost = \"pa\"", "lost = \"px\"", 1))
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "gains file: reallocation[0].lost: `px` is not an actuator (allowed: a1, b1, pd, \
             theta0, pa, delta_r)"
        );
        let mut g = with_pa_reallocation(0.25);
        let twice = vec![g.raw.reallocation[0].clone(), g.raw.reallocation[0].clone()];
        let e = g.clone().with_reallocations(twice).unwrap_err();
        assert!(
            e.to_string()
                .contains("a second re-allocation without `pa`"),
            "{e}"
        );
        g.raw.reallocation[0].node.pop();
        let e = GainSchedule::from_toml_str(&g.to_toml_string()).unwrap_err();
        assert!(
            e.to_string()
                .contains("`reallocation[0].node` has 7 entries, expected 8"),
            "{e}"
        );
        let at = text.find("[[reallocation").unwrap();
        let (nominal, realloc) = text.split_at(at);
        let huge = realloc.replacen("feedback_gain = [[0.25", "feedback_gain = [[2e4", 1);
        let e = GainSchedule::from_toml_str(&format!("{nominal}{huge}")).unwrap_err();
        assert!(
            e.to_string()
                .contains("`reallocation[0].node[0].feedback_gain[0][0]` = 20000"),
            "{e}"
        );
    }

    #[test]
    fn builtin_schedule_is_valid_and_matches_its_aircraft() {
        let g = GainSchedule::builtin("x3").unwrap();
        let a = sim::aircraft::Aircraft::default_aircraft();
        assert_eq!(g.provenance().aircraft_name, a.name);
        assert!(GainSchedule::builtin("no such aircraft").is_none());
        assert!(g.nodes().iter().all(|n| n.closed_loop_abscissa_per_s < 0.0));
    }
}
