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

/// `a` brought into (−π, π] by at most one turn, as [`wrap_pi`] does for any angle within
/// (−3π, 3π), and without a branch or a library call, so that a loop over an array of angles
/// runs in vector lanes (the blade-element kernel's angles of attack: blade pitch and twist
/// added to an `atan2`). An angle farther out, or NaN, stays outside (−π, π]: the caller
/// checks and wraps it with [`wrap_pi`].
#[inline(always)]
pub fn wrap_pi_one_turn(a: f64) -> f64 {
    if a > PI {
        a - 2.0 * PI
    } else if a <= -PI {
        a + 2.0 * PI
    } else {
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_turn_is_the_full_wrap_within_three_half_turns_either_side() {
        for i in -30_000..=30_000 {
            let a = 3.0 * PI * f64::from(i) / 30_001.0;
            assert_eq!(wrap_pi_one_turn(a).to_bits(), wrap_pi(a).to_bits(), "{a}");
        }
        for a in [PI, -PI, PI.next_up(), (-PI).next_down(), 0.0] {
            assert_eq!(wrap_pi_one_turn(a).to_bits(), wrap_pi(a).to_bits(), "{a}");
        }
        // Farther out, or NaN: left outside for the caller to see.
        assert!(wrap_pi_one_turn(3.5 * PI) > PI);
        assert!(wrap_pi_one_turn(f64::NAN).is_nan());
    }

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
