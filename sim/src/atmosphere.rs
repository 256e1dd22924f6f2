//! The International Standard Atmosphere (ISA): density, pressure, temperature and speed of
//! sound at an altitude, optionally on a non-standard day (ISA + ΔT).
//!
//! Sources: ISO 2533:1975 *Standard Atmosphere* and ICAO Doc 7488 (*Manual of the ICAO Standard
//! Atmosphere*), from which the constants below are taken. Two layers are modelled:
//!
//! - troposphere, 0…11 km: T = T0 − L·h, p = p0·(T/T0)^(g0/(L·R));
//! - tropopause (isothermal), 11…20 km: T = T11, p = p11·exp(−g0·(h − 11 km)/(R·T11)).
//!
//! Density follows from the ideal-gas law ρ = p/(R·T) and the speed of sound from
//! a = √(γ·R·T). The layers are defined in geopotential altitude H, which is what [`isa`] takes;
//! it is clamped to −1000…20 000 m: the troposphere formula is continued down to −1000 m, and
//! above 20 000 m the 20 000 m values are returned. A geometric height z converts with
//! [`geopotential_altitude_m`], H = r0·z/(r0 + z) (ISO 2533); the two differ by 4 m at 5 km and
//! 19 m at 11 km, so tables listed by geometric height differ slightly from tables listed by
//! geopotential altitude (e.g. 54 048 Pa at z = 5000 m but 54 020 Pa at H = 5000 m).
//!
//! A non-standard day ISA + ΔT keeps the standard pressure profile p(h) and shifts the
//! temperature by ΔT at every altitude (the usual convention of performance charts), so density
//! and speed of sound change with ΔT and pressure does not.

/// Sea-level standard temperature T0 (K), ISO 2533.
pub const SEA_LEVEL_TEMPERATURE_K: f64 = 288.15;
/// Sea-level standard pressure p0 (Pa), ISO 2533.
pub const SEA_LEVEL_PRESSURE_PA: f64 = 101_325.0;
/// Standard acceleration of gravity g0 (m/s²), ISO 2533 / CGPM 1901.
pub const G0_M_S2: f64 = 9.806_65;
/// Specific gas constant of dry air R (J/(kg K)), ISO 2533.
pub const GAS_CONSTANT_J_KG_K: f64 = 287.052_87;
/// Ratio of specific heats of air γ, ISO 2533.
pub const HEAT_CAPACITY_RATIO: f64 = 1.4;
/// Temperature lapse rate L of the troposphere (K/m), ISO 2533.
pub const LAPSE_RATE_K_PER_M: f64 = 0.0065;
/// Altitude of the tropopause (m), ISO 2533.
pub const TROPOPAUSE_ALTITUDE_M: f64 = 11_000.0;
/// Nominal Earth radius r0 of the geopotential conversion (m), ISO 2533.
pub const EARTH_RADIUS_M: f64 = 6_356_766.0;
/// Lowest altitude modelled (m); lower altitudes are clamped to it.
pub const MIN_ALTITUDE_M: f64 = -1_000.0;
/// Highest altitude modelled, the top of the isothermal layer (m); higher altitudes are clamped.
pub const MAX_ALTITUDE_M: f64 = 20_000.0;

/// The state of the air at one altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Atmosphere {
    /// Air density ρ (kg/m³).
    pub density_kg_m3: f64,
    /// Static pressure p (Pa).
    pub pressure_pa: f64,
    /// Static temperature T (K), including the day's offset.
    pub temperature_k: f64,
    /// Speed of sound a (m/s).
    pub sound_speed_m_s: f64,
}

/// Geopotential altitude H (m) of a geometric height `geometric_altitude_m` above mean sea level.
pub fn geopotential_altitude_m(geometric_altitude_m: f64) -> f64 {
    EARTH_RADIUS_M * geometric_altitude_m / (EARTH_RADIUS_M + geometric_altitude_m)
}

/// The ISA at geopotential altitude `altitude_m` (clamped to −1000…20 000 m) on a day
/// `temperature_offset_k` warmer than standard (ISA + ΔT: same pressure, temperature shifted by
/// ΔT).
pub fn isa(altitude_m: f64, temperature_offset_k: f64) -> Atmosphere {
    // A NaN altitude gives a NaN atmosphere, so that a broken state shows.
    let h = altitude_m.clamp(MIN_ALTITUDE_M, MAX_ALTITUDE_M);
    let exponent = G0_M_S2 / (LAPSE_RATE_K_PER_M * GAS_CONSTANT_J_KG_K);
    let tropo = |h: f64| {
        let t = SEA_LEVEL_TEMPERATURE_K - LAPSE_RATE_K_PER_M * h;
        (
            t,
            SEA_LEVEL_PRESSURE_PA * (t / SEA_LEVEL_TEMPERATURE_K).powf(exponent),
        )
    };
    let (t_std, pressure_pa) = if h <= TROPOPAUSE_ALTITUDE_M {
        tropo(h)
    } else {
        let (t11, p11) = tropo(TROPOPAUSE_ALTITUDE_M);
        (
            t11,
            p11 * (-G0_M_S2 * (h - TROPOPAUSE_ALTITUDE_M) / (GAS_CONSTANT_J_KG_K * t11)).exp(),
        )
    };
    let temperature_k = t_std + temperature_offset_k;
    Atmosphere {
        density_kg_m3: pressure_pa / (GAS_CONSTANT_J_KG_K * temperature_k),
        pressure_pa,
        temperature_k,
        sound_speed_m_s: (HEAT_CAPACITY_RATIO * GAS_CONSTANT_J_KG_K * temperature_k).sqrt(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// `isa(h)` against an ISA table row: density (kg/m³), pressure (Pa) and temperature (K),
    /// each as (table value, relative tolerance).
    fn matches_table(h: f64, density: (f64, f64), pressure: (f64, f64), temperature: (f64, f64)) {
        let a = isa(h, 0.0);
        assert_relative_eq!(a.density_kg_m3, density.0, max_relative = density.1);
        assert_relative_eq!(a.pressure_pa, pressure.0, max_relative = pressure.1);
        assert_relative_eq!(a.temperature_k, temperature.0, max_relative = temperature.1);
    }

    #[test]
    fn sea_level_matches_the_isa_table() {
        matches_table(0.0, (1.225, 1e-4), (101_325.0, 1e-9), (288.15, 1e-9));
        assert_relative_eq!(isa(0.0, 0.0).sound_speed_m_s, 340.29, max_relative = 1e-4);
    }

    #[test]
    fn five_km_matches_the_isa_tables_by_geopotential_and_geometric_altitude() {
        // Table by geopotential altitude, H = 5000 m.
        matches_table(5_000.0, (0.7361, 2e-4), (54_020.0, 1e-4), (255.65, 1e-9));
        // Table by geometric height, z = 5000 m (H = 4996.07 m).
        let h = geopotential_altitude_m(5_000.0);
        assert_relative_eq!(h, 4_996.07, max_relative = 1e-6);
        matches_table(h, (0.7364, 2e-4), (54_048.0, 1e-4), (255.68, 1e-4));
    }

    #[test]
    fn tropopause_and_isothermal_layer_match_the_isa_table() {
        matches_table(11_000.0, (0.3639, 2e-4), (22_632.0, 1e-4), (216.65, 1e-9));
        // ISA table at 20 km: 5474.9 Pa, 0.08803 kg/m³, still 216.65 K.
        matches_table(20_000.0, (0.088_03, 5e-4), (5_474.9, 2e-4), (216.65, 1e-9));
    }

    #[test]
    fn altitude_is_clamped_to_the_modelled_range() {
        assert_eq!(isa(30_000.0, 0.0), isa(MAX_ALTITUDE_M, 0.0));
        assert_eq!(isa(-5_000.0, 0.0), isa(MIN_ALTITUDE_M, 0.0));
        assert!(isa(-1_000.0, 0.0).density_kg_m3 > isa(0.0, 0.0).density_kg_m3);
        assert!(isa(f64::NAN, 0.0).density_kg_m3.is_nan());
    }

    #[test]
    fn temperature_offset_keeps_pressure_and_lowers_density() {
        let std = isa(1_000.0, 0.0);
        let hot = isa(1_000.0, 20.0);
        assert_relative_eq!(hot.pressure_pa, std.pressure_pa, max_relative = 1e-12);
        assert_relative_eq!(
            hot.temperature_k,
            std.temperature_k + 20.0,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            hot.density_kg_m3,
            std.density_kg_m3 * std.temperature_k / hot.temperature_k,
            max_relative = 1e-12
        );
        assert!(hot.sound_speed_m_s > std.sound_speed_m_s);
    }
}
