//! An aircraft definition: the TOML file's raw form, its validation into SI component
//! parameters, and the built-in aircraft shipped with the program.
//!
//! A file is refused as a whole at load when any value is missing, of the wrong type, unknown,
//! non-finite or out of range; the error names the dotted key (`rotor[0].radius_m`), the value
//! and the allowed range. Every numeric line of the shipped files carries its source or the mark
//! `[E]` (estimate) in a comment; a test checks that none is left unmarked.

use crate::actuators::{Actuators, RawActuators};
use crate::aerofoil::{Aerofoil, RawAerofoil};
use crate::drivetrain::{Drivetrain, RawDrivetrain};
use crate::fuselage::{Fuselage, RawFuselage};
use crate::ground::{self, GearLeg, RawGearLeg};
use crate::propeller::{Propeller, RawPropeller};
use crate::rigid_body::{MassProperties, RawMass};
use crate::rotor::{RawRotor, Rotor};
use crate::surfaces::{RawSurface, Surface};
use crate::validate::ConfigError;
use serde::Deserialize;
use std::path::Path;

/// The built-in aircraft: (name, file text). The first is the default.
pub const BUILTIN: [(&str, &str); 3] = [
    ("x3", include_str!("../aircraft/x3.toml")),
    ("lynx", include_str!("../aircraft/lynx.toml")),
    ("bo105", include_str!("../aircraft/bo105.toml")),
];

/// Descriptive header of an aircraft file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawInfo {
    pub name: String,
    pub description: String,
    /// The sources the value comments cite, as "[S1] author, title, …".
    pub sources: Vec<String>,
}

/// An aircraft file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAircraft {
    pub aircraft: RawInfo,
    pub mass: RawMass,
    pub aerofoil: Vec<RawAerofoil>,
    pub rotor: Vec<RawRotor>,
    #[serde(default)]
    pub propeller: Vec<RawPropeller>,
    pub drivetrain: RawDrivetrain,
    #[serde(default)]
    pub surface: Vec<RawSurface>,
    pub fuselage: RawFuselage,
    pub actuators: RawActuators,
    pub gear: Vec<RawGearLeg>,
}

/// A validated aircraft, every value in SI units.
#[derive(Debug, Clone)]
pub struct Aircraft {
    pub name: String,
    pub description: String,
    pub mass: MassProperties,
    /// Lifting rotors; the first is the main rotor (its wake washes the airframe, its shaft
    /// carries the drivetrain's reaction torque).
    pub rotors: Vec<Rotor>,
    pub propellers: Vec<Propeller>,
    pub drivetrain: Drivetrain,
    pub surfaces: Vec<Surface>,
    pub fuselage: Fuselage,
    pub actuators: Actuators,
    pub gear: Vec<GearLeg>,
}

impl Aircraft {
    /// Parses and validates an aircraft file's text.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let raw: RawAircraft = toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
        Self::from_raw(&raw)
    }

    /// Reads, parses and validates an aircraft file.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ConfigError::Parse(format!("cannot read {}: {e}", path.display())))?;
        Self::from_toml_str(&text)
    }

    /// A built-in aircraft by name (`x3`, `lynx`, `bo105`).
    pub fn builtin(name: &str) -> Result<Self, ConfigError> {
        let (_, text) = BUILTIN.iter().find(|(n, _)| *n == name).ok_or_else(|| {
            let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
            ConfigError::invalid("aircraft", format!("no built-in aircraft `{name}`; built in: {}", names.join(", ")))
        })?;
        Self::from_toml_str(text)
    }

    /// The default aircraft: the X3-class box-wing compound.
    pub fn default_aircraft() -> Self {
        Self::builtin(BUILTIN[0].0).expect("the built-in default aircraft file is valid (tested)")
    }

    /// Validates a parsed file.
    pub fn from_raw(raw: &RawAircraft) -> Result<Self, ConfigError> {
        let mut aerofoils: Vec<Aerofoil> = Vec::with_capacity(raw.aerofoil.len());
        for (i, a) in raw.aerofoil.iter().enumerate() {
            let section = format!("aerofoil[{i}]");
            if aerofoils.iter().any(|b| b.name == a.name()) {
                return Err(ConfigError::invalid(format!("{section}.name"), format!("`{}` is defined twice", a.name())));
            }
            aerofoils.push(Aerofoil::from_raw(&section, a)?);
        }
        let find = |key: String, name: &str| {
            aerofoils.iter().find(|a| a.name == name).cloned().ok_or_else(|| {
                let names: Vec<&str> = aerofoils.iter().map(|a| a.name.as_str()).collect();
                ConfigError::invalid(key, format!("no aerofoil named `{name}` (defined: {})", names.join(", ")))
            })
        };
        if raw.rotor.is_empty() {
            return Err(ConfigError::invalid("rotor", "at least one rotor is needed"));
        }
        let rotors = raw
            .rotor
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let section = format!("rotor[{i}]");
                let foil = find(format!("{section}.aerofoil"), &r.aerofoil)?;
                Rotor::from_raw(&section, r, foil)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let propellers = raw
            .propeller
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let section = format!("propeller[{i}]");
                let foil = find(format!("{section}.aerofoil"), &p.aerofoil)?;
                Propeller::from_raw(&section, p, foil)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let surfaces = raw
            .surface
            .iter()
            .enumerate()
            .map(|(i, s)| Surface::from_raw(&format!("surface[{i}]"), s))
            .collect::<Result<Vec<_>, _>>()?;
        if raw.gear.is_empty() {
            return Err(ConfigError::invalid("gear", "at least three gear legs are needed to stand"));
        }
        Ok(Self {
            name: raw.aircraft.name.clone(),
            description: raw.aircraft.description.clone(),
            mass: MassProperties::from_raw("mass", &raw.mass)?,
            rotors,
            propellers,
            drivetrain: Drivetrain::from_raw("drivetrain", &raw.drivetrain)?,
            surfaces,
            fuselage: Fuselage::from_raw("fuselage", &raw.fuselage)?,
            actuators: Actuators::from_raw("actuators", &raw.actuators)?,
            gear: ground::gear_from_raw(&raw.gear)?,
        })
    }
}
