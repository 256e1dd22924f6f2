//! A fast, accurate `atan2` for the blade-element inner loops (≈ 10⁵ calls per simulated
//! second; the C library's version was a quarter of the plant's cost), and the sine and cosine
//! of a small angle (a blade's flap, five of them every evaluation).
//!
//! Method: octant reduction to t = min(|x|,|y|)/max(|x|,|y|) ∈ [0, 1]; for t > tan(15°) the
//! identity atan t = π/6 + atan((√3 t − 1)/(√3 + t)) brings the argument within ±tan(15°),
//! where the odd Taylor series to t¹¹ has a truncation error below t¹³/13 ≈ 3·10⁻⁹ rad. The
//! result is continuous (the branch switch differs by less than the truncation error) and
//! smooth inside each octant, so finite-difference Jacobians of the plant are unaffected.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_6, PI};

const TAN_15_DEG: f64 = 0.267_949_192_431_122_7;
const SQRT_3: f64 = 1.732_050_807_568_877_2;

/// atan(n/d) for 0 ≤ n ≤ d, d > 0. Branch-free (both reductions are selected, not jumped to),
/// so the blade-element loops that call it run in vector lanes; one division, the reduction's
/// (√3 t − 1)/(√3 + t) with t = n/d written as (√3 n − d)/(√3 d + n).
#[inline(always)]
fn atan_unit(n: f64, d: f64) -> f64 {
    let reduce = n > TAN_15_DEG * d;
    let offset = if reduce { FRAC_PI_6 } else { 0.0 };
    let num = if reduce { SQRT_3 * n - d } else { n };
    let den = if reduce { SQRT_3 * d + n } else { d };
    let u = num / den;
    let u2 = u * u;
    let series = u
        * (1.0
            + u2 * (-1.0 / 3.0
                + u2 * (1.0 / 5.0 + u2 * (-1.0 / 7.0 + u2 * (1.0 / 9.0 + u2 * (-1.0 / 11.0))))));
    offset + series
}

/// The angle of the point (x, y) in (−π, π], as `f64::atan2(y, x)`, to within 10⁻⁸ rad.
/// Returns 0 at the origin and NaN for NaN input. Branch-free, as [`atan_unit`].
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    let ax = x.abs();
    let ay = y.abs();
    let mx = ax.max(ay);
    let r = atan_unit(ax.min(ay), mx);
    let r = if ay > ax { FRAC_PI_2 - r } else { r };
    let r = if x < 0.0 { PI - r } else { r };
    let r = if y < 0.0 { -r } else { r };
    let r = if y.is_nan() || x.is_nan() {
        f64::NAN
    } else {
        r
    };
    if mx == 0.0 { 0.0 } else { r }
}

/// Largest |x| (rad) that [`sin_cos_small`] works out by its series.
pub const SMALL_ANGLE_RAD: f64 = 0.5;

/// (sin x, cos x) as `f64::sin_cos`: for |x| ≤ [`SMALL_ANGLE_RAD`] by their Taylor series to
/// x¹³ and x¹⁴, whose first terms left out (x¹⁵/15! ≤ 2.3·10⁻¹⁷, x¹⁶/16! ≤ 7·10⁻¹⁹) are below
/// the rounding of the result, so it agrees with the library to within a few units in the
/// last place; beyond, the library's. A blade's flap angle stays well inside, and the
/// library's sine and cosine (which save and restore the rounding mode at every call) took
/// three times as long.
#[inline]
pub fn sin_cos_small(x: f64) -> (f64, f64) {
    if x.abs() > SMALL_ANGLE_RAD || x.is_nan() {
        return x.sin_cos();
    }
    let x2 = x * x;
    // sin x = x (1 − x²/3! (1 − x²/(4·5) (1 − x²/(6·7) (…)))), cos x likewise from 1.
    let sin = x
        * (1.0
            + x2 * (-1.0 / 6.0
                + x2 * (1.0 / 120.0
                    + x2 * (-1.0 / 5040.0
                        + x2 * (1.0 / 362_880.0
                            + x2 * (-1.0 / 39_916_800.0 + x2 * (1.0 / 6_227_020_800.0)))))));
    let cos = 1.0
        + x2 * (-0.5
            + x2 * (1.0 / 24.0
                + x2 * (-1.0 / 720.0
                    + x2 * (1.0 / 40_320.0
                        + x2 * (-1.0 / 3_628_800.0
                            + x2 * (1.0 / 479_001_600.0 + x2 * (-1.0 / 87_178_291_200.0)))))));
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_angle_sine_and_cosine_are_the_library_s() {
        let mut worst: f64 = 0.0;
        for i in -20_000..=20_000 {
            let x = SMALL_ANGLE_RAD * i as f64 / 20_000.0;
            let ((s, c), (ls, lc)) = (sin_cos_small(x), x.sin_cos());
            worst = worst.max((s - ls).abs()).max((c - lc).abs());
        }
        assert!(worst < 4.0 * f64::EPSILON, "max error {worst}");
        // Beyond the series' range, and for NaN, the library itself.
        for x in [0.5000001, -2.0, 7.0, 1e6] {
            assert_eq!(sin_cos_small(x), x.sin_cos());
        }
        let (s, c) = sin_cos_small(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        assert_eq!(sin_cos_small(0.0), (0.0, 1.0));
    }

    #[test]
    fn matches_the_library_atan2_everywhere() {
        let mut worst: f64 = 0.0;
        for i in 0..20_000 {
            let a = -PI + 2.0 * PI * (i as f64 + 0.37) / 20_000.0;
            for r in [1e-6, 0.3, 1.0, 250.0] {
                let (y, x) = (r * a.sin(), r * a.cos());
                worst = worst.max((atan2(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 1e-8, "max error {worst}");
        assert_eq!(atan2(0.0, 0.0), 0.0);
        assert!(atan2(f64::NAN, 1.0).is_nan());
        assert!((atan2(0.0, -1.0) - PI).abs() < 1e-12);
        assert!((atan2(1.0, 0.0) - FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn continuous_at_the_branch_switch() {
        let t = TAN_15_DEG;
        let below = atan_unit(t * (1.0 - 1e-12), 1.0);
        let above = atan_unit(t * (1.0 + 1e-12), 1.0);
        assert!((above - below).abs() < 1e-8);
    }
}
