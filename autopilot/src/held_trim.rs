//! Where level flight can still be trimmed with one control held fixed (jammed or run to a
//! limit): per grid node, the range of that control's position for which the SCAS's other
//! channels and free attitudes find a steady straight flight at the node's speed.
//!
//! The steady state is that of the point model about the node's trim (linear): the six body
//! accelerations zero, the body rates zero, and the heading-frame ground velocity of the
//! trim kept (forward, lateral, climb: what the SCAS's integrators hold). Unknowns: the body
//! velocities u, v, w, roll and pitch attitude, and the commands of every channel the
//! re-allocated law still moves ([`crate::design::command_mix`] without the held control:
//! the yaw command goes wholly to the other yaw control). With the held control at δ from
//! its trim, nine equations remain in nine or ten unknowns: one solution, or a line of them
//! where the attitude and the mean propeller pitch can trade forward force (the redundancy
//! the trim schedules resolve). A position is admitted when some solution keeps every other
//! actuator and each propeller's blade pitch within its limits and |roll|, |pitch| within
//! [`ATTITUDE_LIMIT_RAD`], changed by no more than [`ATTITUDE_CHANGE_LIMIT_RAD`] from the trim. Power
//! is not checked (the point model does not carry it).
//!
//! Linear about the trim: a jam a few degrees off the trim is predicted as well as the point
//! model predicts a few degrees of control, which the LPV check measures (`lpv check`). The
//! range is where flight *can* be steady, not a proof that the law flies it; the failure
//! scenarios fly it.

use crate::design::{command_mix, tracked_jacobian, yaw_split};
use crate::gains::CHANNEL_COUNT;
use nalgebra::{DMatrix, DVector};
use sim::aircraft::Aircraft;
use sim::controls::Controls;
use sim::lpv::{INPUTS, Node};
use sim::point_state::PointState;

/// Largest |roll| and |pitch| (rad) of a steady flight with a control held: 20°, so that the
/// failure scenarios' 25° leaves 5° for manoeuvres and gusts.
pub const ATTITUDE_LIMIT_RAD: f64 = 20.0 * std::f64::consts::PI / 180.0;
/// Largest change of roll or pitch attitude (rad) from the node's trim: 10°, as far as the
/// point model is trusted to carry the attitude's effect on the loads (at 11 m/s a B1 jam
/// the linear model put 14° nose-up of the trim was flown at 18° and crept on to 38°).
pub const ATTITUDE_CHANGE_LIMIT_RAD: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// The point states free in steady straight flight (rates zero; the heading does not enter).
const FREE_STATES: [usize; 5] = [
    PointState::U,
    PointState::V,
    PointState::W,
    PointState::ROLL,
    PointState::PITCH,
];
/// The rows of the point model that must vanish: the body accelerations.
const ACCELERATIONS: [usize; 6] = [
    PointState::U,
    PointState::V,
    PointState::W,
    PointState::P,
    PointState::Q,
    PointState::R,
];
/// The heading-frame velocities kept (rows of [`tracked_jacobian`]: forward, lateral, climb).
const KEPT_VELOCITIES: usize = 3;
/// Relative singular value below which a direction counts as free.
const RANK_TOLERANCE: f64 = 1e-9;
/// Slack (in each constraint's unit: rad) of the feasibility test of a candidate solution.
const FEASIBLE_SLACK: f64 = 1e-9;

/// For each control ([`Controls::NAMES`] order) held fixed, the positions [lowest, highest]
/// (rad) at which the node's level flight is still trimmable (module docs). Each range holds
/// the node's own trim position.
pub fn held_ranges(node: &Node, aircraft: &Aircraft) -> [[f64; 2]; INPUTS] {
    std::array::from_fn(|held| held_range(node, aircraft, held))
}

/// One affine quantity of the solution: value = at_trim + per_held·δ + per_free·t, allowed
/// within [lo, hi].
struct Limit {
    at_trim: f64,
    per_held: f64,
    per_free: f64,
    lo: f64,
    hi: f64,
}

impl Limit {
    fn holds(&self, d: f64, t: f64) -> bool {
        let v = self.at_trim + self.per_held * d + self.per_free * t;
        v >= self.lo - FEASIBLE_SLACK && v <= self.hi + FEASIBLE_SLACK
    }
}

fn held_range(node: &Node, aircraft: &Aircraft, held: usize) -> [f64; 2] {
    let (a, b, x0, u0) = (&node.a, &node.b, &node.x0, &node.u0);
    let speed = sim::schedule::of_point_trim(x0.as_slice());
    let (k_pd, k_r) = yaw_split(&aircraft.trim, speed);
    let mix = command_mix(k_pd, k_r, Some(held));
    let channels: Vec<usize> = (0..CHANNEL_COUNT)
        .filter(|&j| mix.column(j).iter().any(|&m| m != 0.0))
        .collect();
    let unknowns = FREE_STATES.len() + channels.len();
    let rows = ACCELERATIONS.len() + KEPT_VELOCITIES;
    // Square (zero rows added) so that the SVD gives every right singular vector.
    let size = unknowns.max(rows);
    let mut m = DMatrix::<f64>::zeros(size, unknowns);
    let c = tracked_jacobian(x0);
    let b_mixed = b * mix;
    for (k, &s) in FREE_STATES.iter().enumerate() {
        for (r, &row) in ACCELERATIONS.iter().enumerate() {
            m[(r, k)] = a[(row, s)];
        }
        for r in 0..KEPT_VELOCITIES {
            m[(ACCELERATIONS.len() + r, k)] = c[(r, s)];
        }
    }
    for (k, &ch) in channels.iter().enumerate() {
        for (r, &row) in ACCELERATIONS.iter().enumerate() {
            m[(r, FREE_STATES.len() + k)] = b_mixed[(row, ch)];
        }
    }
    let mut rhs = DVector::<f64>::zeros(size);
    for (r, &row) in ACCELERATIONS.iter().enumerate() {
        rhs[r] = -b[(row, held)];
    }
    let svd = m.clone().svd(true, true);
    let Some(v_t) = &svd.v_t else {
        return [u0[held]; 2];
    };
    let largest = svd.singular_values.max();
    let tol = RANK_TOLERANCE * largest;
    let per_held = svd
        .solve(&rhs, tol)
        .unwrap_or_else(|_| DVector::zeros(unknowns));
    // A held control whose effect the others cannot balance stays at its trim.
    if (&m * &per_held - &rhs).norm() > 1e-6 * rhs.norm().max(1e-12) {
        return [u0[held]; 2];
    }
    // One free direction (the attitude/mean-pitch trade) where there is one; with more, the
    // first (a subset of the feasible set: the range found is never too wide).
    let free = (0..unknowns)
        .find(|&i| svd.singular_values[i] <= tol)
        .map(|i| v_t.row(i).transpose())
        .unwrap_or_else(|| DVector::zeros(unknowns));
    // Actuator increments per δ and per t: the held one moves by δ, the others by the mix.
    let actuator = |y: &DVector<f64>, i: usize| -> f64 {
        channels
            .iter()
            .enumerate()
            .map(|(k, &ch)| mix[(i, ch)] * y[FREE_STATES.len() + k])
            .sum()
    };
    let mut limits = Vec::new();
    let ranges = &aircraft.actuators.channels;
    for i in 0..INPUTS {
        let own = if i == held { 1.0 } else { 0.0 };
        limits.push(Limit {
            at_trim: u0[i],
            per_held: own + actuator(&per_held, i),
            per_free: actuator(&free, i),
            lo: ranges[i].min_rad,
            hi: ranges[i].max_rad,
        });
    }
    for p in &aircraft.propellers {
        let blade = |pa: f64, pd: f64| p.pitch_from_pa * pa + p.pitch_from_pd * pd;
        let (pa, pd) = (&limits[Controls::PA], &limits[Controls::PD]);
        let pitch = Limit {
            at_trim: p.mixed_pitch_rad(u0[Controls::PA], u0[Controls::PD]),
            per_held: blade(pa.per_held, pd.per_held),
            per_free: blade(pa.per_free, pd.per_free),
            lo: p.pitch_min_rad,
            hi: p.pitch_max_rad,
        };
        limits.push(pitch);
    }
    for (k, &s) in FREE_STATES.iter().enumerate() {
        if s == PointState::ROLL || s == PointState::PITCH {
            let lo = (-ATTITUDE_LIMIT_RAD).max(x0[s] - ATTITUDE_CHANGE_LIMIT_RAD);
            let hi = ATTITUDE_LIMIT_RAD.min(x0[s] + ATTITUDE_CHANGE_LIMIT_RAD);
            limits.push(Limit {
                at_trim: x0[s],
                per_held: per_held[k],
                per_free: free[k],
                lo,
                hi,
            });
        }
    }
    let (lo, hi) = feasible_interval(&limits);
    [u0[held] + lo, u0[held] + hi]
}

/// The projection onto δ of {(δ, t): every limit holds}: with no free direction an
/// intersection of intervals, else the extreme δ over the polygon's vertices (pairs of
/// limit lines). Contains δ = 0 when the trim itself holds every limit; (0, 0) when nothing
/// else is feasible.
fn feasible_interval(limits: &[Limit]) -> (f64, f64) {
    let lines: Vec<(f64, f64, f64)> = limits
        .iter()
        .flat_map(|l| {
            [
                (l.per_held, l.per_free, l.lo - l.at_trim),
                (l.per_held, l.per_free, l.hi - l.at_trim),
            ]
        })
        .collect();
    let feasible = |d: f64, t: f64| limits.iter().all(|l| l.holds(d, t));
    let mut lo = 0.0_f64;
    let mut hi = 0.0_f64;
    let mut widen = |d: f64| {
        lo = lo.min(d);
        hi = hi.max(d);
    };
    if limits.iter().all(|l| l.per_free == 0.0) {
        // Each limit alone: at_trim + per_held·δ within [lo, hi].
        for &(p, _, rhs) in &lines {
            if p != 0.0 && feasible(rhs / p, 0.0) {
                widen(rhs / p);
            }
        }
        return (lo, hi);
    }
    for (i, &(a1, b1, c1)) in lines.iter().enumerate() {
        for &(a2, b2, c2) in &lines[i + 1..] {
            let det = a1 * b2 - a2 * b1;
            if det.abs() < 1e-14 {
                continue;
            }
            let d = (c1 * b2 - c2 * b1) / det;
            let t = (a1 * c2 - a2 * c1) / det;
            if feasible(d, t) {
                widen(d);
            }
        }
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{SMatrix, SVector};
    use sim::lpv::STATES;
    use sim::rigid_body::STANDARD_GRAVITY_M_S2;

    /// A hover point model solved by hand: u̇ = −u − gθ + Pa, v̇ = −v + gφ, ẇ = −w − θ0,
    /// ṗ = A1, q̇ = B1 + Pa/2, ṙ = Pd + δr (controls in rad, trim zero).
    fn hover_node() -> Node {
        let g = STANDARD_GRAVITY_M_S2;
        let (u, v, w) = (PointState::U, PointState::V, PointState::W);
        let mut a = SMatrix::<f64, STATES, STATES>::zeros();
        a[(u, u)] = -1.0;
        a[(v, v)] = -1.0;
        a[(w, w)] = -1.0;
        a[(u, PointState::PITCH)] = -g;
        a[(v, PointState::ROLL)] = g;
        let mut b = SMatrix::<f64, STATES, INPUTS>::zeros();
        b[(u, Controls::PA)] = 1.0;
        b[(w, Controls::THETA0)] = -1.0;
        b[(PointState::P, Controls::A1)] = 1.0;
        b[(PointState::Q, Controls::B1)] = 1.0;
        b[(PointState::Q, Controls::PA)] = 0.5;
        b[(PointState::R, Controls::PD)] = 1.0;
        b[(PointState::R, Controls::DELTA_R)] = 1.0;
        Node {
            airspeed_m_s: 0.0,
            rotor_speed_rad_s: 30.0,
            x0: SVector::zeros(),
            u0: SVector::zeros(),
            a,
            b,
            x0_per_m_s: None,
            u0_per_m_s: None,
            flap: None,
        }
    }

    fn close(x: f64, y: f64) -> bool {
        (x - y).abs() < 1e-9
    }

    /// B1 held at δ: q̇ = 0 needs Pa = −2δ, u̇ = 0 a pitch θ = Pa/g; nothing else moves. With
    /// the built-in aircraft's limits (B1 ±12°, Pa and both blade pitches −15° to 40° at zero
    /// bias, Pd = 0): −2δ within [−15°, 40°] gives δ in [−20°, 7.5°], and B1's own travel
    /// [−12°, 7.5°]; the pitch 2δ/g stays far inside 20°.
    #[test]
    fn a_held_control_balanced_by_one_other_is_bounded_by_that_ones_limits() {
        let aircraft = Aircraft::default_aircraft();
        let [lo, hi] = held_range(&hover_node(), &aircraft, Controls::B1);
        let deg = f64::to_radians;
        assert!(close(lo, deg(-12.0)) && close(hi, deg(7.5)), "[{lo}, {hi}]");
    }

    /// A1 held: nothing else gives a rolling moment, so only its trim position is trimmable.
    #[test]
    fn a_held_control_nothing_balances_keeps_its_trim_position() {
        let aircraft = Aircraft::default_aircraft();
        assert_eq!(
            held_range(&hover_node(), &aircraft, Controls::A1),
            [0.0, 0.0]
        );
    }

    /// Pd held at δ: the rudder takes the whole yaw command, δr = −δ; Pa = t, B1 = −t/2 and
    /// θ = t/g are a free line that does not involve δ. The built-in aircraft's blade pitches
    /// are t − δ (left) and t + δ (right), each within [−15°, 40°]: at t = 0 only |δ| ≤ 15°,
    /// but t from 10° to 15° (Pa within its travel, B1 = −t/2 within ±12°) admits δ = ±25°,
    /// where the rudder's and Pd's own travel stop it.
    #[test]
    fn a_held_control_with_a_free_direction_left_is_bounded_through_the_polygon() {
        let aircraft = Aircraft::default_aircraft();
        let [lo, hi] = held_range(&hover_node(), &aircraft, Controls::PD);
        let deg = f64::to_radians;
        assert!(
            close(lo, deg(-25.0)) && close(hi, deg(25.0)),
            "[{lo}, {hi}]"
        );
    }

    fn limit(at_trim: f64, per_held: f64, per_free: f64, lo: f64, hi: f64) -> Limit {
        Limit {
            at_trim,
            per_held,
            per_free,
            lo,
            hi,
        }
    }

    #[test]
    fn without_a_free_direction_the_range_is_the_tightest_limit() {
        // x = 0.1 + 2δ within [-1, 1] → δ in [-0.55, 0.45]; y = δ within [-0.3, 5].
        let limits = [
            limit(0.1, 2.0, 0.0, -1.0, 1.0),
            limit(0.0, 1.0, 0.0, -0.3, 5.0),
        ];
        let (lo, hi) = feasible_interval(&limits);
        assert!(
            (lo + 0.3).abs() < 1e-12 && (hi - 0.45).abs() < 1e-12,
            "{lo} {hi}"
        );
    }

    #[test]
    fn a_free_direction_widens_the_range_as_the_polygon_allows() {
        // x = δ + t within [-1, 1], y = t within [-0.5, 0.5]: δ = x − t in [-1.5, 1.5].
        let limits = [
            limit(0.0, 1.0, 1.0, -1.0, 1.0),
            limit(0.0, 0.0, 1.0, -0.5, 0.5),
        ];
        let (lo, hi) = feasible_interval(&limits);
        assert!(
            (lo + 1.5).abs() < 1e-12 && (hi - 1.5).abs() < 1e-12,
            "{lo} {hi}"
        );
        // With t pinned (y = t within [0, 0]) it is x's own range.
        let pinned = [
            limit(0.0, 1.0, 1.0, -1.0, 1.0),
            limit(0.0, 0.0, 1.0, 0.0, 0.0),
        ];
        let (lo, hi) = feasible_interval(&pinned);
        assert!(
            (lo + 1.0).abs() < 1e-12 && (hi - 1.0).abs() < 1e-12,
            "{lo} {hi}"
        );
    }
}
