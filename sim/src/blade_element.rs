//! The blade-element section kernel that rotor and propeller blades share: from the air
//! velocity along one blade, affine in the element's radius, to each element's force in the
//! direction of motion and normal to it.
//!
//! Per element j at radius r_j (m, any reference along the blade the caller chooses):
//! UT = a_t + r_j b_t along the direction of motion and UP = a_n + r_j b_n along the blade
//! normal (m/s), W = √(UT² + UP²), α = (θ + θ_j) − atan2(UP, UT) with θ the blade's pitch and
//! θ_j the element's twist (rad), (CL, CD) from the aerofoil at (α, W / a), CL scaled by the
//! element's lift fraction (tip loss), q = (k W) w_j with k the caller's ½ρ-based scale and
//! w_j the element's weight, then F_T = −q (CL UP + CD UT) and F_N = q (CL UT − CD UP) (N).
//!
//! The work is split in passes over a chunk of up to [`CHUNK`] elements: velocities, angle of
//! attack and Mach (branch-free, including the `atan2` and bringing an angle of attack past
//! ±π back by a turn, so the loop runs in vector lanes; an angle still outside (−π, π] is
//! wrapped after it, one element at a time), where each element falls in the aerofoil table
//! (in lanes, [`aerofoil::grid_position`]), the table lookup (one cache line per element,
//! [`Aerofoil::cell`]), and the forces (in lanes again). The passes' arrays are kept per
//! thread, not made afresh at every call. The lane
//! passes run over whole groups of [`LANES`] elements: a blade's element arrays are padded to
//! a multiple of it with elements of no weight and no lift, whose forces (zero) are computed
//! and not handed on. The kernel is compiled twice from the same source: a portable copy and,
//! on x86-64, one with AVX2/FMA enabled, chosen at run time from the CPU's features. Neither
//! copy fuses a multiply and an add (Rust never contracts `a * b + c`), so both give the same
//! bits as the scalar arithmetic written here, and the portable copy calls no library
//! function.

use crate::aerofoil::{self, Aerofoil};
use crate::angle::{wrap_pi, wrap_pi_one_turn};
use crate::fastmath;
use std::cell::Cell;
use std::f64::consts::PI;

/// Elements per group of the lane passes (four f64 in an AVX2 register).
pub const LANES: usize = 4;
/// Elements per pass (the scratch arrays' length, a multiple of [`LANES`]); a blade of more
/// is done in chunks.
pub const CHUNK: usize = 16;

/// One blade's elements, structure of arrays: radius (m), twist added to the blade pitch
/// (rad), fraction of the element carrying lift, and weight of the dynamic-pressure scale.
/// The arrays are padded to a multiple of [`LANES`] with zeros (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct BladeElements {
    len: usize,
    radius_m: Vec<f64>,
    twist_rad: Vec<f64>,
    lift: Vec<f64>,
    weight: Vec<f64>,
}

impl BladeElements {
    /// The elements from their radii, twists, lift fractions and weights (one of each per
    /// element).
    pub fn new(radius_m: Vec<f64>, twist_rad: Vec<f64>, lift: Vec<f64>, weight: Vec<f64>) -> Self {
        let len = radius_m.len();
        assert!(
            twist_rad.len() == len && lift.len() == len && weight.len() == len,
            "one radius, twist, lift fraction and weight per element"
        );
        let padded = len.div_ceil(LANES) * LANES;
        let pad = |mut v: Vec<f64>| {
            v.resize(padded, 0.0);
            v
        };
        Self {
            len,
            radius_m: pad(radius_m),
            twist_rad: pad(twist_rad),
            lift: pad(lift),
            weight: pad(weight),
        }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Each element's radius (m).
    pub fn radius_m(&self) -> &[f64] {
        &self.radius_m[..self.len]
    }

    /// Each element's twist (rad).
    pub fn twist_rad(&self) -> &[f64] {
        &self.twist_rad[..self.len]
    }

    /// Each element's lift fraction.
    pub fn lift(&self) -> &[f64] {
        &self.lift[..self.len]
    }

    /// Each element's weight.
    pub fn weight(&self) -> &[f64] {
        &self.weight[..self.len]
    }
}

/// The air velocity along one blade: UT = `along_m_s` + r `along_per_m` (direction of motion)
/// and UP = `normal_m_s` + r `normal_per_m` (blade normal), m/s and 1/s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BladeFlow {
    pub along_m_s: f64,
    pub along_per_m: f64,
    pub normal_m_s: f64,
    pub normal_per_m: f64,
    /// Blade pitch θ (rad), the elements' twist added.
    pub pitch_rad: f64,
    /// 1 / speed of sound (s/m).
    pub inv_sound_s_m: f64,
    /// Scale k of the dynamic pressure, q = k W w_j (e.g. ½ρ c Δr, kg/m²).
    pub scale: f64,
}

/// Every element's force along the direction of motion F_T and along the blade normal F_N
/// (N; see the module docs) for each of `rows` blades over the same elements, blade `row` in
/// the flow `flow(row)`: handed to `sink(row, start, F_T, F_N)` blade by blade, in runs of
/// consecutive elements (from element `start`, one slice entry each) in element order, so the
/// caller sums them in the order it always has.
pub fn section_forces(
    aerofoil: &Aerofoil,
    elements: &BladeElements,
    (rows, flow): (usize, impl Fn(usize) -> BladeFlow),
    sink: impl FnMut(usize, usize, &[f64], &[f64]),
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has the features the copy was compiled for (checked just above).
        unsafe { section_forces_avx2(aerofoil, elements, (rows, flow), sink) };
        return;
    }
    section_forces_portable(aerofoil, elements, (rows, flow), sink);
}

/// The kernel compiled for any CPU of the target.
fn section_forces_portable(
    aerofoil: &Aerofoil,
    elements: &BladeElements,
    rows: (usize, impl Fn(usize) -> BladeFlow),
    sink: impl FnMut(usize, usize, &[f64], &[f64]),
) {
    kernel(aerofoil, elements, rows, sink);
}

/// The kernel compiled with AVX2 and FMA (four lanes of f64).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn section_forces_avx2(
    aerofoil: &Aerofoil,
    elements: &BladeElements,
    rows: (usize, impl Fn(usize) -> BladeFlow),
    sink: impl FnMut(usize, usize, &[f64], &[f64]),
) {
    kernel(aerofoil, elements, rows, sink);
}

thread_local! {
    /// The lane passes' arrays, one set per thread: made (and zeroed) once, not at every call.
    /// A call takes them out and puts them back (a pointer's move each way), so that the
    /// kernel runs in the caller's frame, compiled with its CPU features, and not inside a
    /// closure handed to the thread-local.
    static SCRATCH: Cell<Option<Box<Scratch>>> = const { Cell::new(None) };
}

/// The lane passes' arrays, one entry per element of a chunk.
#[derive(Default)]
struct Scratch {
    /// UT, UP and W (m/s), α (rad) and Mach.
    flow: [[f64; CHUNK]; 5],
    /// The aerofoil cell's index (a whole number, see [`aerofoil::grid_position`]).
    cell: [f64; CHUNK],
    /// The fractions across the cell in α and in Mach, CL and CD.
    lookup: [[f64; CHUNK]; 4],
    /// F_T and F_N (N).
    force: [[f64; CHUNK]; 2],
}

#[inline(always)]
fn kernel(
    aerofoil: &Aerofoil,
    elements: &BladeElements,
    (rows, flow): (usize, impl Fn(usize) -> BladeFlow),
    mut sink: impl FnMut(usize, usize, &[f64], &[f64]),
) {
    let n = elements.len();
    let mut scratch = SCRATCH.take().unwrap_or_default();
    for row in 0..rows {
        let flow = flow(row);
        let mut start = 0;
        while start < n {
            let end = (start + CHUNK).min(n);
            // The chunk's lanes run on to the padded end (a multiple of LANES, within CHUNK).
            let lanes_end = end.div_ceil(LANES) * LANES;
            let lanes = start..lanes_end;
            chunk(
                aerofoil,
                [
                    &elements.radius_m[lanes.clone()],
                    &elements.twist_rad[lanes.clone()],
                    &elements.lift[lanes.clone()],
                    &elements.weight[lanes],
                ],
                &flow,
                &mut scratch,
                end - start,
            );
            let [ft, fn_] = &scratch.force;
            sink(row, start, &ft[..end - start], &fn_[..end - start]);
            start = end;
        }
    }
    SCRATCH.set(Some(scratch));
}

/// One chunk of at most [`CHUNK`] elements: their radii, twists, lift fractions and weights,
/// padded to whole groups of [`LANES`], of which the first `n` are real elements; their
/// forces are left in the scratch's `ft` and `fn_`.
#[inline(always)]
fn chunk(
    aerofoil: &Aerofoil,
    [radius, twist, lift, weight]: [&[f64]; 4],
    flow: &BladeFlow,
    scratch: &mut Scratch,
    n: usize,
) {
    // Every slice of the lane passes has the same whole number of groups, so that they run
    // without bounds checks and without a scalar remainder.
    let m = radius.len() / LANES * LANES;
    let (radius, twist, lift, weight) = (&radius[..m], &twist[..m], &lift[..m], &weight[..m]);
    let [ut, up, w, alpha, mach] = scratch.flow.each_mut().map(|a| &mut a[..m]);
    let [ta, tm, cl, cd] = scratch.lookup.each_mut().map(|a| &mut a[..m]);
    let [ft, fn_] = scratch.force.each_mut().map(|a| &mut a[..m]);
    let cell = &mut scratch.cell[..m];
    // Velocities, angle of attack and Mach, in lanes. An angle of attack past ±π (the blade
    // pitch added to reverse flow) is brought back by one turn; one still outside (−π, π],
    // or NaN, is flagged.
    let mut outside = false;
    for j in 0..m {
        let t = flow.along_m_s + radius[j] * flow.along_per_m;
        let p = flow.normal_m_s + radius[j] * flow.normal_per_m;
        let s = (t * t + p * p).sqrt();
        ut[j] = t;
        up[j] = p;
        w[j] = s;
        let a = wrap_pi_one_turn(flow.pitch_rad + twist[j] - fastmath::atan2(p, t));
        outside |= !(a > -PI && a <= PI);
        alpha[j] = a;
        mach[j] = s * flow.inv_sound_s_m;
    }
    if outside {
        for a in alpha.iter_mut() {
            *a = wrap_pi(*a);
        }
    }
    // Where each element falls in the aerofoil table, in lanes.
    for j in 0..m {
        (cell[j], ta[j], tm[j]) = aerofoil::grid_position(alpha[j], mach[j]);
    }
    // The lookup, one element (and one cache line) at a time; the padding is not looked up
    // (its forces, from whatever CL and CD its lanes hold, are not handed on).
    for j in 0..n {
        (cl[j], cd[j]) = aerofoil.cell(cell[j]).interpolate(ta[j], tm[j]);
    }
    // Forces, in lanes.
    for j in 0..m {
        let l = cl[j] * lift[j];
        let q = flow.scale * w[j] * weight[j];
        ft[j] = -q * (l * up[j] + cd[j] * ut[j]);
        fn_[j] = q * (l * ut[j] - cd[j] * up[j]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aerofoil::test_section;

    fn section() -> Aerofoil {
        test_section("test", 5.73, 1.4, 0.008, 0.4, 0.78, true)
    }

    /// Elements with tip loss and uneven weights: 37 (two chunks and a padded one) and 6 (one
    /// padded group and a half).
    fn blades() -> Vec<BladeElements> {
        [37, 6]
            .into_iter()
            .map(|n| {
                BladeElements::new(
                    (0..n).map(|j| 0.4 + 0.17 * j as f64).collect(),
                    (0..n).map(|j| -0.005 * j as f64).collect(),
                    (0..n).map(|j| if j + 2 >= n { 0.3 } else { 1.0 }).collect(),
                    (0..n).map(|j| 1.0 + 0.01 * j as f64).collect(),
                )
            })
            .collect()
    }

    /// Flows over the whole circle of angle of attack: reverse flow, the normal velocity
    /// dominating, both signs of each component; pitches of ±2.9 rad take the angle of attack
    /// past ±π (to be wrapped).
    fn flows() -> Vec<BladeFlow> {
        let mut v = Vec::new();
        for pitch_rad in [0.2, 2.9, -2.9] {
            for (at, bt) in [(60.0, 25.0), (-80.0, 20.0), (-150.0, -3.0), (5.0, 0.1)] {
                for (an, bn) in [(-8.0, 0.5), (12.0, -1.5), (0.0, 0.0), (-200.0, 2.0)] {
                    v.push(BladeFlow {
                        along_m_s: at,
                        along_per_m: bt,
                        normal_m_s: an,
                        normal_per_m: bn,
                        pitch_rad,
                        inv_sound_s_m: 1.0 / 340.0,
                        scale: 0.5 * 1.225 * 0.6 * 0.55,
                    });
                }
            }
        }
        v
    }

    /// Every row's forces from `run` (a copy of the kernel), checked to come blade by blade
    /// and in element order.
    fn forces(
        el: &BladeElements,
        flows: &[BladeFlow],
        run: impl FnOnce(&mut dyn FnMut(usize, usize, &[f64], &[f64])),
    ) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        run(&mut |row, start, t, p| {
            assert_eq!(row * el.len() + start, out.len(), "out of order");
            assert_eq!(t.len(), p.len());
            out.extend(t.iter().copied().zip(p.iter().copied()));
        });
        assert_eq!(out.len(), flows.len() * el.len());
        out
    }

    /// Every row's forces from the dispatched kernel, one blade per flow of `fl`.
    fn dispatched(foil: &Aerofoil, el: &BladeElements, fl: &[BladeFlow]) -> Vec<(f64, f64)> {
        forces(el, fl, |s| {
            section_forces(foil, el, (fl.len(), |k| fl[k]), s)
        })
    }

    #[test]
    fn each_element_is_the_section_at_its_own_flow() {
        // Independent of the kernel's passes: the library atan2 and the formulas element by
        // element (the fast atan2 is within 1e-8 rad of it).
        let (foil, fl) = (section(), flows());
        for el in blades() {
            let (n, got) = (el.len(), dispatched(&foil, &el, &fl));
            for (row, f) in fl.iter().enumerate() {
                for j in 0..n {
                    let (ft, fn_) = got[row * n + j];
                    let ut = f.along_m_s + el.radius_m()[j] * f.along_per_m;
                    let up = f.normal_m_s + el.radius_m()[j] * f.normal_per_m;
                    let w = ut.hypot(up);
                    let alpha = f.pitch_rad + el.twist_rad()[j] - up.atan2(ut);
                    let (cl, cd) = foil.coefficients(alpha, w / 340.0);
                    let q = f.scale * w * el.weight()[j];
                    let want_t = -q * (el.lift()[j] * cl * up + cd * ut);
                    let want_n = q * (el.lift()[j] * cl * ut - cd * up);
                    let tol = 1e-6 * q * w + 1e-12;
                    assert!((ft - want_t).abs() < tol, "{row} {j}: {ft} vs {want_t}");
                    assert!((fn_ - want_n).abs() < tol, "{row} {j}: {fn_} vs {want_n}");
                }
            }
        }
    }

    #[test]
    fn an_element_does_not_depend_on_its_chunk_or_padding() {
        // Each element alone (one lane of a padded group) gives the same bits as in its blade.
        let (foil, fl) = (section(), flows());
        for el in blades() {
            let (n, all) = (el.len(), dispatched(&foil, &el, &fl));
            for j in 0..n {
                let one = BladeElements::new(
                    vec![el.radius_m()[j]],
                    vec![el.twist_rad()[j]],
                    vec![el.lift()[j]],
                    vec![el.weight()[j]],
                );
                let alone = dispatched(&foil, &one, &fl);
                for (row, f) in alone.iter().enumerate() {
                    assert_eq!(f, &all[row * n + j], "row {row}, element {j} of {n}");
                }
            }
        }
    }

    #[test]
    fn both_compiled_copies_agree() {
        let (foil, fl) = (section(), flows());
        #[cfg(target_arch = "x86_64")]
        let vector = std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma");
        #[cfg(not(target_arch = "x86_64"))]
        let vector = false;
        let mut worst: f64 = 0.0;
        for el in blades() {
            let portable = forces(&el, &fl, |s| {
                section_forces_portable(&foil, &el, (fl.len(), |k| fl[k]), s)
            });
            let dispatched = dispatched(&foil, &el, &fl);
            #[cfg(target_arch = "x86_64")]
            let dispatched = if vector {
                // SAFETY: the features were detected above.
                forces(&el, &fl, |s| unsafe {
                    section_forces_avx2(&foil, &el, (fl.len(), |k| fl[k]), s)
                })
            } else {
                dispatched
            };
            for (a, b) in portable.iter().zip(&dispatched) {
                for (a, b) in [(a.0, b.0), (a.1, b.1)] {
                    let scale = a.abs().max(b.abs());
                    if scale > 0.0 {
                        worst = worst.max((a - b).abs() / scale);
                    }
                    assert!(a.is_finite() && b.is_finite());
                }
            }
        }
        println!("worst relative difference, portable vs vector copy ({vector}): {worst:e}");
        assert!(worst <= 1e-12, "{worst}");
    }
}
