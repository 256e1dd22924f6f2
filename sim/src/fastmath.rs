//! A fast, accurate `atan2` for the blade-element inner loops (≈ 10⁵ calls per simulated
//! second; the C library's version was a quarter of the plant's cost).
//!
//! Method: octant reduction to t = min(|x|,|y|)/max(|x|,|y|) ∈ [0, 1]; for t > tan(15°) the
//! identity atan t = π/6 + atan((√3 t − 1)/(√3 + t)) brings the argument within ±tan(15°),
//! where the odd Taylor series to t¹¹ has a truncation error below t¹³/13 ≈ 3·10⁻⁹ rad. The
//! result is continuous (the branch switch differs by less than the truncation error) and
//! smooth inside each octant, so finite-difference Jacobians of the plant are unaffected.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_6, PI};

const TAN_15_DEG: f64 = 0.267_949_192_431_122_7;
const SQRT_3: f64 = 1.732_050_807_568_877_2;

/// atan(t) for t ∈ [0, 1]. Branch-free (both reductions are selected, not jumped to), so
/// the blade-element loops that call it run in vector lanes.
#[inline(always)]
fn atan_unit(t: f64) -> f64 {
    let reduce = t > TAN_15_DEG;
    let offset = if reduce { FRAC_PI_6 } else { 0.0 };
    let num = if reduce { SQRT_3 * t - 1.0 } else { t };
    let den = if reduce { SQRT_3 + t } else { 1.0 };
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
    let r = atan_unit(ax.min(ay) / mx);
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

#[cfg(test)]
mod tests {
    use super::*;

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
        let below = atan_unit(t * (1.0 - 1e-12));
        let above = atan_unit(t * (1.0 + 1e-12));
        assert!((above - below).abs() < 1e-8);
    }
}
