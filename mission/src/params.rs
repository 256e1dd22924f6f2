//! The vehicle's parameters: one table holding the vehicle's own settings (speed limits,
//! take-off height, simulation settings) and the flight's tunables
//! ([`FlightSystem::tunables`]), served over the MAVLink parameter protocol (and packed as
//! ArduPilot's `param.pck` for MAVLink FTP, [`Params::packed`]) and persisted in the state
//! directory.
//!
//! Values go on the wire as ArduPilot sends them ("cast" encoding: the value as a float), each
//! with its type: the integer settings as ArduPilot types them (`SYSID_THISMAV` INT16,
//! `FS_GCS_ENABLE` INT8, `ARMING_CHECK` INT32), every other one `MAV_PARAM_TYPE_REAL32`. As
//! ArduPilot does, a `PARAM_SET` is read by the parameter's own type whatever type it names;
//! an integer parameter takes only a whole number (within 0.001: the float cast of an integer
//! is exact), where ArduPilot would truncate. A `PARAM_SET` outside a parameter's range, or of
//! an unknown name, changes nothing and is answered with a `PARAM_VALUE` carrying the current
//! value (nothing is sent for an unknown name, as ArduPilot does). Accepted values are written
//! at once to `params.json` in the state directory with [`write_atomic`], so a restart keeps
//! them.

use crate::dialect::{
    MavMessage, MavParamType, PARAM_REQUEST_READ_DATA, PARAM_SET_DATA, PARAM_VALUE_DATA,
};
use crate::flight::{FlightSystem, Tunable};
use crate::link::{Address, Destination, Outgoing};
use crate::persist::write_atomic;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// File of the persisted values inside the state directory.
pub const PARAMS_FILE: &str = "params.json";

/// Names of the vehicle's own parameters (the flight adds its tunables to the table).
pub mod names {
    /// Default cruise speed of go-to goals, missions and RTL (m/s).
    pub const CRUISE_SPEED: &str = "CRUISE_SPEED";
    /// Largest speed a setpoint, DO_CHANGE_SPEED or DO_REPOSITION may ask for (m/s).
    pub const SPEED_MAX: &str = "SPEED_MAX";
    /// Take-off height when NAV_TAKEOFF leaves it open (m above the ground).
    pub const TKOFF_HEIGHT: &str = "TKOFF_HEIGHT";
    /// Height above home at which RTL flies back (m); never below the current height.
    pub const RTL_HEIGHT: &str = "RTL_HEIGHT";
    /// Link time after the last velocity setpoint at which the vehicle holds position (s).
    pub const SETPT_TIMEOUT: &str = "SETPT_TIMEOUT";
    /// Simulation speed over wall time (1), the pacing of the SITL loop.
    pub const SIM_SPEEDUP: &str = "SIM_SPEEDUP";
    /// Steady wind speed (m/s).
    pub const SIM_WIND_SPD: &str = "SIM_WIND_SPD";
    /// Direction the steady wind blows from (deg, clockwise from north).
    pub const SIM_WIND_DIR: &str = "SIM_WIND_DIR";
    /// System id of the vehicle; takes effect at the next start.
    pub const SYSID_THISMAV: &str = "SYSID_THISMAV";
    /// Link-loss failsafe: 0 off (the default), 1 on.
    pub const FS_GCS_ENABLE: &str = "FS_GCS_ENABLE";
    /// Simulated time without a ground-station HEARTBEAT after which the vehicle holds (s).
    pub const FS_GCS_TIMEOUT: &str = "FS_GCS_TIMEOUT";
    /// Further simulated time of silence after which the hold becomes an RTL (s).
    pub const FS_GCS_RTL_DELAY: &str = "FS_GCS_RTL_DELAY";
    /// Pre-arm checks: 1 (the default) refuses arming off the ground (and reports the vehicle
    /// not armable there); 0 skips that check, as ArduPilot's `ARMING_CHECK` = 0 skips its
    /// pre-arm checks. The mode check and a plant fault refuse arming either way.
    pub const ARMING_CHECK: &str = "ARMING_CHECK";
    /// Farthest a mission's waypoint may lie from home over the ground (m); an upload with
    /// an item beyond it is refused.
    pub const MIS_MAX_DIST: &str = "MIS_MAX_DIST";
    /// Autorotation after a total power loss: 1 (the default) enters AUTOROTATE, 0 lands.
    pub const AROT_ENABLE: &str = "AROT_ENABLE";
    /// After a lost propeller: 0 (the default) lands where it is, 1 returns to launch.
    pub const FS_PROP_ACTION: &str = "FS_PROP_ACTION";
    /// 1 persists the failure injections below like every other parameter; 0 (the default)
    /// keeps them for this run only.
    pub const SIM_FAIL_SAVE: &str = "SIM_FAIL_SAVE";
    /// Failure injections, flight tunables taking effect when set: 0 none, 1 total power
    /// loss, 2 one engine out.
    pub const SIM_ENG_FAIL: &str = "SIM_ENG_FAIL";
    /// 0 none, i: the aircraft file's i-th propeller lost (the X3-class: 1 left, 2 right).
    pub const SIM_PROP_FAIL: &str = "SIM_PROP_FAIL";
    /// 0 none, 1–6: A1, B1, Pd, θ0, Pa, δr jammed where it is.
    pub const SIM_ACT_JAM: &str = "SIM_ACT_JAM";
    /// 0 none, ±1–6: the same actuators running away to their upper (+) or lower (−) limit.
    pub const SIM_ACT_RUNAWAY: &str = "SIM_ACT_RUNAWAY";
}

/// The type of a parameter on the wire and in `param.pck`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    Int8,
    Int16,
    Int32,
    Real32,
}

impl ParamKind {
    /// The type of a parameter by name: the integer settings as ArduPilot types them, every
    /// other parameter (the flight's tunables included) a 32-bit float.
    pub fn of(name: &str) -> Self {
        match name {
            names::FS_GCS_ENABLE
            | names::AROT_ENABLE
            | names::FS_PROP_ACTION
            | names::SIM_FAIL_SAVE
            | names::SIM_ENG_FAIL
            | names::SIM_PROP_FAIL
            | names::SIM_ACT_JAM
            | names::SIM_ACT_RUNAWAY => ParamKind::Int8,
            names::SYSID_THISMAV => ParamKind::Int16,
            names::ARMING_CHECK => ParamKind::Int32,
            _ => ParamKind::Real32,
        }
    }

    /// The MAV_PARAM_TYPE of PARAM_VALUE.
    pub fn mav_type(self) -> MavParamType {
        match self {
            ParamKind::Int8 => MavParamType::MAV_PARAM_TYPE_INT8,
            ParamKind::Int16 => MavParamType::MAV_PARAM_TYPE_INT16,
            ParamKind::Int32 => MavParamType::MAV_PARAM_TYPE_INT32,
            ParamKind::Real32 => MavParamType::MAV_PARAM_TYPE_REAL32,
        }
    }

    /// ArduPilot's `ap_var_type` number, used by `param.pck` (INT8 1, INT16 2, INT32 3, FLOAT 4).
    pub fn ap_type(self) -> u8 {
        match self {
            ParamKind::Int8 => 1,
            ParamKind::Int16 => 2,
            ParamKind::Int32 => 3,
            ParamKind::Real32 => 4,
        }
    }

    /// The value's bytes in `param.pck` (little-endian, of the type's size).
    pub fn pack(self, value: f64) -> Vec<u8> {
        match self {
            ParamKind::Int8 => (value.round() as i8).to_le_bytes().to_vec(),
            ParamKind::Int16 => (value.round() as i16).to_le_bytes().to_vec(),
            ParamKind::Int32 => (value.round() as i32).to_le_bytes().to_vec(),
            ParamKind::Real32 => (value as f32).to_le_bytes().to_vec(),
        }
    }

    fn integer(self) -> bool {
        self != ParamKind::Real32
    }
}

/// How far from a whole number the value of an integer parameter may be (float round-off).
const INTEGER_TOLERANCE: f64 = 1e-3;

/// The flight envelope's top speed (m/s): the X3-class compound's 68 m/s cruise.
pub const ENVELOPE_SPEED_M_S: f64 = 68.0;

/// One parameter of the vehicle itself, with its default and range.
#[derive(Debug, Clone, Copy)]
struct VehicleParam {
    name: &'static str,
    default: f64,
    min: f64,
    max: f64,
}

const VEHICLE_PARAMS: [VehicleParam; 17] = [
    VehicleParam {
        name: names::CRUISE_SPEED,
        default: 20.0,
        min: 1.0,
        max: ENVELOPE_SPEED_M_S,
    },
    VehicleParam {
        name: names::SPEED_MAX,
        default: ENVELOPE_SPEED_M_S,
        min: 1.0,
        max: ENVELOPE_SPEED_M_S,
    },
    VehicleParam {
        name: names::TKOFF_HEIGHT,
        default: 10.0,
        min: 1.0,
        max: 1000.0,
    },
    VehicleParam {
        name: names::RTL_HEIGHT,
        default: 30.0,
        min: 5.0,
        max: 1000.0,
    },
    VehicleParam {
        name: names::SETPT_TIMEOUT,
        default: 3.0,
        min: 0.1,
        max: 60.0,
    },
    VehicleParam {
        name: names::SIM_SPEEDUP,
        default: 1.0,
        min: 0.1,
        max: 1000.0,
    },
    VehicleParam {
        name: names::SIM_WIND_SPD,
        default: 0.0,
        min: 0.0,
        max: 30.0,
    },
    VehicleParam {
        name: names::SIM_WIND_DIR,
        default: 0.0,
        min: 0.0,
        max: 360.0,
    },
    VehicleParam {
        name: names::SYSID_THISMAV,
        default: 1.0,
        min: 1.0,
        max: 250.0,
    },
    VehicleParam {
        name: names::FS_GCS_ENABLE,
        default: 0.0,
        min: 0.0,
        max: 1.0,
    },
    VehicleParam {
        name: names::FS_GCS_TIMEOUT,
        default: 5.0,
        min: 1.0,
        max: 120.0,
    },
    VehicleParam {
        name: names::FS_GCS_RTL_DELAY,
        default: 10.0,
        min: 0.0,
        max: 600.0,
    },
    VehicleParam {
        name: names::ARMING_CHECK,
        default: 1.0,
        min: 0.0,
        max: 1.0,
    },
    VehicleParam {
        name: names::MIS_MAX_DIST,
        default: 100_000.0,
        min: 100.0,
        max: 1_000_000.0,
    },
    VehicleParam {
        name: names::AROT_ENABLE,
        default: 1.0,
        min: 0.0,
        max: 1.0,
    },
    VehicleParam {
        name: names::FS_PROP_ACTION,
        default: 0.0,
        min: 0.0,
        max: 1.0,
    },
    VehicleParam {
        name: names::SIM_FAIL_SAVE,
        default: 0.0,
        min: 0.0,
        max: 1.0,
    },
];

/// Who applies a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Owner {
    /// Read by the vehicle protocol or the SITL loop.
    Vehicle,
    /// A tunable of the flight, applied with [`FlightSystem::set_tunable`].
    Flight,
}

#[derive(Debug, Clone)]
struct Param {
    name: String,
    value: f64,
    /// The value the table started with: the vehicle's default, a tunable's initial value.
    default: f64,
    kind: ParamKind,
    /// The value to persist instead of `value` while a command-line override holds.
    persisted: Option<f64>,
    min: f64,
    max: f64,
    owner: Owner,
    /// Saved to the state directory (a failure injection only with `SIM_FAIL_SAVE` = 1).
    persist: bool,
}

/// Why a value was not taken.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("unknown parameter {0:?}")]
    Unknown(String),
    #[error("parameter {name} = {value} is outside {min}..={max}")]
    OutOfRange {
        name: String,
        value: f64,
        min: f64,
        max: f64,
    },
    #[error("parameter {name} is an integer: {value} is not a whole number")]
    NotInteger { name: String, value: f64 },
    #[error("the flight refused {name} = {value}: {reason}")]
    Refused {
        name: String,
        value: f64,
        reason: String,
    },
    #[error("cannot write the parameters to {path}: {reason}")]
    Write { path: String, reason: String },
}

/// The parameter table.
#[derive(Debug, Clone)]
pub struct Params {
    params: Vec<Param>,
    /// Where accepted values are saved; `None` keeps them in memory only.
    file: Option<PathBuf>,
}

impl Params {
    /// The vehicle's parameters at their defaults followed by the flight's tunables at their
    /// current values; `state_dir` is where values are persisted (`None`: not persisted).
    pub fn new(tunables: Vec<Tunable>, state_dir: Option<&Path>) -> Self {
        let mut params: Vec<Param> = VEHICLE_PARAMS
            .iter()
            .map(|p| Param {
                name: p.name.to_string(),
                value: p.default,
                default: p.default,
                kind: ParamKind::of(p.name),
                persisted: None,
                min: p.min,
                max: p.max,
                owner: Owner::Vehicle,
                persist: true,
            })
            .collect();
        for t in tunables {
            if params.iter().any(|p| p.name == t.name) {
                continue;
            }
            params.push(Param {
                kind: ParamKind::of(&t.name),
                name: t.name,
                value: t.value,
                default: t.value,
                persisted: None,
                min: t.min,
                max: t.max,
                owner: Owner::Flight,
                persist: t.persist,
            });
        }
        Self {
            params,
            file: state_dir.map(|d| d.join(PARAMS_FILE)),
        }
    }

    /// Reads the persisted values (if the file exists) and applies them, the flight's through
    /// `flight`. Returns one warning per value that was not taken (unknown, out of range,
    /// unreadable file); those parameters keep their defaults.
    pub fn load(&mut self, flight: &mut dyn FlightSystem) -> Vec<String> {
        let Some(path) = self.file.clone() else {
            return Vec::new();
        };
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Vec::new(),
            Err(e) => return vec![format!("cannot read {}: {e}", path.display())],
        };
        let stored: BTreeMap<String, f64> = match serde_json::from_str(&text) {
            Ok(m) => m,
            Err(e) => return vec![format!("{} is not a parameter file: {e}", path.display())],
        };
        let mut warnings = Vec::new();
        for (name, value) in stored {
            match self.apply(&name, value, flight) {
                Ok(i) => self.params[i].persisted = None,
                Err(e) => warnings.push(format!("{}: {e}", path.display())),
            }
        }
        warnings
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.params.len()
    }

    /// Whether the table is empty (never, in practice: the vehicle has its own parameters).
    pub fn is_empty(&self) -> bool {
        self.params.is_empty()
    }

    /// The current value of a parameter.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.index(name).map(|i| self.params[i].value)
    }

    /// The value of one of the vehicle's own parameters ([`names`]).
    ///
    /// # Panics
    /// If `name` is not one of them (a programming error, not input).
    pub fn vehicle(&self, name: &str) -> f64 {
        match self.index(name) {
            Some(i) if self.params[i].owner == Owner::Vehicle => self.params[i].value,
            _ => panic!("{name} is not a vehicle parameter"),
        }
    }

    /// Sets a parameter (through `flight` for its tunables) and persists the table.
    pub fn set(
        &mut self,
        name: &str,
        value: f64,
        flight: &mut dyn FlightSystem,
    ) -> Result<(), ParamError> {
        let i = self.apply(name, value, flight)?;
        self.params[i].persisted = None;
        self.save()
    }

    /// Replaces a parameter's default before [`Params::load`]: the value this state directory
    /// starts with and saves (an instance's own system id), which a stored value overrides.
    pub fn set_default(
        &mut self,
        name: &str,
        value: f64,
        flight: &mut dyn FlightSystem,
    ) -> Result<(), ParamError> {
        self.apply(name, value, flight).map(|_| ())
    }

    /// Sets a parameter for this run only (a command-line override): later saves keep the
    /// value it had before, until a [`Params::set`] of it.
    pub fn set_transient(
        &mut self,
        name: &str,
        value: f64,
        flight: &mut dyn FlightSystem,
    ) -> Result<(), ParamError> {
        let i = self.known(name)?;
        let before = self.params[i].persisted.unwrap_or(self.params[i].value);
        self.apply(name, value, flight)?;
        self.params[i].persisted = Some(before);
        Ok(())
    }

    /// The index of parameter `name`, or [`ParamError::Unknown`].
    fn known(&self, name: &str) -> Result<usize, ParamError> {
        self.index(name)
            .ok_or_else(|| ParamError::Unknown(name.to_string()))
    }

    /// Sets parameter `name` to `value` when it is known, in range and (for an integer one)
    /// whole, and `flight` accepts it for its tunables; returns its index.
    fn apply(
        &mut self,
        name: &str,
        value: f64,
        flight: &mut dyn FlightSystem,
    ) -> Result<usize, ParamError> {
        let i = self.known(name)?;
        let p = &mut self.params[i];
        if !(value.is_finite() && value >= p.min && value <= p.max) {
            return Err(ParamError::OutOfRange {
                name: p.name.clone(),
                value,
                min: p.min,
                max: p.max,
            });
        }
        let value = if p.kind.integer() {
            if (value - value.round()).abs() > INTEGER_TOLERANCE {
                return Err(ParamError::NotInteger {
                    name: p.name.clone(),
                    value,
                });
            }
            value.round()
        } else {
            value
        };
        if p.owner == Owner::Flight {
            flight
                .set_tunable(&p.name, value)
                .map_err(|reason| ParamError::Refused {
                    name: p.name.clone(),
                    value,
                    reason,
                })?;
        }
        p.value = value;
        Ok(i)
    }

    fn save(&self) -> Result<(), ParamError> {
        let Some(path) = &self.file else {
            return Ok(());
        };
        let all = self.vehicle(names::SIM_FAIL_SAVE) == 1.0;
        let map: BTreeMap<&str, f64> = self
            .params
            .iter()
            .filter(|p| p.persist || all)
            .map(|p| (p.name.as_str(), p.persisted.unwrap_or(p.value)))
            .collect();
        let mut text = serde_json::to_string_pretty(&map).expect("a map of numbers serialises");
        text.push('\n');
        write_atomic(path, text.as_bytes()).map_err(|e| ParamError::Write {
            path: path.display().to_string(),
            reason: e.to_string(),
        })
    }

    /// Every parameter in index order: name, type, current value and default.
    pub fn entries(&self) -> impl Iterator<Item = (&str, ParamKind, f64, f64)> {
        self.params
            .iter()
            .map(|p| (p.name.as_str(), p.kind, p.value, p.default))
    }

    /// The table as ArduPilot's packed parameter file (`@PARAM/param.pck`) with parameters
    /// `start..start + count` (index order). Header: magic (0x671b, or 0x671c with defaults),
    /// the number of entries in the file, the number of parameters on the vehicle (u16, little
    /// endian). Each entry: `type | flags << 4` (flag bit 0: a default follows), `common |
    /// (suffix length − 1) << 4` where `common` is the number of leading name characters (at
    /// most 15) shared with the previous entry, the name's remaining characters, the value,
    /// then with `with_defaults` the default when it differs from the value. Zero bytes pad
    /// the file so that no entry straddles a `block`-byte boundary (as ArduPilot pads for its
    /// read size), which a reader skips.
    pub fn packed(&self, with_defaults: bool, start: usize, count: usize, block: usize) -> Vec<u8> {
        let chosen: Vec<&Param> = self.params.iter().skip(start).take(count).collect();
        let magic: u16 = if with_defaults { 0x671c } else { 0x671b };
        let mut out = Vec::new();
        out.extend_from_slice(&magic.to_le_bytes());
        out.extend_from_slice(&(chosen.len() as u16).to_le_bytes());
        out.extend_from_slice(&(self.params.len() as u16).to_le_bytes());
        let mut previous: &str = "";
        for p in chosen {
            let name = p.name.as_bytes();
            let common = name
                .iter()
                .zip(previous.as_bytes())
                .take_while(|(a, b)| a == b)
                .count()
                .min(15)
                // At least one character is left to write (a name equal to the previous one
                // cannot happen: names are unique).
                .min(name.len() - 1);
            let suffix = &name[common..];
            let with_default = with_defaults && p.default.to_bits() != p.value.to_bits();
            let mut entry = vec![
                p.kind.ap_type() | (u8::from(with_default) << 4),
                (common as u8) | (((suffix.len() - 1) as u8) << 4),
            ];
            entry.extend_from_slice(suffix);
            entry.extend(p.kind.pack(p.value));
            if with_default {
                entry.extend(p.kind.pack(p.default));
            }
            let used = out.len() % block;
            if used + entry.len() > block && entry.len() <= block {
                out.resize(out.len() + block - used, 0);
            }
            out.extend(entry);
            previous = &p.name;
        }
        out
    }

    fn index(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|p| p.name == name)
    }

    /// The PARAM_VALUE of parameter `index`.
    fn value_message(&self, index: usize) -> MavMessage {
        let p = &self.params[index];
        MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: p.value as f32,
            param_count: self.params.len() as u16,
            param_index: index as u16,
            param_id: p.name.as_str().into(),
            param_type: p.kind.mav_type(),
        })
    }

    /// PARAM_REQUEST_LIST: every parameter, to the requester.
    pub fn handle_request_list(&self, from: Address, out: &mut Vec<Outgoing>) {
        for i in 0..self.params.len() {
            out.push(Outgoing {
                destination: Destination::To(from),
                message: self.value_message(i),
            });
        }
    }

    /// PARAM_REQUEST_READ: one parameter by index (≥ 0) or by name (index −1), to the
    /// requester; nothing for an unknown one.
    pub fn handle_request_read(
        &self,
        from: Address,
        req: &PARAM_REQUEST_READ_DATA,
        out: &mut Vec<Outgoing>,
    ) {
        let index = if req.param_index >= 0 {
            Some(req.param_index as usize).filter(|&i| i < self.params.len())
        } else {
            self.index(param_name(&req.param_id[..]).as_str())
        };
        if let Some(i) = index {
            out.push(Outgoing {
                destination: Destination::To(from),
                message: self.value_message(i),
            });
        }
    }

    /// PARAM_SET: the PARAM_VALUE (new value, or the old one when refused) goes to every
    /// peer, as other ground stations track parameters too. Returns the name of a parameter
    /// that changed, or the error why it did not.
    pub fn handle_set(
        &mut self,
        req: &PARAM_SET_DATA,
        flight: &mut dyn FlightSystem,
        out: &mut Vec<Outgoing>,
    ) -> Result<String, ParamError> {
        let name = param_name(&req.param_id[..]);
        let result = self.set(&name, f64::from(req.param_value), flight);
        if let Some(i) = self.index(&name) {
            out.push(Outgoing {
                destination: Destination::Broadcast,
                message: self.value_message(i),
            });
        }
        result.map(|()| name)
    }
}

/// A param_id as text: up to 16 bytes, NUL-terminated when shorter.
fn param_name(id: &[u8]) -> String {
    let end = id.iter().position(|&b| b == 0).unwrap_or(id.len());
    String::from_utf8_lossy(&id[..end]).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::PointMass;

    /// A tunable marked not to persist (the failure injections) stays out of params.json
    /// unless SIM_FAIL_SAVE = 1; the others are saved as always.
    #[test]
    fn failure_injections_persist_only_when_asked() {
        let dir = std::env::temp_dir().join(format!("params-failures-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let mut f = PointMass::new();
        let mut tunables = f.tunables();
        tunables.push(Tunable {
            name: "TEST_GAIN2".into(),
            value: 1.0,
            min: 0.0,
            max: 10.0,
            persist: false,
        });
        let mut p = Params::new(tunables, Some(&dir));
        p.set("TEST_GAIN", 3.0, &mut f).unwrap();
        let stored = || std::fs::read_to_string(dir.join(PARAMS_FILE)).unwrap();
        assert!(stored().contains("TEST_GAIN") && !stored().contains("TEST_GAIN2"));
        p.set(names::SIM_FAIL_SAVE, 1.0, &mut f).unwrap();
        assert!(stored().contains("TEST_GAIN2"), "{}", stored());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn command_line_overrides_are_not_persisted() {
        let dir = std::env::temp_dir().join(format!("params-override-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut f = PointMass::new();
        let mut p = Params::new(f.tunables(), Some(&dir));
        p.set_transient(names::SIM_SPEEDUP, 30.0, &mut f).unwrap();
        assert_eq!(p.get(names::SIM_SPEEDUP), Some(30.0));
        // saving for another parameter keeps the speed-up's stored value
        p.set(names::CRUISE_SPEED, 40.0, &mut f).unwrap();
        let mut again = Params::new(f.tunables(), Some(&dir));
        assert!(again.load(&mut f).is_empty());
        assert_eq!(again.get(names::SIM_SPEEDUP), Some(1.0));
        assert_eq!(again.get(names::CRUISE_SPEED), Some(40.0));
        // out of range and unknown names are refused with the field and the range
        let e = again.set(names::SIM_SPEEDUP, 5000.0, &mut f).unwrap_err();
        assert_eq!(
            e.to_string(),
            "parameter SIM_SPEEDUP = 5000 is outside 0.1..=1000"
        );
        assert_eq!(again.get(names::SIM_SPEEDUP), Some(1.0));
        assert!(matches!(
            again.set("NOPE", 1.0, &mut f),
            Err(ParamError::Unknown(_))
        ));
        // outside a tunable's range: refused before the flight sees it
        assert!(again.set("TEST_GAIN", 11.0, &mut f).is_err());
        assert_eq!(again.get("TEST_GAIN"), Some(1.0));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_instance_default_survives_a_save_and_a_restart() {
        let dir = std::env::temp_dir().join(format!("params-default-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut f = PointMass::new();
        let start = |f: &mut PointMass| {
            let mut p = Params::new(f.tunables(), Some(&dir));
            p.set_default(names::SYSID_THISMAV, 3.0, f).unwrap();
            assert!(p.load(f).is_empty());
            p
        };
        let mut p = start(&mut f);
        // A save for another parameter must not store the table's default (1) for it.
        p.set(names::CRUISE_SPEED, 40.0, &mut f).unwrap();
        let mut again = start(&mut f);
        assert_eq!(again.get(names::SYSID_THISMAV), Some(3.0));
        // A value set by a ground station still wins over the default.
        again.set(names::SYSID_THISMAV, 7.0, &mut f).unwrap();
        assert_eq!(start(&mut f).get(names::SYSID_THISMAV), Some(7.0));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
