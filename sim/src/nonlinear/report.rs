//! What the nonlinear plant's derivative computed on the way, per component (rotors,
//! propellers, surfaces, fuselage, gear, drivetrain): the `loads` command's output, the trim's
//! mean over a revolution and the logs.

use crate::loads::Loads;

/// Everything the derivative computed on the way, for the `loads` command and logs.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct Report {
    pub airspeed_m_s: f64,
    pub density_kg_m3: f64,
    /// Sum of all aerodynamic, ground and blade-inertial loads (gravity excluded): with gravity
    /// and the body's own inertia it accounts for the body accelerations.
    pub total: LoadsReport,
    pub rotors: Vec<RotorReport>,
    pub propellers: Vec<PropellerReport>,
    pub surfaces: Vec<SurfaceReport>,
    pub fuselage: ComponentReport,
    pub gear: GearReport,
    pub drivetrain: DrivetrainReport,
    /// Body accelerations: u̇, v̇, ẇ (m/s²) and ṗ, q̇, ṙ (rad/s²).
    pub vel_dot_body_m_s2: [f64; 3],
    pub omega_dot_body_rad_s2: [f64; 3],
    /// The coupled body–blade mass matrix the body accelerations were solved with, rows and
    /// columns [a_cg (body axes); ω̇]: kg on the translational diagonal, kg m² on the
    /// rotational one (airframe + rigid blades − the blades' flap freedom).
    pub mass_matrix_coupled: [[f64; 6]; 6],
}

#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
pub struct LoadsReport {
    pub force_body_n: [f64; 3],
    pub moment_body_n_m: [f64; 3],
}

impl From<Loads> for LoadsReport {
    fn from(l: Loads) -> Self {
        Self {
            force_body_n: [l.force_body.x, l.force_body.y, l.force_body.z],
            moment_body_n_m: [l.moment_body.x, l.moment_body.y, l.moment_body.z],
        }
    }
}

#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct RotorReport {
    pub name: String,
    pub thrust_n: f64,
    pub torque_n_m: f64,
    pub power_w: f64,
    pub rotor_speed_rad_s: f64,
    pub thrust_coefficient: f64,
    pub advance_ratio: f64,
    pub inflow: [f64; 3],
    /// β0, β1c, β1s (rad).
    pub flapping_rad: [f64; 3],
    pub aero: LoadsReport,
    /// Inertial reaction of the blades' motion relative to the body (flap accelerations
    /// included).
    pub inertial: LoadsReport,
}

#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct PropellerReport {
    pub name: String,
    pub pitch_rad: f64,
    pub thrust_n: f64,
    pub torque_n_m: f64,
    pub power_w: f64,
    pub speed_rad_s: f64,
    pub loads: LoadsReport,
}

#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct SurfaceReport {
    pub name: String,
    pub lift_n: f64,
    pub alpha_rad: f64,
    pub clamped: bool,
    pub loads: LoadsReport,
}

#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct ComponentReport {
    pub loads: LoadsReport,
    pub alpha_rad: f64,
    pub beta_rad: f64,
    pub download_n: f64,
    pub clamped: bool,
}

#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct GearReport {
    pub loads: LoadsReport,
    pub legs_in_contact: usize,
    pub normal_force_n: f64,
    pub max_compression_m: f64,
}

#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct DrivetrainReport {
    pub rotor_speed_rad_s: f64,
    pub reference_rad_s: f64,
    /// Aerodynamic load torque referred to the main-rotor shaft (N m).
    pub load_torque_n_m: f64,
    pub engine_torque_n_m: f64,
    pub engine_power_w: f64,
    pub power_limited: bool,
}

/// Shares of the vertical (body −z) force carried by the rotors and by the lifting surfaces.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LiftShares {
    pub rotors: f64,
    pub surfaces: f64,
}

impl Report {
    /// The mean of reports of one aircraft (e.g. over a revolution): numbers averaged (a NaN
    /// stays NaN), flags OR-ed, counts and names from the first ([`crate::mean`]); the
    /// default report for none.
    pub fn mean(reports: &[Report]) -> Report {
        crate::mean::mean(reports).unwrap_or_default()
    }

    /// How the lift is shared between rotors and surfaces.
    pub fn lift_shares(&self) -> LiftShares {
        let rotors: f64 = self.rotors.iter().map(|r| -r.aero.force_body_n[2]).sum();
        let surfaces: f64 = self.surfaces.iter().map(|s| -s.loads.force_body_n[2]).sum();
        let total = rotors + surfaces;
        if total == 0.0 {
            LiftShares {
                rotors: 0.0,
                surfaces: 0.0,
            }
        } else {
            LiftShares {
                rotors: rotors / total,
                surfaces: surfaces / total,
            }
        }
    }

    /// Total shaft power of all rotors and propellers (W).
    pub fn shaft_power_w(&self) -> f64 {
        self.rotors.iter().map(|r| r.power_w).sum::<f64>()
            + self.propellers.iter().map(|p| p.power_w).sum::<f64>()
    }
}

crate::impl_mean!(Report {
    airspeed_m_s,
    density_kg_m3,
    total,
    rotors,
    propellers,
    surfaces,
    fuselage,
    gear,
    drivetrain,
    vel_dot_body_m_s2,
    omega_dot_body_rad_s2,
    mass_matrix_coupled,
});
crate::impl_mean!(LoadsReport {
    force_body_n,
    moment_body_n_m,
});
crate::impl_mean!(RotorReport {
    name,
    thrust_n,
    torque_n_m,
    power_w,
    rotor_speed_rad_s,
    thrust_coefficient,
    advance_ratio,
    inflow,
    flapping_rad,
    aero,
    inertial,
});
crate::impl_mean!(PropellerReport {
    name,
    pitch_rad,
    thrust_n,
    torque_n_m,
    power_w,
    speed_rad_s,
    loads,
});
crate::impl_mean!(SurfaceReport {
    name,
    lift_n,
    alpha_rad,
    clamped,
    loads,
});
crate::impl_mean!(ComponentReport {
    loads,
    alpha_rad,
    beta_rad,
    download_n,
    clamped,
});
crate::impl_mean!(GearReport {
    loads,
    legs_in_contact,
    normal_force_n,
    max_compression_m,
});
crate::impl_mean!(DrivetrainReport {
    rotor_speed_rad_s,
    reference_rad_s,
    load_torque_n_m,
    engine_torque_n_m,
    engine_power_w,
    power_limited,
});
