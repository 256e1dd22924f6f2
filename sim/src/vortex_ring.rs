//! Inflow where momentum theory alone fails: descent through the vortex-ring and turbulent-wake
//! states, shared by the main rotor's Pitt–Peters inflow and the propellers' and tail rotors'
//! uniform inflow, and the main rotor's ground effect.
//!
//! # Vortex ring
//! With x = sgn(CT)·μz/λh (axial speed over the hover induced velocity, negative in descent),
//! λh = √(|CT|/2) and the edgewise ratio m = μ/λh, the mass-flow parameter of the uniform
//! inflow equation (steady state CT = 2 λ V_T) becomes
//!
//! V_T = √(μ² + (1 − w)(μz + λ)² + w (λh / g(x))²),
//!
//! so that at w = 1 the steady axial inflow is exactly λ = g(x) λh and at w = 0 it is Glauert's
//! momentum theory. The curve g is:
//!
//! - on −1.8 ≤ x ≤ 0, Leishman's empirical fit to measured induced velocities (Leishman,
//!   *Principles of Helicopter Aerodynamics*, 2nd ed., §2.14), vi/vh = κ + k1 x + k2 x² +
//!   k3 x³ + k4 x⁴, κ = 1.15, k1 = −1.125, k2 = −1.372, k3 = −1.718, k4 = −0.655 (defined on
//!   −2 ≤ x ≤ 0). Its κ = 1.15 contains non-ideal losses that the blade-element models produce
//!   themselves; the fit is therefore shifted by a correction linear in x that makes it 1 at
//!   x = 0 and x = −2, the ideal hover and windmill-brake values;
//! - on x ≤ −2.2, the windmill-brake branch of momentum theory, vi/vh = −x/2 − √(x²/4 − 1);
//! - between them, the cubic Hermite interpolant of the two ends' values and slopes (the
//!   branch's slope is infinite at x = −2, so the fit cannot meet it there with a continuous
//!   slope; the bridge is monotone and joins both with continuous value and slope).
//!
//! The weight w = wx(x)·wm(m) switches the correction on only in a real descent and at low
//! edgewise speed, with continuous slope: wx rises from 0 at x = −0.2 to 1 at x = −0.6 and wm
//! falls from 1 at m = 0 to 0 at m = 0.95, both along the smoothstep 3s² − 2s³. −0.2 vh is the
//! descent rate above which Johnson's vortex-ring model leaves momentum theory unchanged, and
//! 0.95 vh the edgewise speed beyond which it has no vortex-ring state (Johnson, *Model for
//! Vortex Ring State Influence on Rotorcraft Flight Dynamics*, NASA/TP-2005-213477, 2005); the
//! end of the ramp at −0.6 is an estimate. At and near hover, in climb and in edgewise flight
//! the inflow is therefore momentum theory, smooth through V⊥ = 0.
//!
//! # Ground effect
//! Cheeseman & Bennett (ARC R&M 3021, 1955), by the method of images: at constant thrust the
//! induced velocity at the disc is reduced by the factor k = 1 − (R/4z)²/(1 + (μ/λ0)²), z the
//! hub height above the ground (in hover T/T∞ = 1/k at constant power). The factor is held at
//! its z = R/2 value closer to the ground, below which the image solution departs from
//! measurements (Leishman, §5.11).

/// Closest hub height to the ground, in rotor radii, at which the image solution is used.
const GROUND_HEIGHT_FLOOR_RADII: f64 = 0.5;

/// Leishman's empirical vortex-ring fit vi/vh = Σ k_n x^n, x = Vc/vh in [−2, 0].
pub const VRS_FIT: [f64; 5] = [1.15, -1.125, -1.372, -1.718, -0.655];
/// x = Vc/vh above which the inflow is momentum theory (the correction's weight is zero).
pub const VRS_ONSET: f64 = -0.2;
/// x below which the correction has its full weight (in axial flow).
pub const VRS_FULL: f64 = -0.6;
/// Edgewise speed over vh at which the correction's weight has fallen to zero.
pub const VRS_EDGEWISE_END: f64 = 0.95;
/// The fit is used down to this x ...
pub const VRS_FIT_END: f64 = -1.8;
/// ... and the windmill-brake branch of momentum theory from this x down.
pub const VRS_WINDMILL_START: f64 = -2.2;

/// 3s² − 2s³ of s clamped to [0, 1]: 0 → 1 with zero slope at both ends.
pub fn smoothstep(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// Weight of the empirical curve in the mass flow at x = Vc/vh and edgewise speed
/// `edgewise` = V∥/vh: zero above [`VRS_ONSET`] and beyond [`VRS_EDGEWISE_END`], with
/// continuous slope everywhere (see the module docs).
pub fn vortex_ring_weight(x: f64, edgewise: f64) -> f64 {
    let axial = smoothstep((VRS_ONSET - x) / (VRS_ONSET - VRS_FULL));
    axial * (1.0 - smoothstep(edgewise / VRS_EDGEWISE_END))
}

/// Leishman's fit shifted linearly to 1 at x = 0 and x = −2, with its slope.
pub fn shifted_fit(x: f64) -> (f64, f64) {
    let fit = |x: f64| VRS_FIT.iter().rev().fold(0.0, |acc, &k| acc * x + k);
    let slope = VRS_FIT
        .iter()
        .enumerate()
        .skip(1)
        .rev()
        .fold(0.0, |acc, (n, &k)| acc * x + n as f64 * k);
    let end0 = fit(0.0) - 1.0;
    let end2 = fit(-2.0) - 1.0;
    (
        fit(x) - (end0 + (end2 - end0) * (-0.5 * x)),
        slope + 0.5 * (end2 - end0),
    )
}

/// The windmill-brake branch of momentum theory vi/vh = −x/2 − √(x²/4 − 1) (x ≤ −2), written
/// as the reciprocal of the other root so that it does not cancel at large |x|, with its slope.
pub fn windmill_branch(x: f64) -> (f64, f64) {
    let root = (0.25 * x * x - 1.0).max(0.0).sqrt();
    let v = 1.0 / (-0.5 * x + root);
    (v, -0.5 - 0.25 * x / root)
}

/// The empirical steady inflow vi/vh at x = Vc/vh ≤ 0 in axial flow: the shifted fit, a cubic
/// Hermite bridge, then the windmill-brake branch (see the module docs).
pub fn vortex_ring_ratio(x: f64) -> f64 {
    if x >= VRS_FIT_END {
        return shifted_fit(x).0;
    }
    if x <= VRS_WINDMILL_START {
        return windmill_branch(x).0;
    }
    let (y0, d0) = windmill_branch(VRS_WINDMILL_START);
    let (y1, d1) = shifted_fit(VRS_FIT_END);
    let l = VRS_FIT_END - VRS_WINDMILL_START;
    let t = (x - VRS_WINDMILL_START) / l;
    let (t2, t3) = (t * t, t * t * t);
    (2.0 * t3 - 3.0 * t2 + 1.0) * y0
        + (t3 - 2.0 * t2 + t) * l * d0
        + (-2.0 * t3 + 3.0 * t2) * y1
        + (t3 - t2) * l * d1
}

/// The mass-flow parameter V_T of a uniform inflow λ (positive through the disc along the
/// thrust) at thrust coefficient `ct`, in-plane free stream squared `mu2` and axial free stream
/// `mu_z` (positive through the disc in the thrust's sense), all over the tip speed: Glauert's
/// √(μ² + (μz + λ)²), with the vortex-ring correction of the module docs in descent. Unfloored.
pub fn mass_flow(ct: f64, mu2: f64, mu_z: f64, inflow: f64) -> f64 {
    let momentum_axial = mu_z + inflow;
    let mut axial2 = momentum_axial * momentum_axial;
    let lambda_h = (0.5 * ct.abs()).sqrt();
    if lambda_h > 1e-9 {
        let x = ct.signum() * mu_z / lambda_h;
        let w = vortex_ring_weight(x, mu2.sqrt() / lambda_h);
        if w > 0.0 {
            let empirical = lambda_h / vortex_ring_ratio(x);
            axial2 = (1.0 - w) * axial2 + w * empirical * empirical;
        }
    }
    (mu2 + axial2).sqrt()
}

/// Cheeseman–Bennett ground-effect factor on the induced velocity at the disc, for a hub
/// `height_m` above the ground (along the vertical), rotor radius `radius_m`, and the ratio of
/// in-plane free stream to mean induced velocity `edgewise_ratio` (μ/λ0). 1 far from the ground.
pub fn ground_effect_factor(height_m: f64, radius_m: f64, edgewise_ratio: f64) -> f64 {
    if !(height_m.is_finite() && radius_m > 0.0) {
        return 1.0;
    }
    let z = height_m.max(GROUND_HEIGHT_FLOOR_RADII * radius_m);
    let image = (radius_m / (4.0 * z)).powi(2);
    1.0 - image / (1.0 + edgewise_ratio * edgewise_ratio)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn ground_effect_follows_cheeseman_and_bennett() {
        // Their hover curve T/T∞ = 1/(1 − (R/4z)²) at constant power: 1.333 at z/R = 0.5,
        // 1.067 at 1, 1.016 at 2.
        for (z_over_r, thrust_ratio) in [(0.5, 4.0 / 3.0), (1.0, 16.0 / 15.0), (2.0, 64.0 / 63.0)] {
            let k = ground_effect_factor(z_over_r * 6.0, 6.0, 0.0);
            assert_relative_eq!(1.0 / k, thrust_ratio, epsilon = 1e-12);
        }
        // Held at its z = R/2 value closer in; gone far away and at high speed.
        assert_eq!(
            ground_effect_factor(1.0, 6.0, 0.0),
            ground_effect_factor(3.0, 6.0, 0.0)
        );
        assert_eq!(ground_effect_factor(f64::INFINITY, 6.0, 0.0), 1.0);
        assert!(1.0 - ground_effect_factor(3.0, 6.0, 10.0) < 0.01 * 0.25);
    }
}
