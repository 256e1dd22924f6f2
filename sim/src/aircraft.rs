//! An aircraft definition: the TOML file's raw form, its validation into SI component
//! parameters, and the built-in aircraft shipped with the program.
//!
//! A file is refused as a whole at load when any value is missing, of the wrong type, unknown,
//! non-finite or out of range; the error names the dotted key (`rotor[0].radius_m`), the value
//! and the allowed range. Every numeric line of the shipped files carries its source or the mark
//! `[E]` (estimate) in a comment; a test checks that none is left unmarked.

use crate::actuators::{Actuators, RawActuators};
use crate::aerofoil::{Aerofoil, RawAerofoil};
use crate::controls::Controls;
use crate::drivetrain::{Drivetrain, RawDrivetrain};
use crate::fuselage::{Fuselage, RawFuselage};
use crate::ground::{self, GearLeg, RawGearLeg};
use crate::propeller::{Propeller, RawPropeller};
use crate::rigid_body::{MassProperties, RawMass};
use crate::rotor::{MAX_ROTORS, RawRotor, Rotor};
use crate::surfaces::{RawSurface, Surface};
use crate::trim::{RawTrimSchedule, TrimSchedule};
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
    #[serde(default)]
    pub trim: Option<RawTrimSchedule>,
}

/// A validated aircraft, every value in SI units.
#[derive(Debug, Clone)]
pub struct Aircraft {
    pub name: String,
    pub description: String,
    /// The airframe without the lifting rotors' blades: its mass and its inertia about the
    /// aircraft's CG (as Padfield's Helisim tables give them). The plant adds the blades from
    /// their own data (`[[rotor]]`): see [`Aircraft::total_mass_kg`].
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
    /// How trim resolves the redundant controls.
    pub trim: TrimSchedule,
}

impl Aircraft {
    /// The controls on the ground: cyclic, propellers and rudder centred, collective at flat
    /// pitch — the collective that puts the blade at zero pitch at 75 % radius (the thrust-
    /// weighted station of a linearly twisted blade), θ0 = −0.75·θtw, inside the actuator
    /// range.
    pub fn flat_pitch(&self) -> Controls {
        let twist = self.rotors.first().map_or(0.0, |r| r.twist_rad);
        let range = &self.actuators.channels[Controls::THETA0];
        Controls {
            theta0_rad: (-0.75 * twist).clamp(range.min_rad, range.max_rad),
            ..Controls::default()
        }
    }

    /// The mass of the whole aircraft: the airframe's (`[mass]`, without the lifting rotors'
    /// blades) and every blade's (kg).
    pub fn total_mass_kg(&self) -> f64 {
        self.mass.mass_kg
            + self
                .rotors
                .iter()
                .map(|r| r.blade_set_mass_kg())
                .sum::<f64>()
    }

    /// First mass moment of the airframe alone about the aircraft's CG (kg m, body axes). The
    /// positions in the file are measured from the CG of the whole aircraft with its blades at
    /// zero flap, so the airframe's own CG sits where it balances the blades there.
    pub fn airframe_first_moment_body(&self) -> nalgebra::Vector3<f64> {
        -self
            .rotors
            .iter()
            .map(|r| r.blades_at_rest_body().0)
            .sum::<nalgebra::Vector3<f64>>()
    }

    /// The whole aircraft as one rigid body with its blades at zero flap, averaged over
    /// azimuth: total mass and inertia about the CG. The nonlinear plant uses the blades'
    /// instantaneous position instead; this is for models that hold the blades rigid (the
    /// LPV plant's gear reaction).
    pub fn rigid_mass_at_rest(&self) -> MassProperties {
        let inertia_body = self.mass.inertia_body
            + self
                .rotors
                .iter()
                .map(|r| r.blades_at_rest_body().1)
                .sum::<nalgebra::Matrix3<f64>>();
        MassProperties {
            mass_kg: self.total_mass_kg(),
            inertia_body,
        }
    }

    /// Parses and validates an aircraft file's text.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let raw: RawAircraft =
            toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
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
            ConfigError::invalid(
                "aircraft",
                format!(
                    "no built-in aircraft `{name}`; built in: {}",
                    names.join(", ")
                ),
            )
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
                return Err(ConfigError::invalid(
                    format!("{section}.name"),
                    format!("`{}` is defined twice", a.name()),
                ));
            }
            aerofoils.push(Aerofoil::from_raw(&section, a)?);
        }
        let find = |key: String, name: &str| {
            aerofoils
                .iter()
                .find(|a| a.name == name)
                .cloned()
                .ok_or_else(|| {
                    let names: Vec<&str> = aerofoils.iter().map(|a| a.name.as_str()).collect();
                    ConfigError::invalid(
                        key,
                        format!("no aerofoil named `{name}` (defined: {})", names.join(", ")),
                    )
                })
        };
        if raw.rotor.is_empty() || raw.rotor.len() > MAX_ROTORS {
            return Err(ConfigError::invalid(
                "rotor",
                format!(
                    "1 to {MAX_ROTORS} rotors are supported, found {}",
                    raw.rotor.len()
                ),
            ));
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
            return Err(ConfigError::invalid(
                "gear",
                "at least three gear legs are needed to stand",
            ));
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
            trim: match &raw.trim {
                Some(t) => TrimSchedule::from_raw("trim", t)?,
                None => TrimSchedule::default(),
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_aircraft_loads() {
        for (name, _) in BUILTIN {
            let a = Aircraft::builtin(name).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(!a.rotors.is_empty() && a.gear.len() >= 3, "{name}");
        }
        assert!(Aircraft::builtin("concorde").is_err());
    }

    /// Every numeric value of a shipped file states its source: a `[S…]` citation or an `[E]`
    /// estimate mark in the comment of its line, or it is a model setting or a definition said
    /// to be one.
    #[test]
    fn every_shipped_value_cites_a_source() {
        for (name, text) in BUILTIN {
            for (n, line) in text.lines().enumerate() {
                let code = line.split('#').next().unwrap_or("").trim();
                let Some((_, value)) = code.split_once('=') else {
                    continue;
                };
                let v = value.trim().trim_start_matches('[').trim_start();
                let numeric = v.starts_with(|c: char| c.is_ascii_digit() || c == '-' || c == '.');
                if !numeric {
                    continue;
                }
                let comment = line.split_once('#').map(|(_, c)| c).unwrap_or("");
                let cited = comment.contains("[S")
                    || comment.contains("[E]")
                    || comment.contains("model resolution")
                    || comment.contains("breakpoints")
                    || comment.contains("definition");
                assert!(
                    cited,
                    "{name}.toml line {}: `{}` has no source",
                    n + 1,
                    line.trim()
                );
            }
        }
    }

    fn x3_text() -> &'static str {
        BUILTIN[0].1
    }

    #[test]
    fn a_missing_key_is_refused_naming_it() {
        let text = x3_text().replacen("radius_m = 6.3", "", 1);
        let e = Aircraft::from_toml_str(&text).unwrap_err().to_string();
        assert!(e.contains("radius_m"), "{e}");
    }

    #[test]
    fn a_negative_radius_is_refused_naming_key_and_range() {
        let text = x3_text().replacen("radius_m = 6.3", "radius_m = -6.3", 1);
        let e = Aircraft::from_toml_str(&text).unwrap_err();
        assert_eq!(e.key(), Some("rotor[0].radius_m"));
        assert!(
            e.to_string().contains("-6.3") && e.to_string().contains("0.2 to 30"),
            "{e}"
        );
    }

    #[test]
    fn a_nan_is_refused_naming_the_key() {
        let text = x3_text().replacen("mass_kg = 4925.0", "mass_kg = nan", 1);
        let e = Aircraft::from_toml_str(&text).unwrap_err();
        assert_eq!(e.key(), Some("mass.mass_kg"));
    }

    #[test]
    fn an_unknown_aerofoil_or_key_is_refused() {
        let text = x3_text().replacen(
            "aerofoil = \"main_rotor_section\"",
            "aerofoil = \"naca\"",
            1,
        );
        let e = Aircraft::from_toml_str(&text).unwrap_err();
        assert_eq!(e.key(), Some("rotor[0].aerofoil"));
        let text = x3_text().replacen("mass_kg = 4925.0", "mass_kg = 4925.0\nmass_lb = 1.0", 1);
        let e = Aircraft::from_toml_str(&text).unwrap_err().to_string();
        assert!(e.contains("mass_lb"), "{e}");
    }
}
