//! The point models either side of hover: the quasi-static 6-DOF models at −1, 0 and +1 m/s
//! vary smoothly in the derivatives the tail rotor and the propellers carry (yaw damping Nr,
//! Nv, Yv). A slope kink in the anti-torque rotor's inflow at zero axial speed made the central
//! differences at hover average two one-sided models, so that hover Nr differed from its
//! neighbours ±1 m/s away by far more than they differ from each other.

use sim::aircraft::Aircraft;
use sim::linearize::{self, LinearModel, LinearizeOptions};
use sim::nonlinear::NonlinearPlant;
use sim::trim::{self, TrimCondition};

fn point_model(plant: &NonlinearPlant, speed_m_s: f64) -> LinearModel {
    let t = trim::trim(plant, &TrimCondition::level(speed_m_s), None)
        .unwrap_or_else(|e| panic!("trim at {speed_m_s} m/s: {e}"));
    linearize::linearize(plant, &t, &LinearizeOptions::default())
        .unwrap_or_else(|e| panic!("linearise at {speed_m_s} m/s: {e}"))
}

/// (row, column, name, largest change from hover at ±1 m/s) of the derivatives checked.
///
/// Nr and Nv are carried by the anti-torque rotor or propellers: 5 %. Yv also has the body's
/// and the fin's side force, ½ρ|V|·v·∂C/∂β, whose slope in v grows with |V|: Yv is V-shaped
/// in airspeed with or without any kink, 4–7 % at ±1 m/s on all three aircraft (the X3's, where
/// the propellers carry little of it, did not move with the inflow fix), so its bound is 8 %.
/// The inflow kink made all three 12–73 % (Lynx Nr −0.37 in hover against −0.56 and −0.52 at
/// ∓1 m/s, Bo105 −0.32 against −0.56 and −0.53, Yv 23–32 %).
const DERIVATIVES: [(&str, &str, &str, f64); 3] = [
    ("r_rad_s", "r_rad_s", "Nr", 0.05),
    ("r_rad_s", "v_m_s", "Nv", 0.05),
    ("v_m_s", "v_m_s", "Yv", 0.08),
];
fn check(name: &str) {
    let plant = NonlinearPlant::new(Aircraft::builtin(name).unwrap());
    let models = [-1.0, 0.0, 1.0].map(|v| point_model(&plant, v));
    for (row, col, label, bound) in DERIVATIVES {
        let [back, hover, fwd] = [0, 1, 2].map(|i| models[i].a_entry(row, col).unwrap());
        // Relative to the derivative, or to 1 % of its row's largest entry when it is smaller
        // than that (as `linearize`'s step check measures: a derivative that small is the
        // row's noise, e.g. the Lynx's Nv, 0.4 % of its Np).
        let r = models[1].state_names.iter().position(|n| n == row).unwrap();
        let row_scale = models[1]
            .a
            .row(r)
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        for (side, v) in [("-1 m/s", back), ("+1 m/s", fwd)] {
            let change = (v - hover).abs() / hover.abs().max(0.01 * row_scale);
            assert!(
                change <= bound,
                "{name} {label}: {hover} in hover, {v} at {side} ({:.1} %)",
                100.0 * change
            );
        }
    }
}

#[test]
fn lynx_yaw_derivatives_are_smooth_through_hover() {
    check("lynx");
}

#[test]
fn bo105_yaw_derivatives_are_smooth_through_hover() {
    check("bo105");
}

#[test]
fn x3_yaw_derivatives_are_smooth_through_hover() {
    check("x3");
}
