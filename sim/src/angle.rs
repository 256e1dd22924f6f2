//! Angles: the one wrapping of an angle into (−π, π] that every crate uses (headings, errors,
//! angles of attack over the full circle).

use std::f64::consts::PI;

/// `a` wrapped into (−π, π] (rad). Angles already inside are returned as they are, so the
/// common case costs two comparisons.
#[inline]
pub fn wrap_pi(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let w = a - 2.0 * PI * (a / (2.0 * PI)).round();
    if w <= -PI { w + 2.0 * PI } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_into_the_half_open_interval() {
        assert!((wrap_pi(3.0 * PI) - PI).abs() < 1e-12);
        assert_eq!(wrap_pi(-PI), PI);
        assert_eq!(wrap_pi(PI), PI);
        assert_eq!(wrap_pi(0.5), 0.5);
        assert!((wrap_pi(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-12);
        assert!((wrap_pi(370f64.to_radians()) - 10f64.to_radians()).abs() < 1e-12);
        for k in -5..=5 {
            let w = wrap_pi(0.3 + 2.0 * PI * f64::from(k));
            assert!((w - 0.3).abs() < 1e-12, "{k}: {w}");
        }
    }
}
