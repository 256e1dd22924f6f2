//! The scenario file: its TOML form and its validation (every error names the key and the
//! allowed range; a bad file is refused before anything flies).

use crate::flight::PlantKind;
use anyhow::{Result, bail};
use serde::Deserialize;
use sim::wind::WindConfig;

/// The highest speed a step may ask for (m/s): the design speed.
const SPEED_MAX_M_S: f64 = 68.0;
/// Highest height a step may ask for (m).
const HEIGHT_MAX_M: f64 = 3000.0;
/// Largest horizontal coordinate (m).
const DISTANCE_MAX_M: f64 = 100_000.0;

/// A scenario.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Built-in aircraft name or aircraft file; default: the built-in default aircraft.
    #[serde(default)]
    pub aircraft: Option<String>,
    /// Plant to fly unless the command line says otherwise.
    #[serde(default = "default_plant")]
    pub plant: PlantKind,
    /// Turbulence seed unless the command line says otherwise.
    #[serde(default)]
    pub seed: u64,
    /// Longest flight (s, simulation time); reaching it fails the run.
    pub duration_s: f64,
    #[serde(default)]
    pub start: StartSpec,
    #[serde(default)]
    pub wind: WindConfig,
    /// The timeline, flown in order.
    #[serde(rename = "step")]
    pub steps: Vec<Step>,
    #[serde(default)]
    pub criteria: Criteria,
}

fn default_plant() -> PlantKind {
    PlantKind::Nonlinear
}

/// Where the flight starts.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    /// Heading (deg, from north).
    #[serde(default)]
    pub heading_deg: f64,
    /// Start in trimmed level flight at this airspeed (m/s); absent: at rest on the ground.
    #[serde(default)]
    pub airspeed_m_s: Option<f64>,
    /// Gear height above the ground of a trimmed start (m).
    #[serde(default = "default_start_height")]
    pub height_m: f64,
}

fn default_start_height() -> f64 {
    100.0
}

impl Default for StartSpec {
    fn default() -> Self {
        Self {
            heading_deg: 0.0,
            airspeed_m_s: None,
            height_m: default_start_height(),
        }
    }
}

/// One timeline step: a goal, flown until guidance reports it reached, then `dwell_s` more.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "RawStep")]
pub struct Step {
    pub goal: StepGoal,
    /// Heading to hold (deg); absent: kept, or along the track at speed.
    pub heading_deg: Option<f64>,
    /// Time to stay after the goal is reached (s).
    pub dwell_s: f64,
    /// Longest time the step may take to be reached (s); exceeding it fails the run.
    pub timeout_s: Option<f64>,
    /// A failure injected when the step starts.
    pub fail: Option<FailureSpec>,
}

/// A failure a scenario injects, as written: `engine` (total power loss), `one_engine_out`,
/// `propeller:<name>` (a propeller of the aircraft file lost), `jam:<control>` (A1, B1, Pd,
/// θ0, Pa, δr as `a1 b1 pd theta0 pa delta_r`), `runaway:<control>` (to its upper limit) or
/// `runaway:<control>:down`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FailureSpec {
    Engine,
    OneEngineOut,
    Propeller(String),
    Jam(usize),
    Runaway { control: usize, toward_max: bool },
}

impl FailureSpec {
    /// Reads the written form (see the type's docs).
    pub fn parse(text: &str) -> Result<Self, String> {
        let control = |name: &str| {
            sim::controls::Controls::NAMES
                .iter()
                .position(|n| *n == name)
                .ok_or_else(|| {
                    format!(
                        "fail = \"{text}\": no control {name:?} (one of {})",
                        sim::controls::Controls::NAMES.join(", ")
                    )
                })
        };
        let parts: Vec<&str> = text.split(':').collect();
        match parts.as_slice() {
            ["engine"] => Ok(Self::Engine),
            ["one_engine_out"] => Ok(Self::OneEngineOut),
            ["propeller", name] if !name.is_empty() => Ok(Self::Propeller(name.to_string())),
            ["jam", c] => Ok(Self::Jam(control(c)?)),
            ["runaway", c] => Ok(Self::Runaway {
                control: control(c)?,
                toward_max: true,
            }),
            ["runaway", c, "down"] => Ok(Self::Runaway {
                control: control(c)?,
                toward_max: false,
            }),
            _ => Err(format!(
                "fail = \"{text}\" is not one of engine, one_engine_out, propeller:<name>, \
                 jam:<control>, runaway:<control>[:down]"
            )),
        }
    }

    /// This failure for an aircraft (its propellers by name), on its own.
    pub fn resolve(&self, aircraft: &sim::aircraft::Aircraft) -> Result<sim::failures::Failures> {
        use sim::failures::{ActuatorFault, EngineFailure, Failures};
        let mut f = Failures::NONE;
        match self {
            Self::Engine => f.engine = EngineFailure::Total,
            Self::OneEngineOut => f.engine = EngineFailure::OneEngineOut,
            Self::Propeller(name) => {
                let names: Vec<&str> = aircraft
                    .propellers
                    .iter()
                    .map(|p| p.name.as_str())
                    .collect();
                let Some(i) = names.iter().position(|n| n == name) else {
                    bail!(
                        "fail = \"propeller:{name}\": {} has no propeller {name:?} ({})",
                        aircraft.name,
                        names.join(", ")
                    );
                };
                f.lost_propellers = 1 << i;
            }
            Self::Jam(c) => f.actuators[*c] = ActuatorFault::Jammed,
            Self::Runaway {
                control,
                toward_max,
            } => {
                f.actuators[*control] = ActuatorFault::Runaway {
                    toward_max: *toward_max,
                }
            }
        }
        Ok(f)
    }
}

/// A step as written: `goal` names the kind, the other keys are its values.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStep {
    goal: String,
    height_m: Option<f64>,
    north_m: Option<f64>,
    east_m: Option<f64>,
    speed_m_s: Option<f64>,
    exit_speed_m_s: Option<f64>,
    heading_deg: Option<f64>,
    dwell_s: Option<f64>,
    timeout_s: Option<f64>,
    fail: Option<String>,
}

impl TryFrom<RawStep> for Step {
    type Error = String;

    fn try_from(r: RawStep) -> Result<Self, String> {
        let need =
            |k: &str, v: Option<f64>| v.ok_or_else(|| format!("goal \"{}\" needs {k}", r.goal));
        let refuse = |keys: &[(&str, Option<f64>)]| match keys.iter().find(|(_, v)| v.is_some()) {
            Some((k, _)) => Err(format!("goal \"{}\" takes no {k}", r.goal)),
            None => Ok(()),
        };
        let goal = match r.goal.as_str() {
            "takeoff" => {
                refuse(&[
                    ("north_m", r.north_m),
                    ("east_m", r.east_m),
                    ("speed_m_s", r.speed_m_s),
                    ("exit_speed_m_s", r.exit_speed_m_s),
                ])?;
                StepGoal::Takeoff {
                    height_m: need("height_m", r.height_m)?,
                }
            }
            "hold" => {
                refuse(&[
                    ("speed_m_s", r.speed_m_s),
                    ("exit_speed_m_s", r.exit_speed_m_s),
                ])?;
                StepGoal::Hold {
                    north_m: r.north_m,
                    east_m: r.east_m,
                    height_m: r.height_m,
                }
            }
            "goto" => StepGoal::GoTo {
                north_m: need("north_m", r.north_m)?,
                east_m: need("east_m", r.east_m)?,
                height_m: need("height_m", r.height_m)?,
                speed_m_s: need("speed_m_s", r.speed_m_s)?,
                exit_speed_m_s: r.exit_speed_m_s.unwrap_or(0.0),
            },
            "land" => {
                refuse(&[
                    ("north_m", r.north_m),
                    ("east_m", r.east_m),
                    ("height_m", r.height_m),
                    ("speed_m_s", r.speed_m_s),
                    ("exit_speed_m_s", r.exit_speed_m_s),
                ])?;
                StepGoal::Land
            }
            other => {
                return Err(format!(
                    "goal = \"{other}\" is not one of takeoff, hold, goto, land"
                ));
            }
        };
        Ok(Step {
            goal,
            heading_deg: r.heading_deg,
            dwell_s: r.dwell_s.unwrap_or(0.0),
            timeout_s: r.timeout_s,
            fail: r.fail.as_deref().map(FailureSpec::parse).transpose()?,
        })
    }
}

/// The goal of a step. Heights are gear heights above the ground (m), positions north/east of
/// the start (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepGoal {
    /// Vertical take-off to a height.
    Takeoff { height_m: f64 },
    /// Hold a position (absent coordinates: where the step starts).
    Hold {
        north_m: Option<f64>,
        east_m: Option<f64>,
        height_m: Option<f64>,
    },
    /// Fly to a position at a cruise speed (m/s), reaching it at an exit speed (m/s; 0 stops).
    GoTo {
        north_m: f64,
        east_m: f64,
        height_m: f64,
        speed_m_s: f64,
        exit_speed_m_s: f64,
    },
    /// Land where the step starts.
    Land,
}

impl StepGoal {
    /// The goal's name in the file.
    pub fn name(&self) -> &'static str {
        match self {
            StepGoal::Takeoff { .. } => "takeoff",
            StepGoal::Hold { .. } => "hold",
            StepGoal::GoTo { .. } => "goto",
            StepGoal::Land => "land",
        }
    }
}

/// Pass/fail criteria; each absent one is not judged.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Criteria {
    /// The ground speed must reach at least this (m/s).
    pub peak_speed_min_m_s: Option<f64>,
    /// Largest |forward ground speed − its reference| while airborne (m/s).
    pub speed_error_max_m_s: Option<f64>,
    /// Largest |climb rate − its reference| while airborne (m/s).
    pub climb_rate_error_max_m_s: Option<f64>,
    /// Largest |θ − θ_trim(V)| while airborne above 5 m (deg).
    pub pitch_band_deg: Option<f64>,
    /// Largest |φ| while airborne (deg).
    pub roll_max_deg: Option<f64>,
    /// Largest |ψ − ψ_ref| while airborne (deg).
    pub heading_error_max_deg: Option<f64>,
    /// Propeller blade pitch (PL, PR at 0.75 R) bounds (deg).
    pub propeller_pitch_min_deg: Option<f64>,
    pub propeller_pitch_max_deg: Option<f64>,
    /// Rotor speed band (rpm), judged while airborne.
    pub rotor_speed_min_rpm: Option<f64>,
    pub rotor_speed_max_rpm: Option<f64>,
    /// Lowest rotor speed over the governor's reference at the airspeed, while airborne (1).
    pub rotor_speed_min_fraction: Option<f64>,
    /// Largest |θ| while airborne (deg).
    pub pitch_max_deg: Option<f64>,
    /// Largest horizontal ground speed at touch-down (m/s).
    pub touchdown_horizontal_speed_max_m_s: Option<f64>,
    /// Largest descent rate at touch-down (m/s).
    pub touchdown_speed_max_m_s: Option<f64>,
    /// Largest horizontal distance of the final touch-down from the start (m).
    pub landing_distance_max_m: Option<f64>,
    /// The flight must end landed.
    #[serde(default)]
    pub must_land: bool,
}

impl Scenario {
    /// Parses and validates a scenario file's text.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let s: Scenario = toml::from_str(text)?;
        s.validate()?;
        Ok(s)
    }

    /// Checks every value against its allowed range.
    pub fn validate(&self) -> Result<()> {
        if self.name.trim().is_empty() {
            bail!("name must not be empty");
        }
        in_range("duration_s", self.duration_s, 1.0, 86_400.0)?;
        in_range("start.heading_deg", self.start.heading_deg, -360.0, 360.0)?;
        if let Some(v) = self.start.airspeed_m_s {
            in_range("start.airspeed_m_s", v, -10.0, SPEED_MAX_M_S)?;
            in_range("start.height_m", self.start.height_m, 5.0, HEIGHT_MAX_M)?;
        }
        self.wind.validate()?;
        if self.steps.is_empty() {
            bail!("the scenario needs at least one [[step]]");
        }
        for (i, step) in self.steps.iter().enumerate() {
            let key = |k: &str| format!("step[{}].{k}", i + 1);
            if let Some(h) = step.heading_deg {
                in_range(&key("heading_deg"), h, -360.0, 360.0)?;
            }
            in_range(&key("dwell_s"), step.dwell_s, 0.0, 86_400.0)?;
            if let Some(t) = step.timeout_s {
                in_range(&key("timeout_s"), t, 0.1, 86_400.0)?;
            }
            match step.goal {
                StepGoal::Takeoff { height_m } => {
                    in_range(&key("height_m"), height_m, 1.0, HEIGHT_MAX_M)?
                }
                StepGoal::Hold {
                    north_m,
                    east_m,
                    height_m,
                } => {
                    for (k, v) in [("north_m", north_m), ("east_m", east_m)] {
                        if let Some(v) = v {
                            in_range(&key(k), v, -DISTANCE_MAX_M, DISTANCE_MAX_M)?;
                        }
                    }
                    if let Some(h) = height_m {
                        in_range(&key("height_m"), h, 1.0, HEIGHT_MAX_M)?;
                    }
                }
                StepGoal::GoTo {
                    north_m,
                    east_m,
                    height_m,
                    speed_m_s,
                    exit_speed_m_s,
                } => {
                    in_range(&key("north_m"), north_m, -DISTANCE_MAX_M, DISTANCE_MAX_M)?;
                    in_range(&key("east_m"), east_m, -DISTANCE_MAX_M, DISTANCE_MAX_M)?;
                    in_range(&key("height_m"), height_m, 1.0, HEIGHT_MAX_M)?;
                    in_range(&key("speed_m_s"), speed_m_s, 0.5, SPEED_MAX_M_S)?;
                    in_range(&key("exit_speed_m_s"), exit_speed_m_s, 0.0, speed_m_s)?;
                }
                StepGoal::Land => {}
            }
        }
        let c = &self.criteria;
        for (k, v, lo, hi) in [
            (
                "peak_speed_min_m_s",
                c.peak_speed_min_m_s,
                0.0,
                SPEED_MAX_M_S,
            ),
            ("speed_error_max_m_s", c.speed_error_max_m_s, 0.0, 100.0),
            (
                "climb_rate_error_max_m_s",
                c.climb_rate_error_max_m_s,
                0.0,
                100.0,
            ),
            ("pitch_band_deg", c.pitch_band_deg, 0.0, 90.0),
            ("roll_max_deg", c.roll_max_deg, 0.0, 180.0),
            ("heading_error_max_deg", c.heading_error_max_deg, 0.0, 180.0),
            (
                "propeller_pitch_min_deg",
                c.propeller_pitch_min_deg,
                -90.0,
                90.0,
            ),
            (
                "propeller_pitch_max_deg",
                c.propeller_pitch_max_deg,
                -90.0,
                90.0,
            ),
            ("rotor_speed_min_rpm", c.rotor_speed_min_rpm, 0.0, 10_000.0),
            ("rotor_speed_max_rpm", c.rotor_speed_max_rpm, 0.0, 10_000.0),
            (
                "rotor_speed_min_fraction",
                c.rotor_speed_min_fraction,
                0.0,
                1.5,
            ),
            ("pitch_max_deg", c.pitch_max_deg, 0.0, 90.0),
            (
                "touchdown_horizontal_speed_max_m_s",
                c.touchdown_horizontal_speed_max_m_s,
                0.0,
                100.0,
            ),
            (
                "touchdown_speed_max_m_s",
                c.touchdown_speed_max_m_s,
                0.0,
                20.0,
            ),
            (
                "landing_distance_max_m",
                c.landing_distance_max_m,
                0.0,
                DISTANCE_MAX_M,
            ),
        ] {
            if let Some(v) = v {
                in_range(&format!("criteria.{k}"), v, lo, hi)?;
            }
        }
        Ok(())
    }
}

fn in_range(key: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    if !(v >= lo && v <= hi) {
        bail!("{key} = {v} is outside the allowed range {lo} … {hi}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
name = "hop"
duration_s = 60
[[step]]
goal = "takeoff"
height_m = 10
[[step]]
goal = "goto"
north_m = 50
east_m = 0
height_m = 10
speed_m_s = 5
heading_deg = 90
[[step]]
goal = "land"
"#;

    #[test]
    fn a_minimal_scenario_parses_with_defaults() {
        let s = Scenario::from_toml_str(MINIMAL).unwrap();
        assert_eq!(s.steps.len(), 3);
        assert_eq!(s.plant, PlantKind::Nonlinear);
        assert_eq!(s.start.airspeed_m_s, None);
        assert_eq!(s.steps[1].heading_deg, Some(90.0));
        assert!(matches!(s.steps[1].goal, StepGoal::GoTo { speed_m_s, .. } if speed_m_s == 5.0));
        assert!(!s.criteria.must_land);
    }

    #[test]
    fn bad_values_are_refused_naming_the_key_and_range() {
        let text = MINIMAL.replace("speed_m_s = 5", "speed_m_s = 90");
        let e = Scenario::from_toml_str(&text).unwrap_err().to_string();
        assert!(e.contains("step[2].speed_m_s") && e.contains("68"), "{e}");
        let text = MINIMAL.replace("duration_s = 60", "duration_s = nan");
        let e = Scenario::from_toml_str(&text).unwrap_err().to_string();
        assert!(e.contains("duration_s"), "{e}");
        let text = MINIMAL.replace("goal = \"land\"", "goal = \"loop\"");
        assert!(Scenario::from_toml_str(&text).is_err());
        let text = format!("{MINIMAL}\n[criteria]\nroll_max_deg = -1\n");
        let e = Scenario::from_toml_str(&text).unwrap_err().to_string();
        assert!(e.contains("criteria.roll_max_deg"), "{e}");
    }

    #[test]
    fn the_builtin_scenarios_are_valid() {
        for (name, text) in super::super::BUILTIN {
            Scenario::from_toml_str(text).unwrap_or_else(|e| panic!("{name}: {e:#}"));
        }
    }
}
