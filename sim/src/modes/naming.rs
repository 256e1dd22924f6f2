//! Names for the modes of one list: the preferred name of a mode (the rules of the parent
//! module's doc) and unique labels (family and instance) chosen together by a minimum-cost
//! assignment, for the decoupled subsystems and for the coupled model against them.

use super::assignment::{assignment, modal_assurance, relative_distance};
use super::eigen::{raw_coupled, raw_decoupled, sort_by_frequency};
use super::{
    COUPLED_AXIS_MISMATCH_COST, COUPLED_SHAPE_WEIGHT, EXTRA_INSTANCE_COST, FORBIDDEN,
    LAST_RESORT_COST, LATERAL_STATES, LONGITUDINAL_STATES, Mode, ModeLabel, ModeName, ModesError,
    NEW_COUPLED_LABEL_COST, P, PHI, PHUGOID_MAX_FREQUENCY_RAD_S, POINT_STATES, PSI, Q, R,
    RULE_MISMATCH_COST, SLOW_REAL_ROOT_RAD_S, THETA, U, V, W, ZERO_EIGENVALUE,
};
use nalgebra::{Complex, DMatrix};

/// The modes of the state matrix `a` (n × n, n ≥ 9, first nine states as in the module doc),
/// one per real eigenvalue and per complex pair, sorted by natural frequency, with unique
/// labels (module doc: coupled modes).
pub fn modes(a: &DMatrix<f64>) -> Result<Vec<Mode>, ModesError> {
    let decoupled = decoupled_modes(a)?;
    let mut coupled = raw_coupled(a)?;
    let labels = assign_labels(&coupled, |m, l| coupled_cost(m, l, &decoupled));
    for (m, l) in coupled.iter_mut().zip(labels) {
        m.set_label(l);
    }
    sort_by_frequency(&mut coupled);
    Ok(coupled)
}

/// The modes of the decoupled longitudinal (u, w, q, θ) and lateral-directional (v, p, r, φ, ψ)
/// subsystems of `a` — the presentation of the paper's Fig. 4 — longitudinal first, each group
/// sorted by natural frequency, with unique labels. Participation and shapes refer to the nine
/// point-model states, with zeros for the other group.
pub fn decoupled_modes(a: &DMatrix<f64>) -> Result<Vec<Mode>, ModesError> {
    let mut out = raw_decoupled(a)?;
    let labels = assign_labels(&out, decoupled_cost);
    for (m, l) in out.iter_mut().zip(labels) {
        m.set_label(l);
    }
    number_by_frequency(&mut out);
    Ok(out)
}

/// Renumbers the instances of each family by increasing natural frequency (one list, no
/// sweep). The assignment's total cost does not depend on which member of a family holds which
/// instance, so this changes no family.
fn number_by_frequency(modes: &mut [Mode]) {
    for name in ModeName::ALL {
        let mut members: Vec<usize> = (0..modes.len())
            .filter(|&i| modes[i].name == name)
            .collect();
        let mut instances: Vec<u8> = members.iter().map(|&i| modes[i].instance).collect();
        instances.sort_unstable();
        members.sort_by(|&a, &b| {
            let (x, y) = (&modes[a], &modes[b]);
            x.natural_frequency_rad_s
                .total_cmp(&y.natural_frequency_rad_s)
                .then(x.eigenvalue_re.total_cmp(&y.eigenvalue_re))
        });
        for (i, k) in members.into_iter().zip(instances) {
            modes[i].instance = k;
        }
    }
}

/// The candidate labels of a list of `n` modes: every family, instances 1..=n.
fn label_universe(n: usize) -> Vec<ModeLabel> {
    let top = n.clamp(1, usize::from(u8::MAX)) as u8;
    ModeName::ALL
        .iter()
        .flat_map(|&name| (1..=top).map(move |instance| ModeLabel { name, instance }))
        .collect()
}

/// Unique labels for one list: the minimum-cost assignment of modes to labels.
fn assign_labels(modes: &[Mode], cost: impl Fn(&Mode, ModeLabel) -> f64) -> Vec<ModeLabel> {
    let labels = label_universe(modes.len());
    let table: Vec<Vec<f64>> = modes
        .iter()
        .map(|m| labels.iter().map(|&l| cost(m, l)).collect())
        .collect();
    assignment(&table).into_iter().map(|j| labels[j]).collect()
}

/// Energies |sᵢ|² of the nine point-model states and the sum over the rest of the shape.
pub(super) fn energies(shape: &[Complex<f64>]) -> ([f64; POINT_STATES], f64) {
    let mut e = [0.0; POINT_STATES];
    for (i, x) in e.iter_mut().enumerate() {
        *x = shape.get(i).map_or(0.0, |c| c.norm_sqr());
    }
    let extra = shape.iter().skip(POINT_STATES).map(|c| c.norm_sqr()).sum();
    (e, extra)
}

/// The one-list naming cost of `label` for `m`, whose `name` is its preferred name (module
/// doc: unique names).
pub(super) fn decoupled_cost(m: &Mode, label: ModeLabel) -> f64 {
    family_cost(m, label, FORBIDDEN)
}

/// [`decoupled_cost`] with `axis_mismatch` as the cost of a family of the other axis.
fn family_cost(m: &Mode, label: ModeLabel, axis_mismatch: f64) -> f64 {
    let instance = EXTRA_INSTANCE_COST * f64::from(label.instance.saturating_sub(1));
    if label.name == ModeName::Other {
        return LAST_RESORT_COST + instance;
    }
    let (e, extra) = energies(&m.shape);
    let rigid: f64 = e.iter().sum();
    if extra > rigid {
        return if label.name == ModeName::RotorInflow {
            instance
        } else {
            FORBIDDEN
        };
    }
    if rigid == 0.0 || !label.name.allows(m.is_oscillatory()) {
        return FORBIDDEN;
    }
    let longitudinal = LONGITUDINAL_STATES.iter().map(|&i| e[i]).sum::<f64>()
        >= LATERAL_STATES.iter().map(|&i| e[i]).sum::<f64>();
    let axis = match label.name.is_longitudinal() {
        Some(l) if l == longitudinal => 0.0,
        Some(_) => axis_mismatch,
        None => return FORBIDDEN,
    };
    let fit = label
        .name
        .characteristic_states()
        .iter()
        .map(|&i| e[i])
        .sum::<f64>()
        / rigid;
    let rule = if m.name == label.name {
        0.0
    } else {
        RULE_MISMATCH_COST
    };
    rule + (1.0 - fit) + instance + axis
}

/// The naming cost of `label` for the coupled mode `m` given the labelled decoupled modes
/// (module doc: coupled modes).
pub(super) fn coupled_cost(m: &Mode, label: ModeLabel, decoupled: &[Mode]) -> f64 {
    match decoupled.iter().find(|d| d.label() == label) {
        Some(d) => {
            let (e, extra) = energies(&m.shape);
            if extra > e.iter().sum::<f64>() || !label.name.allows(m.is_oscillatory()) {
                return FORBIDDEN;
            }
            let n = POINT_STATES.min(m.shape.len()).min(d.shape.len());
            relative_distance(m.eigenvalue(), d.eigenvalue())
                + COUPLED_SHAPE_WEIGHT * (1.0 - modal_assurance(&m.shape[..n], &d.shape[..n]))
        }
        None => NEW_COUPLED_LABEL_COST + family_cost(m, label, COUPLED_AXIS_MISMATCH_COST),
    }
}

/// The naming rules of the module doc. `scaled` holds |vᵢ / sᵢ| of the nine point states.
pub(super) fn name_mode(
    scaled: &[f64; POINT_STATES],
    extra_energy: f64,
    wn: f64,
    oscillatory: bool,
) -> ModeName {
    let e = scaled.map(|x| x * x);
    let rigid: f64 = e.iter().sum();
    if extra_energy > rigid {
        return ModeName::RotorInflow;
    }
    if rigid == 0.0 {
        return ModeName::Other;
    }
    let psi_largest = (0..POINT_STATES).all(|i| e[PSI] >= e[i]);
    if wn < ZERO_EIGENVALUE && psi_largest {
        return ModeName::Heading;
    }
    let longitudinal = e[U] + e[W] + e[Q] + e[THETA];
    let lateral = e[V] + e[P] + e[R] + e[PHI] + e[PSI];
    if longitudinal >= lateral {
        if oscillatory {
            if e[U] + e[THETA] > e[W] + e[Q] && wn < PHUGOID_MAX_FREQUENCY_RAD_S {
                ModeName::Phugoid
            } else {
                ModeName::ShortPeriod
            }
        } else {
            let pitch = e[Q] + e[THETA];
            if e[U] >= e[W] && e[U] >= pitch {
                ModeName::Phugoid
            } else if e[W] >= pitch {
                ModeName::HeaveSubsidence
            } else {
                ModeName::PitchSubsidence
            }
        }
    } else if oscillatory {
        ModeName::DutchRoll
    } else {
        let roll = e[P] + e[PHI];
        let yaw = e[R] + e[PSI];
        let slow = wn < SLOW_REAL_ROOT_RAD_S;
        if e[V] > roll && e[V] > yaw {
            ModeName::DutchRoll
        } else if roll >= yaw {
            if slow {
                ModeName::Spiral
            } else {
                ModeName::RollSubsidence
            }
        } else if slow && roll >= 0.1 * yaw {
            ModeName::Spiral
        } else {
            ModeName::YawSubsidence
        }
    }
}
