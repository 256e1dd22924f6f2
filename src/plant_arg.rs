//! Resolves the `--aircraft`, `--plant`, `--lpv` and `--gains` options of a flight (scenario,
//! batch, sitl) into the aircraft, its gains and, for the LPV plant, the LPV model.

use crate::cli::PlantArgs;
use crate::{aircraft_arg, lpv};
use anyhow::{Context, Result};
use autopilot::gains::GainSchedule;
use compound_sitl::flight::PlantKind;
use sim::aircraft::{Aircraft, BUILTIN};
use sim::lpv::LpvModel;
use std::path::Path;

/// What a flight is built from.
#[derive(Debug, Clone)]
pub struct Resolved {
    pub aircraft: Aircraft,
    pub gains: GainSchedule,
    /// The LPV model when the LPV plant flies.
    pub lpv: Option<LpvModel>,
}

/// The aircraft name or file: the command line's, else `fallback` (a scenario's), else the
/// built-in default.
pub fn aircraft_name(plant: &PlantArgs, fallback: Option<&str>) -> String {
    plant
        .aircraft
        .clone()
        .or_else(|| fallback.map(str::to_string))
        .unwrap_or_else(|| BUILTIN[0].0.to_string())
}

/// The SCAS gains of an aircraft (built-in name or file): from a gains file, else its
/// built-in gains.
pub fn gains(aircraft_name: &str, file: Option<&Path>) -> Result<GainSchedule> {
    match file {
        Some(f) => {
            let text =
                std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
            GainSchedule::from_toml_str(&text)
                .with_context(|| format!("gains file {}", f.display()))
        }
        None => GainSchedule::builtin(aircraft_name).with_context(|| {
            format!(
                "no built-in gains for {aircraft_name}: pass --gains FILE (made by `design-gains`)"
            )
        }),
    }
}

/// Loads the aircraft, the gains (`--gains` or the aircraft's built-in ones) and the LPV model
/// (`--lpv` or built on the default grid) when the plant — the command line's, else
/// `default_kind` — is the LPV one.
pub fn resolve(
    plant: &PlantArgs,
    fallback: Option<&str>,
    default_kind: PlantKind,
) -> Result<Resolved> {
    let name = aircraft_name(plant, fallback);
    let aircraft = aircraft_arg::load(&name)?;
    let gains = gains(&name, plant.gains.as_deref())?;
    let lpv = match plant.plant.unwrap_or(default_kind) {
        PlantKind::Nonlinear => None,
        PlantKind::Lpv => Some(lpv::plant_for(&name, plant.lpv.as_deref())?.model),
    };
    Ok(Resolved {
        aircraft,
        gains,
        lpv,
    })
}
