//! The accuracy of the nonlinear plant's integration steps: the built-in `envelope` scenario and
//! open-loop 1° doublets flown at some steps against the same flown at a short reference step
//! ([`REFERENCE_STEP_S`] everywhere), for `bench` (the `step_accuracy_*` figures and the
//! `--step-study` sweep) and the test that holds the plant's own steps to the thresholds.
//!
//! A change of step length or integrator is accepted only when the envelope at the new step
//! stays within [`SPEED_RMS_MAX_M_S`] (velocity), [`HEIGHT_RMS_MAX_M`] (height) and
//! [`ATTITUDE_RMS_MAX_DEG`] (attitude) RMS of the reference flight, and every doublet within
//! [`DOUBLET_ERROR_MAX`] of its peak.
//!
//! - Envelope: both flights are sampled by the scenario runner at the same instants (10 Hz);
//!   the differences are the velocity vector's (NED, m/s: it bounds the speed's), the height's
//!   (m) and the attitude's (the angle of the rotation between the two attitudes, deg), RMS over
//!   the instants both flights reached.
//! - Doublets: from trim at each of [`DOUBLET_SPEEDS_M_S`], a doublet of
//!   [`DOUBLET_AMPLITUDE_DEG`] in each of the six controls, flown open loop as `lpv check` flies
//!   them ([`crate::lpv_doublets`]) at the step a flight takes there (the control period cut into
//!   equal steps no longer than the plant's, [`period_substeps`]), compared at every control
//!   period: the on-axis perturbation's largest difference from the reference's over the
//!   reference's peak. A control without authority at a speed (the rudder in hover) is reported,
//!   not judged.

use crate::lpv_doublets::{AUTHORITY_FLOOR, ON_AXIS, fly, on_axis_error};
use anyhow::{Context, Result, bail};
use autopilot::gains::GainSchedule;
use compound_sitl::flight::{CONTROL_PERIOD_S, period_substeps};
use compound_sitl::scenario::{self, Run, RunSetup};
use serde_json::{Value, json};
use sim::aircraft::Aircraft;
use sim::controls::Controls;
use sim::nonlinear::{NonlinearPlant, Steps};
use sim::plant::Plant;
use sim::trim::{self, Trim, TrimCondition};

/// The reference step (s), in the air and near the ground.
pub const REFERENCE_STEP_S: f64 = 0.0005;
/// Largest RMS difference of the envelope's velocity from the reference's (m/s).
pub const SPEED_RMS_MAX_M_S: f64 = 0.05;
/// Largest RMS difference of the envelope's height from the reference's (m).
pub const HEIGHT_RMS_MAX_M: f64 = 0.05;
/// Largest RMS difference of the envelope's attitude from the reference's (deg).
pub const ATTITUDE_RMS_MAX_DEG: f64 = 0.1;
/// Largest difference of a doublet's on-axis response from the reference's, over its peak.
pub const DOUBLET_ERROR_MAX: f64 = 0.01;
/// Amplitude of the compared doublets (deg).
pub const DOUBLET_AMPLITUDE_DEG: f64 = 1.0;
/// Trim speeds of the doublets (m/s): hover, mid-envelope and the design speed.
pub const DOUBLET_SPEEDS_M_S: [f64; 3] = [0.0, 30.0, 68.0];

/// The envelope flown at some steps against the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvelopeDifference {
    /// RMS of the velocity difference's magnitude (NED, m/s).
    pub speed_rms_m_s: f64,
    /// RMS of the height difference (m).
    pub height_rms_m: f64,
    /// RMS of the angle between the two attitudes (deg).
    pub attitude_rms_deg: f64,
    /// Simulated time both flights reached (s): the RMS is over it.
    pub compared_s: f64,
    /// The flight's end and the reference's (s).
    pub flight_time_s: [f64; 2],
    /// Whether the flight met the scenario's criteria, and the reference did.
    pub passed: [bool; 2],
    /// Why the flight ended early, if it did (a plant fault at a step too long).
    pub aborted: Option<String>,
}

/// One doublet flown at some steps against the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct DoubletDifference {
    pub airspeed_m_s: f64,
    pub control: &'static str,
    pub response: &'static str,
    /// Peak of the reference's on-axis perturbation (m/s or rad/s).
    pub peak: f64,
    /// Largest difference of the on-axis perturbation from the reference's, over `peak`
    /// (infinite when the flight diverged).
    pub error: f64,
    /// The control moves its on-axis response at this speed (see
    /// [`crate::lpv_doublets`]'s authority floor): the error is judged.
    pub judged: bool,
}

/// Steps compared with the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct StepAccuracy {
    pub steps: Steps,
    /// The step flown in the air (s): the control period cut into equal steps no longer than
    /// `steps.air_s`.
    pub flown_air_step_s: f64,
    pub envelope: EnvelopeDifference,
    pub doublets: Vec<DoubletDifference>,
}

impl StepAccuracy {
    /// The judged doublet furthest from the reference.
    pub fn worst_doublet(&self) -> Option<&DoubletDifference> {
        self.doublets
            .iter()
            .filter(|d| d.judged)
            .max_by(|a, b| a.error.total_cmp(&b.error))
    }

    /// Whether every figure is within its threshold (both envelope flights flown to their end).
    pub fn within_thresholds(&self) -> bool {
        let e = &self.envelope;
        e.aborted.is_none()
            && e.passed == [true, true]
            && e.speed_rms_m_s <= SPEED_RMS_MAX_M_S
            && e.height_rms_m <= HEIGHT_RMS_MAX_M
            && e.attitude_rms_deg <= ATTITUDE_RMS_MAX_DEG
            && self
                .doublets
                .iter()
                .all(|d| !d.judged || d.error <= DOUBLET_ERROR_MAX)
    }

    /// The figures as JSON fields (the bench prefixes them).
    pub fn to_json(&self) -> serde_json::Map<String, Value> {
        let e = &self.envelope;
        let worst = self.worst_doublet();
        let fields = json!({
            "air_step_s": self.steps.air_s,
            "flown_air_step_s": self.flown_air_step_s,
            "ground_step_s": self.steps.ground_s,
            "reference_step_s": REFERENCE_STEP_S,
            "speed_rms_m_s": e.speed_rms_m_s,
            "height_rms_m": e.height_rms_m,
            "attitude_rms_deg": e.attitude_rms_deg,
            "envelope_compared_s": e.compared_s,
            "envelope_flight_time_s": e.flight_time_s,
            "envelope_passed": e.passed,
            "envelope_aborted": e.aborted,
            "doublet_amplitude_deg": DOUBLET_AMPLITUDE_DEG,
            "doublet_error_max": worst.map(|d| d.error),
            "doublet_worst": worst.map(|d| format!("{} → {} at {} m/s", d.control, d.response, d.airspeed_m_s)),
            "doublets": self.doublets.iter().map(|d| json!({
                "airspeed_m_s": d.airspeed_m_s,
                "control": d.control,
                "response": d.response,
                "peak": d.peak,
                "error": d.error,
                "judged": d.judged,
            })).collect::<Vec<_>>(),
            "within_thresholds": self.within_thresholds(),
        });
        match fields {
            Value::Object(map) => map,
            _ => unreachable!("a JSON object"),
        }
    }
}

/// What one set of steps flew: the envelope and, per doublet speed, the undisturbed response
/// and each control's, every control period.
struct Flown {
    flown_air_step_s: f64,
    envelope: Run,
    doublets: Vec<Responses>,
}

/// The body velocity and rates (u v w p q r) at every control period from one trim.
struct Responses {
    base: Vec<[f64; 6]>,
    controls: Vec<Vec<[f64; 6]>>,
}

/// Each of `candidates` against the reference steps, for `aircraft` flying `gains`. The
/// reference envelope flies on a thread of its own beside the rest.
pub fn compare(
    aircraft: &Aircraft,
    gains: &GainSchedule,
    candidates: &[Steps],
) -> Result<Vec<StepAccuracy>> {
    let plant = NonlinearPlant::new(aircraft.clone());
    let trims = DOUBLET_SPEEDS_M_S
        .iter()
        .map(|&v| {
            trim::trim(&plant, &TrimCondition::level(v), None).with_context(|| {
                format!("nonlinear trim at {v} m/s for the step-accuracy doublets")
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let reference = Steps::uniform(REFERENCE_STEP_S);
    let (reference_envelope, rest) = std::thread::scope(|scope| {
        let envelope = scope.spawn(|| envelope(aircraft, gains, reference));
        let rest = (|| -> Result<_> {
            let reference_doublets = doublets(&plant, &trims, reference);
            let flown = candidates
                .iter()
                .map(|&steps| fly_at(aircraft, gains, &plant, &trims, steps))
                .collect::<Result<Vec<_>>>()?;
            Ok((reference_doublets, flown))
        })();
        (envelope.join(), rest)
    });
    let reference_envelope = match reference_envelope {
        Ok(run) => run?,
        Err(_) => bail!("the reference envelope's thread panicked"),
    };
    let (reference_doublets, flown) = rest?;
    Ok(candidates
        .iter()
        .zip(flown)
        .map(|(&steps, f)| StepAccuracy {
            steps,
            flown_air_step_s: f.flown_air_step_s,
            envelope: envelope_difference(&f.envelope, &reference_envelope),
            doublets: doublet_differences(&f.doublets, &(reference_doublets.1)),
        })
        .collect())
}

/// The envelope and the doublets at `steps`.
fn fly_at(
    aircraft: &Aircraft,
    gains: &GainSchedule,
    plant: &NonlinearPlant,
    trims: &[Trim],
    steps: Steps,
) -> Result<Flown> {
    let (flown_air_step_s, doublets) = doublets(plant, trims, steps);
    Ok(Flown {
        flown_air_step_s,
        envelope: envelope(aircraft, gains, steps)?,
        doublets,
    })
}

/// The built-in envelope scenario flown on the nonlinear plant at `steps`.
fn envelope(aircraft: &Aircraft, gains: &GainSchedule, steps: Steps) -> Result<Run> {
    let scenario = scenario::load("envelope")?;
    let setup = RunSetup {
        aircraft: aircraft.clone(),
        gains: gains.clone(),
        lpv: None,
        nonlinear_steps: steps,
        seed: scenario.seed,
    };
    scenario::run(&scenario, setup)
}

/// The step flown in the air at `steps` and the doublet responses from each trim.
fn doublets(plant: &NonlinearPlant, trims: &[Trim], steps: Steps) -> (f64, Vec<Responses>) {
    let plant = plant.clone().with_steps(steps);
    let amplitude_rad = DOUBLET_AMPLITUDE_DEG.to_radians();
    let mut flown_air_step_s = steps.air_s;
    let responses = trims
        .iter()
        .map(|t| {
            let env = t.environment;
            let substeps = period_substeps(plant.step_s(&t.state, &env));
            let step_s = CONTROL_PERIOD_S / substeps as f64;
            flown_air_step_s = step_s;
            let flight = |control: Option<usize>| -> Vec<[f64; 6]> {
                fly_doublet(&plant, t, control, amplitude_rad, step_s)
                    .into_iter()
                    .step_by(substeps)
                    .collect()
            };
            Responses {
                base: flight(None),
                controls: (0..Controls::COUNT).map(|c| flight(Some(c))).collect(),
            }
        })
        .collect();
    (flown_air_step_s, responses)
}

/// One doublet (or none) from a trim, every step.
fn fly_doublet(
    plant: &NonlinearPlant,
    t: &Trim,
    control: Option<usize>,
    amplitude_rad: f64,
    step_s: f64,
) -> Vec<[f64; 6]> {
    fly(
        plant,
        &t.state,
        &t.controls,
        &t.environment,
        control,
        amplitude_rad,
        step_s,
    )
}

/// RMS differences of the envelope flight from the reference's over the instants both reached.
fn envelope_difference(flight: &Run, reference: &Run) -> EnvelopeDifference {
    let (mut speed, mut height, mut attitude, mut n, mut compared_s) = (0.0, 0.0, 0.0, 0, 0.0);
    for (a, b) in flight.samples.iter().zip(&reference.samples) {
        if (a.time_s - b.time_s).abs() > 1e-9 {
            break;
        }
        let (a, b) = (&a.state, &b.state);
        speed += (a.vel_ned_m_s - b.vel_ned_m_s).norm_squared();
        height += (a.pos_ned_m.z - b.pos_ned_m.z).powi(2);
        attitude += a
            .ned_from_body
            .angle_to(&b.ned_from_body)
            .to_degrees()
            .powi(2);
        n += 1;
        compared_s = a.time_s;
    }
    let rms = |sum: f64| {
        if n > 0 {
            (sum / n as f64).sqrt()
        } else {
            f64::NAN
        }
    };
    let end = |r: &Run| r.samples.last().map_or(0.0, |s| s.time_s);
    EnvelopeDifference {
        speed_rms_m_s: rms(speed),
        height_rms_m: rms(height),
        attitude_rms_deg: rms(attitude),
        compared_s,
        flight_time_s: [end(flight), end(reference)],
        passed: [flight.verdict.passed, reference.verdict.passed],
        aborted: flight.aborted.clone(),
    }
}

/// Each doublet's on-axis difference from the reference's.
fn doublet_differences(flown: &[Responses], reference: &[Responses]) -> Vec<DoubletDifference> {
    let mut out = Vec::new();
    for ((f, r), &v) in flown.iter().zip(reference).zip(&DOUBLET_SPEEDS_M_S) {
        for (c, &(axis, response, _)) in ON_AXIS.iter().enumerate() {
            let (peak, error, _) =
                on_axis_error(axis, &r.controls[c], &r.base, &f.controls[c], &f.base);
            // A diverged flight's NaNs would drop out of the largest difference.
            let finite = f.controls[c]
                .iter()
                .chain(&f.base)
                .flatten()
                .all(|x| x.is_finite());
            out.push(DoubletDifference {
                airspeed_m_s: v,
                control: Controls::NAMES[c],
                response,
                peak,
                error: if finite { error } else { f64::INFINITY },
                judged: peak >= AUTHORITY_FLOOR * DOUBLET_AMPLITUDE_DEG,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The thresholds are those a change of step must meet (an independent figure, not the
    /// code's own output): a plant step too long fails here.
    #[test]
    fn the_plants_own_steps_fly_the_envelope_and_doublets_as_the_reference_does() {
        let aircraft = Aircraft::default_aircraft();
        let gains = GainSchedule::builtin("x3").unwrap();
        let a = compare(&aircraft, &gains, &[Steps::OWN]).unwrap().remove(0);
        let e = &a.envelope;
        eprintln!("{:#?}", a.to_json());
        assert_eq!(e.aborted, None);
        assert_eq!(e.passed, [true, true]);
        // The flights end within a second of each other; the RMS is over nearly all of them.
        assert!(
            (e.flight_time_s[0] - e.flight_time_s[1]).abs() < 1.0,
            "{e:?}"
        );
        assert!(e.compared_s > 0.95 * e.flight_time_s[1], "{e:?}");
        assert!(e.speed_rms_m_s <= SPEED_RMS_MAX_M_S, "{e:?}");
        assert!(e.height_rms_m <= HEIGHT_RMS_MAX_M, "{e:?}");
        assert!(e.attitude_rms_deg <= ATTITUDE_RMS_MAX_DEG, "{e:?}");
        // Every control has authority at 30 and 68 m/s; the rudder has none in hover.
        assert_eq!(a.doublets.iter().filter(|d| !d.judged).count(), 1);
        for d in &a.doublets {
            assert!(!d.judged || d.error <= DOUBLET_ERROR_MAX, "{d:?}");
        }
        assert!(a.within_thresholds());
    }
}
