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
//! The work is split in three passes over a chunk of up to [`CHUNK`] elements: velocities,
//! angle of attack and Mach (branch-free, including the `atan2`, so the loop runs in vector
//! lanes), the aerofoil lookup (one gather per element), and the forces (in lanes again). The
//! kernel is compiled twice from the same source: a portable copy and, on x86-64, one with
//! AVX2/FMA enabled, chosen at run time from the CPU's features. Neither copy fuses a
//! multiply and an add (Rust never contracts `a * b + c`), so both give the same bits as the
//! scalar arithmetic written here, and the portable copy calls no library function.

use crate::aerofoil::Aerofoil;
use crate::fastmath;

/// Elements per pass (the scratch arrays' length); a blade of more is done in chunks.
pub const CHUNK: usize = 16;

/// One blade's elements, structure of arrays: radius (m), twist added to the blade pitch
/// (rad), fraction of the element carrying lift, and weight of the dynamic-pressure scale.
#[derive(Debug, Clone, PartialEq)]
pub struct BladeElements {
    pub radius_m: Vec<f64>,
    pub twist_rad: Vec<f64>,
    pub lift: Vec<f64>,
    pub weight: Vec<f64>,
}

impl BladeElements {
    /// Number of elements.
    pub fn len(&self) -> usize {
        self.radius_m.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.radius_m.is_empty()
    }
}

/// The air velocity along one blade: UT = `along_m_s` + r `along_per_m` (direction of motion)
/// and UP = `normal_m_s` + r `normal_per_m` (blade normal), m/s and 1/s.
#[derive(Debug, Clone, Copy, PartialEq)]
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
/// (N; see the module docs), handed to `sink(j, F_T, F_N)` in element order, so the caller
/// sums them in the order it always has.
pub fn section_forces(
    aerofoil: &Aerofoil,
    elements: &BladeElements,
    flow: &BladeFlow,
    sink: impl FnMut(usize, f64, f64),
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has the features the copy was compiled for (checked just above).
        unsafe { section_forces_avx2(aerofoil, elements, flow, sink) };
        return;
    }
    section_forces_portable(aerofoil, elements, flow, sink);
}

/// The kernel compiled for any CPU of the target.
fn section_forces_portable(
    aerofoil: &Aerofoil,
    elements: &BladeElements,
    flow: &BladeFlow,
    sink: impl FnMut(usize, f64, f64),
) {
    kernel(aerofoil, elements, flow, sink);
}

/// The kernel compiled with AVX2 and FMA (four lanes of f64).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn section_forces_avx2(
    aerofoil: &Aerofoil,
    elements: &BladeElements,
    flow: &BladeFlow,
    sink: impl FnMut(usize, f64, f64),
) {
    kernel(aerofoil, elements, flow, sink);
}

#[inline(always)]
fn kernel(
    aerofoil: &Aerofoil,
    elements: &BladeElements,
    flow: &BladeFlow,
    mut sink: impl FnMut(usize, f64, f64),
) {
    let n = elements.len();
    let mut start = 0;
    while start < n {
        let end = (start + CHUNK).min(n);
        chunk(
            aerofoil,
            &elements.radius_m[start..end],
            &elements.twist_rad[start..end],
            &elements.lift[start..end],
            &elements.weight[start..end],
            flow,
            start,
            &mut sink,
        );
        start = end;
    }
}

/// One chunk of at most [`CHUNK`] elements (all slices of one length).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn chunk(
    aerofoil: &Aerofoil,
    radius: &[f64],
    twist: &[f64],
    lift: &[f64],
    weight: &[f64],
    flow: &BladeFlow,
    start: usize,
    sink: &mut impl FnMut(usize, f64, f64),
) {
    let n = radius.len();
    let mut ut = [0.0; CHUNK];
    let mut up = [0.0; CHUNK];
    let mut w = [0.0; CHUNK];
    let mut alpha = [0.0; CHUNK];
    let mut mach = [0.0; CHUNK];
    // Velocities, angle of attack and Mach, in lanes.
    for j in 0..n {
        let t = flow.along_m_s + radius[j] * flow.along_per_m;
        let p = flow.normal_m_s + radius[j] * flow.normal_per_m;
        let s = (t * t + p * p).sqrt();
        ut[j] = t;
        up[j] = p;
        w[j] = s;
        alpha[j] = flow.pitch_rad + twist[j] - fastmath::atan2(p, t);
        mach[j] = s * flow.inv_sound_s_m;
    }
    // The aerofoil lookup, one element at a time.
    let mut cl = [0.0; CHUNK];
    let mut cd = [0.0; CHUNK];
    for j in 0..n {
        (cl[j], cd[j]) = aerofoil.coefficients(alpha[j], mach[j]);
    }
    // Forces, in lanes.
    let mut ft = [0.0; CHUNK];
    let mut fn_ = [0.0; CHUNK];
    for j in 0..n {
        let l = cl[j] * lift[j];
        let q = flow.scale * w[j] * weight[j];
        ft[j] = -q * (l * up[j] + cd[j] * ut[j]);
        fn_[j] = q * (l * ut[j] - cd[j] * up[j]);
    }
    for j in 0..n {
        sink(start + j, ft[j], fn_[j]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aerofoil::RawAerofoil;

    fn section() -> Aerofoil {
        let raw: RawAerofoil = toml::from_str(
            r#"
            kind = "parametric"
            name = "test"
            lift_slope_per_rad = 5.73
            cl_max = 1.4
            cd0 = 0.008
            cd_cl2 = 0.4
            cd_max = 2.0
            mach_drag_divergence = 0.78
            "#,
        )
        .unwrap();
        Aerofoil::from_raw("aerofoil[0]", &raw).unwrap()
    }

    /// 37 elements (more than two chunks), with tip loss and uneven weights.
    fn blade() -> BladeElements {
        let n = 37;
        BladeElements {
            radius_m: (0..n).map(|j| 0.4 + 0.17 * j as f64).collect(),
            twist_rad: (0..n).map(|j| -0.005 * j as f64).collect(),
            lift: (0..n).map(|j| if j + 2 >= n { 0.3 } else { 1.0 }).collect(),
            weight: (0..n).map(|j| 1.0 + 0.01 * j as f64).collect(),
        }
    }

    /// Flows over the whole circle of angle of attack: reverse flow, the normal velocity
    /// dominating, both signs of each component.
    fn flows() -> Vec<BladeFlow> {
        let mut v = Vec::new();
        for (at, bt) in [(60.0, 25.0), (-80.0, 20.0), (-150.0, -3.0), (5.0, 0.1)] {
            for (an, bn) in [(-8.0, 0.5), (12.0, -1.5), (0.0, 0.0), (-200.0, 2.0)] {
                v.push(BladeFlow {
                    along_m_s: at,
                    along_per_m: bt,
                    normal_m_s: an,
                    normal_per_m: bn,
                    pitch_rad: 0.2,
                    inv_sound_s_m: 1.0 / 340.0,
                    scale: 0.5 * 1.225 * 0.6 * 0.55,
                });
            }
        }
        v
    }

    #[test]
    fn each_element_is_the_section_at_its_own_flow() {
        // Independent of the kernel's passes: the library atan2 and the formulas element by
        // element (the fast atan2 is within 1e-8 rad of it).
        let (foil, el) = (section(), blade());
        let n = el.len();
        for f in flows() {
            let (mut ft, mut fn_) = (vec![0.0; n], vec![0.0; n]);
            section_forces(&foil, &el, &f, |j, t, p| (ft[j], fn_[j]) = (t, p));
            for j in 0..n {
                let ut = f.along_m_s + el.radius_m[j] * f.along_per_m;
                let up = f.normal_m_s + el.radius_m[j] * f.normal_per_m;
                let w = ut.hypot(up);
                let alpha = f.pitch_rad + el.twist_rad[j] - up.atan2(ut);
                let (cl, cd) = foil.coefficients(alpha, w / 340.0);
                let q = f.scale * w * el.weight[j];
                let want_t = -q * (el.lift[j] * cl * up + cd * ut);
                let want_n = q * (el.lift[j] * cl * ut - cd * up);
                let tol = 1e-6 * q * w + 1e-12;
                assert!((ft[j] - want_t).abs() < tol, "{j}: {} vs {want_t}", ft[j]);
                assert!((fn_[j] - want_n).abs() < tol, "{j}: {} vs {want_n}", fn_[j]);
            }
        }
    }

    #[test]
    fn both_compiled_copies_agree() {
        let (foil, el) = (section(), blade());
        let n = el.len();
        #[cfg(target_arch = "x86_64")]
        let vector = std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma");
        #[cfg(not(target_arch = "x86_64"))]
        let vector = false;
        for f in flows() {
            let (mut t0, mut n0) = (vec![0.0; n], vec![0.0; n]);
            let (mut t1, mut n1) = (vec![0.0; n], vec![0.0; n]);
            section_forces_portable(&foil, &el, &f, |j, t, p| (t0[j], n0[j]) = (t, p));
            section_forces(&foil, &el, &f, |j, t, p| (t1[j], n1[j]) = (t, p));
            #[cfg(target_arch = "x86_64")]
            if vector {
                // SAFETY: the features were detected above.
                unsafe { section_forces_avx2(&foil, &el, &f, |j, t, p| (t1[j], n1[j]) = (t, p)) };
            }
            for (a, b) in t0.iter().chain(&n0).zip(t1.iter().chain(&n1)) {
                assert!(
                    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()),
                    "portable {a} vs dispatched {b} (vector copy: {vector})"
                );
            }
        }
    }
}
