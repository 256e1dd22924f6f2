//! Where the main-rotor wake meets a body-fixed point: the induced velocity the wake adds to the
//! air there, for the wing, tail surfaces and fuselage that sit below and behind the rotor.
//!
//! Model (after the rigid skewed-cylinder wake of Heyson and Katzoff, NACA Report 1319, in the
//! simplified "inside or outside the wake" form used for interference in flight-dynamics
//! models; Padfield, *Helicopter Flight Dynamics*, ch. 3 (rotor-wake interference at the
//! empennage) and ch. 4B; Leishman, *Principles of Helicopter Aerodynamics*, ch. 2 and 10):
//!
//! - the wake is a cylinder of rotor radius R that leaves the disc and is swept back from the
//!   shaft by the wake skew angle χ (0 in hover, towards π/2 in fast flight). Its axis passes
//!   through the hub along the shaft-down direction leaning by χ towards the wake's downwind
//!   direction in the disc plane — the direction of the in-plane air velocity relative to the
//!   hub, so forward flight trails it aft, rearward flight forward and sideslip sideways;
//! - a point is inside the wake when its distance from the skewed axis, measured in the plane of
//!   the disc after projecting the point back along the skewed axis, is below R. The edge is
//!   smoothed by a raised cosine over ±0.15 R of distance from the wake's boundary surface,
//!   measured along the surface's normal, so that the loads of a surface the wake sweeps across
//!   stay continuous in χ and in the geometry. Across the skew (the wake's sides) that distance
//!   is the disc-plane one; along it, it is cos χ times the disc-plane one: at high skew the wake
//!   is a flat sheet trailing just below the disc, and what decides the wash of a tail under it
//!   is how far below the sheet it sits. (Measuring the band in the disc plane instead made a
//!   tail 1.2 m below the disc leave the wake within 1° of χ, about 1.5 m/s of airspeed, and the
//!   trim jump by 2.6° of cyclic there: an artefact of the edge model, not of the flow, whose
//!   induced velocity decays over a fraction of R from the wake's vortex sheet);
//! - only points downstream of the disc (below its plane) are washed. Both the points and the
//!   disc are fixed to the body, so a point never crosses the plane in flight and the cut-off
//!   at the plane introduces no discontinuity in time;
//! - inside the wake the air moves along the shaft, down through the disc, at
//!   `factor · induced_vel_m_s`. The caller chooses the factor for the point: about 1 at the
//!   disc, growing towards 2 in the fully developed far wake — the momentum-theory value, the
//!   slipstream having contracted to 1/√2 of the disc radius (Leishman ch. 2). The contraction
//!   itself is not modelled; the cylinder keeps radius R.
//!
//! A negative induced velocity (windmill state) is passed through: the air then moves up along
//! the shaft. [`Wash`] holds a wake with what every point shares worked out once; its
//! lookups are pure and allocation-free.

use crate::loads::Wake;
use nalgebra::Vector3;
use std::f64::consts::FRAC_PI_2;

/// Half-width of the smooth wake edge as a fraction of the rotor radius: full wash inside
/// (1 − 0.15) R, none outside (1 + 0.15) R.
pub const EDGE_HALF_WIDTH_FRACTION: f64 = 0.15;

/// Below this cosine between the skewed wake axis and the shaft (χ within about 0.06° of π/2)
/// the wake lies in the disc plane and reaches no point below it (the projected distance tends
/// to infinity, so the wash tends to zero continuously).
const MIN_AXIS_COSINE: f64 = 1e-3;

/// The rotor wake prepared for the points it washes: what every point shares (the unit
/// shaft-down vector, the skewed wake axis and its cosine to the shaft) worked out once, when
/// the wake is made, for the wing, the tail surfaces and the fuselage to share.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wash {
    wake: Wake,
    /// `None` when the wake reaches no point (no radius, no usable shaft or downwind
    /// direction, or skewed into the disc plane).
    frame: Option<Frame>,
}

/// The geometry of a wake that reaches points below its disc.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Frame {
    /// Unit shaft-down vector, body axes.
    down: Vector3<f64>,
    /// Unit wake axis, body axes: shaft-down leaning by χ towards the downwind direction.
    axis_body: Vector3<f64>,
    /// Cosine between the wake axis and the shaft.
    axis_cos: f64,
}

impl Wash {
    /// The wake `wake`, prepared.
    pub fn new(wake: Wake) -> Self {
        Self {
            wake,
            frame: Frame::of(&wake),
        }
    }

    /// How far a body-fixed point `point_body` (m from the CG) is inside the wake: 1 well
    /// inside, 0 outside, a raised cosine across the edge. See the module docs for the
    /// geometry.
    pub fn weight(&self, point_body: &Vector3<f64>) -> f64 {
        let Some(Frame {
            down,
            axis_body,
            axis_cos,
        }) = self.frame
        else {
            return 0.0;
        };
        let radius = self.wake.radius_m;
        let rel_body = point_body - self.wake.hub_body;
        let below_m = rel_body.dot(&down);
        if below_m.is_nan() || below_m <= 0.0 {
            return 0.0; // upstream of the disc (or on it), or a non-finite point
        }
        // Back along the wake axis to the disc plane; the distance there from the hub.
        let on_disc_body = rel_body - axis_body * (below_m / axis_cos);
        let dist_m = on_disc_body.norm();
        // The edge band is a distance from the wake's boundary surface, measured along the
        // surface's normal. Through the rim point in the direction e of the projection, the
        // boundary is spanned by the rim tangent t = down × e and the axis a; a disc-plane
        // offset (d − R) along e is (d − R)·e·n from it, e·n = (a·down)/|t × a| =
        // cos(a, down)/√(1 − (t·a)²): 1 across the skew (the sides), cos χ along it (the flat
        // upper and lower faces at high skew).
        let normal_factor = match on_disc_body.try_normalize(1e-9) {
            Some(e) => {
                let t_dot_a = down.cross(&e).dot(&axis_body);
                axis_cos / (1.0 - t_dot_a * t_dot_a).max(axis_cos * axis_cos).sqrt()
            }
            None => 1.0, // on the axis: deep inside whatever the factor
        };
        let from_edge_m = (dist_m - radius) * normal_factor;
        let half_width_m = EDGE_HALF_WIDTH_FRACTION * radius;
        if from_edge_m <= -half_width_m {
            1.0
        } else if from_edge_m >= half_width_m {
            0.0
        } else {
            0.5 * (1.0 + (FRAC_PI_2 * (from_edge_m + half_width_m) / half_width_m).cos())
        }
    }

    /// The velocity of the air the rotor wake adds at `point_body` (m from the CG), body axes
    /// (m/s): along the wake's shaft-down direction with magnitude
    /// `factor · induced_vel_m_s` inside the wake, zero outside it and above the disc. The
    /// point's velocity relative to the local air is its velocity relative to the
    /// undisturbed air **minus** this.
    pub fn velocity_body(&self, point_body: &Vector3<f64>, factor: f64) -> Vector3<f64> {
        if factor == 0.0 {
            return Vector3::zeros(); // a component outside the wake by design
        }
        let weight = self.weight(point_body);
        match self.frame {
            // A positive weight implies a frame.
            Some(f) if weight != 0.0 => f.down * (weight * factor * self.wake.induced_vel_m_s),
            _ => Vector3::zeros(),
        }
    }
}

impl Frame {
    /// The frame of `wake`, or `None` when it washes no point.
    fn of(wake: &Wake) -> Option<Self> {
        let (sin_chi, cos_chi) = wake.skew_sin_cos;
        if !(wake.radius_m.is_finite()
            && wake.radius_m > 0.0
            && sin_chi.is_finite()
            && cos_chi.is_finite())
        {
            return None;
        }
        let down = wake.shaft_down_body.try_normalize(1e-9)?;
        if !down.iter().all(|c| c.is_finite()) {
            return None;
        }
        // The wake axis: shaft-down leaning by χ towards the downwind direction in the disc
        // plane.
        let downwind = wake.downwind_body - down * wake.downwind_body.dot(&down);
        let downwind = downwind.try_normalize(1e-9)?;
        // χ within [0, π/2].
        let (sin_chi, cos_chi) = (sin_chi.clamp(0.0, 1.0), cos_chi.clamp(0.0, 1.0));
        let axis_body = down * cos_chi + downwind * sin_chi;
        let axis_cos = axis_body.dot(&down);
        if axis_cos < MIN_AXIS_COSINE {
            return None;
        }
        Some(Self {
            down,
            axis_body,
            axis_cos,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn wake(chi_deg: f64) -> Wake {
        Wake::x3_hover(chi_deg.to_radians())
    }

    #[test]
    fn hover_point_below_hub_gets_factor_times_vi_downward() {
        let w = wake(0.0);
        let v = Wash::new(w).velocity_body(&Vector3::new(0.2, 0.0, 1.0), 1.4);
        assert_relative_eq!(v, Vector3::new(0.0, 0.0, 1.4 * 12.0), epsilon = 1e-12);
        // Along the shaft, whatever its tilt (forward tilt of 5°: down leans aft).
        let tilt = 5f64.to_radians();
        let w = Wake {
            shaft_down_body: Vector3::new(-tilt.sin(), 0.0, tilt.cos()),
            ..w
        };
        let v = Wash::new(w).velocity_body(&Vector3::new(0.0, 0.5, 0.5), 1.0);
        assert_relative_eq!(v.norm(), 12.0, epsilon = 1e-12);
        assert!(v.x < 0.0 && v.z > 0.0, "{v}");
    }

    #[test]
    fn point_outside_the_radius_gets_nothing() {
        let w = wake(0.0);
        // 1.2 R to the side, below the disc: beyond the smooth edge.
        let p = Vector3::new(0.2, 1.2 * 6.3, 0.0);
        assert_eq!(Wash::new(w).velocity_body(&p, 1.0), Vector3::zeros());
        // Inside the edge band it is partial, strictly between 0 and 1.
        let p = Vector3::new(0.2, 6.3, 0.0);
        let k = Wash::new(w).weight(&p);
        assert!(k > 0.0 && k < 1.0, "{k}");
        assert_relative_eq!(k, 0.5, epsilon = 1e-12); // exactly at R: half
    }

    #[test]
    fn high_skew_reaches_a_point_far_behind_that_hover_does_not() {
        // A tail point 9.2 m aft of the hub and 2 m below the disc.
        let p = Vector3::new(-9.0, 0.0, 0.4);
        assert_eq!(Wash::new(wake(0.0)).weight(&p), 0.0);
        assert_relative_eq!(Wash::new(wake(75.0)).weight(&p), 1.0);
        // A wing point 1.6 m straight below the hub: washed at moderate skew, then left ahead of
        // the wake (its projection lands 1.6·tan χ forward of the hub) as χ grows.
        let wing = Vector3::new(0.2, 0.0, 0.0);
        assert_relative_eq!(Wash::new(wake(0.0)).weight(&wing), 1.0);
        assert_relative_eq!(Wash::new(wake(60.0)).weight(&wing), 1.0);
        let k = Wash::new(wake(75.0)).weight(&wing);
        assert!(k > 0.0 && k < 1.0, "{k}");
        assert_eq!(Wash::new(wake(85.0)).weight(&wing), 0.0);
        // With the axis in the disc plane nothing below the disc is washed.
        assert_eq!(Wash::new(wake(90.0)).weight(&p), 0.0);
        // A point ahead of the disc edge is not reached by the aft-skewed wake.
        let ahead = Vector3::new(0.2 + 6.0, 0.0, 0.4);
        assert!(Wash::new(wake(0.0)).weight(&ahead) > 0.5);
        assert_eq!(Wash::new(wake(60.0)).weight(&ahead), 0.0);
    }

    #[test]
    fn the_wake_trails_along_the_in_plane_air_velocity() {
        // Rearward flight: the wake trails forward, and a point ahead is washed as a point
        // behind is in forward flight (mirror image about the hub).
        let hub = wake(0.0).hub_body;
        let aft = Vector3::new(-9.0, 0.0, 0.4);
        let ahead = Vector3::new(2.0 * hub.x + 9.0, 0.0, 0.4);
        let rearward = Wake {
            downwind_body: Vector3::new(1.0, 0.0, 0.0),
            ..wake(75.0)
        };
        assert_relative_eq!(
            Wash::new(rearward).weight(&ahead),
            Wash::new(wake(75.0)).weight(&aft)
        );
        assert_eq!(Wash::new(rearward).weight(&aft), 0.0);
        // Sideslip from the left: the wake trails to the right and washes a point there.
        let right = Vector3::new(hub.x, 9.0, 0.4);
        let sideways = Wake {
            downwind_body: Vector3::new(0.0, 1.0, 0.0),
            ..wake(75.0)
        };
        assert_relative_eq!(Wash::new(sideways).weight(&right), 1.0);
        assert_eq!(Wash::new(wake(75.0)).weight(&right), 0.0);
    }

    #[test]
    fn at_high_skew_the_edge_is_a_depth_below_the_flat_wake() {
        // A tail point 6.7 m aft of the hub and 1.2 m below the disc (the X3-class H-tail).
        let tail = Vector3::new(-6.5, 0.0, -0.4);
        // It leaves the wake's upper face gradually as the wake flattens: partial over more than
        // 5° of skew, not within the 1° its disc-plane projection takes to cross a 0.3 R band.
        let k82 = Wash::new(wake(82.0)).weight(&tail);
        let k87 = Wash::new(wake(87.0)).weight(&tail);
        assert!(k82 > 0.9 && k82 < 1.0, "{k82}");
        assert!(k87 > 0.1 && k87 < 0.15, "{k87}");
        // Continuous and monotonic in χ all the way to the flat wake, where the depth below
        // the sheet (1.2 m, beyond the 0.95 m half-band) leaves it outside.
        let mut prev = Wash::new(wake(75.0)).weight(&tail);
        assert_eq!(prev, 1.0);
        for i in 1..=1490 {
            let chi = 75.0 + 0.01 * i as f64;
            let k = Wash::new(wake(chi)).weight(&tail);
            assert!(
                k <= prev + 1e-12 && prev - k < 2e-3,
                "χ {chi}: {prev} → {k}"
            );
            prev = k;
        }
        assert_eq!(prev, 0.0);
        // Across the skew (sideways) the band is the disc-plane one whatever χ: a point 1.0 R
        // to the side of the wake's axis is half washed.
        let side = Vector3::new(0.2 - 1.6 * 70f64.to_radians().tan(), 6.3, 0.0);
        assert_relative_eq!(Wash::new(wake(70.0)).weight(&side), 0.5, epsilon = 1e-9);
    }

    #[test]
    fn continuous_across_the_edge() {
        let w = wake(30.0);
        let mut prev = Wash::new(w).velocity_body(&Vector3::new(0.2, 0.0, 0.5), 2.0);
        let mut max_jump: f64 = 0.0;
        let mut seen_partial = false;
        // March sideways 1 mm at a time from the axis to well outside the wake.
        for i in 1..=9000 {
            let p = Vector3::new(-0.7, 1e-3 * i as f64, 0.5);
            let v = Wash::new(w).velocity_body(&p, 2.0);
            max_jump = max_jump.max((v - prev).norm());
            let k = Wash::new(w).weight(&p);
            seen_partial |= k > 0.01 && k < 0.99;
            prev = v;
        }
        assert!(seen_partial, "the march must cross the edge");
        assert_eq!(prev, Vector3::zeros(), "the march must leave the wake");
        // Largest slope of the raised cosine is π/(2·0.3 R) per metre of 2·12 m/s, about 0.02 m/s
        // per millimetre; a hard edge would jump by the full 24 m/s.
        assert!(max_jump < 0.03, "jump {max_jump} m/s over 1 mm");
    }

    #[test]
    fn points_above_the_disc_get_nothing() {
        let w = wake(0.0);
        assert_eq!(
            Wash::new(w).velocity_body(&Vector3::new(0.2, 0.0, -2.0), 1.0),
            Vector3::zeros()
        );
        let w = wake(60.0);
        assert_eq!(
            Wash::new(w).velocity_body(&Vector3::new(-3.0, 0.0, -1.7), 1.0),
            Vector3::zeros()
        );
    }

    #[test]
    fn degenerate_wake_gives_zero_not_nan() {
        let mut w = wake(0.0);
        w.radius_m = 0.0;
        let p = Vector3::new(0.2, 0.0, 1.0);
        assert_eq!(Wash::new(w).velocity_body(&p, 1.0), Vector3::zeros());
        let w = Wake::default();
        assert_eq!(Wash::new(w).velocity_body(&p, 1.0), Vector3::zeros());
        let mut w = wake(f64::NAN);
        assert_eq!(Wash::new(w).velocity_body(&p, 1.0), Vector3::zeros());
        w.skew_sin_cos = (0.0, 1.0);
        w.shaft_down_body = Vector3::new(f64::NAN, 0.0, 1.0);
        assert_eq!(Wash::new(w).velocity_body(&p, 1.0), Vector3::zeros());
    }
}
