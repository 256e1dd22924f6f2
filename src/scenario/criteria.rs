//! Judging a flown scenario: every criterion of the file as a named check with its measured
//! value and limit, plus the figures every run reports (peak speed, touch-down, RMS errors).

use super::Sample;
use super::file::Criteria;
use nalgebra::Vector3;
use serde::Serialize;
use sim::angle::wrap_pi;
use sim::drivetrain::RAD_S_PER_RPM;

/// Gear height above which the aircraft counts as airborne for the judging (m).
const AIRBORNE_HEIGHT_M: f64 = 0.5;
/// Gear height above which the pitch band is judged (m): lift-off and touch-down attitudes
/// follow the gear, not the schedule.
const PITCH_BAND_HEIGHT_M: f64 = 5.0;

/// One judged criterion.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    pub name: String,
    /// The measured value (the worst case over the flight).
    pub value: f64,
    /// The limit it is compared with.
    pub limit: f64,
    pub passed: bool,
}

/// Figures of a run, judged or not.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figures {
    pub peak_ground_speed_m_s: f64,
    pub max_height_m: f64,
    pub rms_speed_error_m_s: f64,
    pub rms_climb_rate_error_m_s: f64,
    pub rms_heading_error_deg: f64,
    pub max_abs_roll_deg: f64,
    pub max_pitch_deviation_deg: f64,
    pub propeller_pitch_range_deg: [f64; 2],
    pub rotor_speed_range_rpm: [f64; 2],
    /// Descent rate at the hardest touch-down (m/s); NaN if the flight never landed.
    pub touchdown_speed_m_s: f64,
    /// Horizontal distance of the last touch-down from the start (m); NaN without one.
    pub landing_distance_m: f64,
    /// Horizontal ground speed at the hardest touch-down (m/s); NaN without one.
    pub touchdown_horizontal_speed_m_s: f64,
    /// Lowest rotor speed over its reference while airborne (1).
    pub rotor_speed_min_fraction: f64,
    /// Largest |θ| while airborne (deg).
    pub max_abs_pitch_deg: f64,
    /// The run ended on the gear, or at a landing its guidance detected.
    pub ended_landed: bool,
    pub flight_time_s: f64,
}

/// The verdict of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    pub passed: bool,
    pub checks: Vec<Check>,
    pub figures: Figures,
    pub aborted: Option<String>,
}

fn deg(rad: f64) -> f64 {
    rad.to_degrees()
}

/// Judges the samples of a run against the criteria; `home` is the start position (NED, m);
/// `landed`: the run ended at a landing its guidance detected (on the gear long enough), which
/// counts as ending landed even if the last sample has the gear a bounce's millimetres up.
pub fn judge(
    c: &Criteria,
    samples: &[Sample],
    home: &Vector3<f64>,
    aborted: Option<&str>,
    landed: bool,
) -> Verdict {
    let airborne: Vec<&Sample> = samples
        .iter()
        .filter(|s| !s.state.on_ground && s.state.height_agl_m > AIRBORNE_HEIGHT_M)
        .collect();
    let max_of = |f: &dyn Fn(&Sample) -> Option<f64>| {
        airborne
            .iter()
            .filter_map(|s| f(s))
            .fold(0.0f64, |m, v| m.max(v))
    };
    let rms_of = |f: &dyn Fn(&Sample) -> Option<f64>| {
        let v: Vec<f64> = airborne.iter().filter_map(|s| f(s)).collect();
        if v.is_empty() {
            0.0
        } else {
            (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt()
        }
    };
    let speed_err = |s: &Sample| {
        s.reference
            .map(|r| s.state.heading_frame_velocity_m_s().x - r.forward_speed_m_s)
    };
    let climb_err = |s: &Sample| {
        s.reference
            .map(|r| s.state.heading_frame_velocity_m_s().z - r.climb_rate_m_s)
    };
    let heading_err = |s: &Sample| {
        s.reference
            .map(|r| deg(wrap_pi(s.state.euler_rad().2 - r.heading_rad)))
    };
    let pitch_dev = |s: &Sample| {
        if s.state.height_agl_m < PITCH_BAND_HEIGHT_M {
            return None;
        }
        s.pitch_trim_rad.map(|t| deg(s.state.euler_rad().1 - t))
    };
    let roll = |s: &Sample| Some(deg(s.state.euler_rad().0));

    let prop_pitches = samples.iter().flat_map(|s| s.propeller_pitch_rad.map(deg));
    let prop_range = prop_pitches.fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], p| {
        [lo.min(p), hi.max(p)]
    });
    let rotor_range = airborne
        .iter()
        .map(|s| s.state.rotor_speed_rad_s() / RAD_S_PER_RPM)
        .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], w| {
            [lo.min(w), hi.max(w)]
        });

    // Touch-downs: every sample on the gear after one off it. The descent rate of each is the
    // fastest between the two samples; the run's is the hardest of them (a bounce's gentler
    // second contact does not hide the first), with its horizontal speed; the landing
    // distance is that of the first on-ground sample after the last airborne one.
    let mut touchdown_speed = f64::NAN;
    let mut touchdown_horizontal = f64::NAN;
    for w in samples.windows(2) {
        if !w[0].state.on_ground && w[1].state.on_ground {
            let sink = w[0]
                .state
                .vel_ned_m_s
                .z
                .max(w[1].state.vel_ned_m_s.z)
                .max(0.0);
            if touchdown_speed.is_nan() || sink > touchdown_speed {
                touchdown_speed = sink;
                touchdown_horizontal = w[0].state.ground_speed_m_s();
            }
        }
    }
    let mut landing_distance = f64::NAN;
    if let Some(last_air) = samples
        .iter()
        .rposition(|s| !s.state.on_ground && s.state.height_agl_m > AIRBORNE_HEIGHT_M)
        && let Some(td) = samples[last_air..].iter().find(|s| s.state.on_ground)
    {
        landing_distance = (td.state.pos_ned_m.xy() - home.xy()).norm();
    }
    let rotor_fraction = airborne
        .iter()
        .map(|s| s.state.rotor_speed_rad_s() / s.rotor_speed_reference_rad_s)
        .fold(f64::INFINITY, f64::min);
    let last = samples.last();
    let ended_landed = (landed || last.is_some_and(|s| s.state.on_ground)) && !airborne.is_empty();
    let figures = Figures {
        peak_ground_speed_m_s: samples
            .iter()
            .map(|s| s.state.ground_speed_m_s())
            .fold(0.0, f64::max),
        max_height_m: samples
            .iter()
            .map(|s| s.state.height_agl_m)
            .fold(0.0, f64::max),
        rms_speed_error_m_s: rms_of(&speed_err),
        rms_climb_rate_error_m_s: rms_of(&climb_err),
        rms_heading_error_deg: rms_of(&heading_err),
        max_abs_roll_deg: max_of(&|s| roll(s).map(f64::abs)),
        max_pitch_deviation_deg: max_of(&|s| pitch_dev(s).map(f64::abs)),
        propeller_pitch_range_deg: prop_range,
        rotor_speed_range_rpm: rotor_range,
        touchdown_speed_m_s: touchdown_speed,
        landing_distance_m: landing_distance,
        touchdown_horizontal_speed_m_s: touchdown_horizontal,
        rotor_speed_min_fraction: rotor_fraction,
        max_abs_pitch_deg: max_of(&|s| Some(deg(s.state.euler_rad().1).abs())),
        ended_landed,
        flight_time_s: last.map_or(0.0, |s| s.time_s),
    };

    let mut checks = Vec::new();
    let mut at_most = |name: &str, value: f64, limit: Option<f64>| {
        if let Some(limit) = limit {
            checks.push(Check {
                name: name.to_string(),
                value,
                limit,
                passed: value <= limit,
            });
        }
    };
    at_most(
        "speed_error_max_m_s",
        max_of(&|s| speed_err(s).map(f64::abs)),
        c.speed_error_max_m_s,
    );
    at_most(
        "climb_rate_error_max_m_s",
        max_of(&|s| climb_err(s).map(f64::abs)),
        c.climb_rate_error_max_m_s,
    );
    at_most(
        "pitch_band_deg",
        figures.max_pitch_deviation_deg,
        c.pitch_band_deg,
    );
    at_most("roll_max_deg", figures.max_abs_roll_deg, c.roll_max_deg);
    at_most(
        "heading_error_max_deg",
        max_of(&|s| heading_err(s).map(f64::abs)),
        c.heading_error_max_deg,
    );
    at_most(
        "propeller_pitch_max_deg",
        prop_range[1],
        c.propeller_pitch_max_deg,
    );
    at_most("rotor_speed_max_rpm", rotor_range[1], c.rotor_speed_max_rpm);
    // NaN (never landed) fails a touch-down criterion: `NaN <= limit` is false.
    at_most(
        "touchdown_speed_max_m_s",
        touchdown_speed,
        c.touchdown_speed_max_m_s,
    );
    at_most(
        "landing_distance_max_m",
        landing_distance,
        c.landing_distance_max_m,
    );
    at_most(
        "touchdown_horizontal_speed_max_m_s",
        touchdown_horizontal,
        c.touchdown_horizontal_speed_max_m_s,
    );
    at_most("pitch_max_deg", figures.max_abs_pitch_deg, c.pitch_max_deg);
    let mut at_least = |name: &str, value: f64, limit: Option<f64>| {
        if let Some(limit) = limit {
            checks.push(Check {
                name: name.to_string(),
                value,
                limit,
                passed: value >= limit,
            });
        }
    };
    at_least(
        "peak_speed_min_m_s",
        figures.peak_ground_speed_m_s,
        c.peak_speed_min_m_s,
    );
    at_least(
        "propeller_pitch_min_deg",
        prop_range[0],
        c.propeller_pitch_min_deg,
    );
    at_least("rotor_speed_min_rpm", rotor_range[0], c.rotor_speed_min_rpm);
    at_least(
        "rotor_speed_min_fraction",
        rotor_fraction,
        c.rotor_speed_min_fraction,
    );
    if c.must_land {
        checks.push(Check {
            name: "must_land".into(),
            value: f64::from(u8::from(ended_landed)),
            limit: 1.0,
            passed: ended_landed,
        });
    }
    let passed = aborted.is_none() && checks.iter().all(|k| k.passed);
    Verdict {
        passed,
        checks,
        figures,
        aborted: aborted.map(str::to_string),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use autopilot::state::VehicleState;
    use nalgebra::UnitQuaternion;
    use sim::controls::Controls;
    use sim::plant::Schedule;

    /// A sample at gear height `height_m`, on the gear or not, sinking at 1 m/s.
    fn sample(time_s: f64, height_m: f64, on_ground: bool) -> Sample {
        Sample {
            time_s,
            state: VehicleState {
                time_s,
                pos_ned_m: Vector3::new(0.0, 0.0, -height_m),
                vel_ned_m_s: Vector3::new(0.0, 0.0, 1.0),
                air_vel_body_m_s: Vector3::zeros(),
                ned_from_body: UnitQuaternion::identity(),
                omega_body_rad_s: Vector3::zeros(),
                schedule: Schedule {
                    airspeed_m_s: 0.0,
                    rotor_speed_rad_s: 33.3,
                },
                power_fraction: 0.5,
                height_agl_m: height_m,
                on_ground,
                controls: Controls::default(),
            },
            reference: None,
            commands: Controls::default(),
            step: 0,
            pitch_trim_rad: None,
            propeller_pitch_rad: [0.0; 2],
            rotor_speed_reference_rad_s: 33.3,
            failures_detected: 0,
        }
    }

    #[test]
    fn a_run_ended_at_a_detected_landing_counts_as_landed_even_a_bounce_up() {
        let criteria = Criteria {
            must_land: true,
            ..Criteria::default()
        };
        let must_land = |samples: &[Sample], landed: bool| {
            judge(&criteria, samples, &Vector3::zeros(), None, landed)
                .checks
                .iter()
                .find(|c| c.name == "must_land")
                .map(|c| c.passed)
        };
        let down = [sample(0.0, 10.0, false), sample(1.0, 0.0, true)];
        // The last sample one period after the detector's decision, the gear 1 mm up.
        let bounced = [
            sample(0.0, 10.0, false),
            sample(1.0, 0.0, true),
            sample(1.1, 0.001, false),
        ];
        let hovering = [sample(0.0, 10.0, false), sample(1.0, 10.0, false)];
        assert_eq!(must_land(&down, false), Some(true));
        assert_eq!(must_land(&bounced, true), Some(true));
        assert_eq!(must_land(&bounced, false), Some(false));
        assert_eq!(must_land(&hovering, false), Some(false));
        // Never airborne: no landing, whatever the detector says.
        assert_eq!(must_land(&[sample(0.0, 0.0, true)], true), Some(false));
    }
}
