//! Modes over a sweep of state matrices (e.g. over airspeed): roots matched between
//! neighbouring points, branches of continuations, coalescence / split / regrouping events, and
//! one label per branch (the parent module's doc: over a sweep).

use super::assignment::{assignment, modal_assurance, relative_distance};
use super::eigen::{raw_coupled, raw_decoupled};
use super::naming::{coupled_cost, decoupled_cost};
use super::{Mode, ModeLabel, ModeName, ModesError};
#[cfg(doc)]
use super::{decoupled_modes, modes};
use nalgebra::{Complex, DMatrix};
use serde::Serialize;
use std::collections::{BTreeSet, HashSet};

/// Which list of a sweep point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Analysis {
    /// The full (coupled) state matrix.
    Coupled,
    /// The decoupled longitudinal and lateral-directional subsystems.
    Decoupled,
}

impl Analysis {
    pub fn as_str(self) -> &'static str {
        match self {
            Analysis::Coupled => "coupled",
            Analysis::Decoupled => "decoupled",
        }
    }
}

/// How branches end and begin between two neighbouring points (module doc: over a sweep).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackEventKind {
    /// Two real roots become one complex pair.
    Coalescence,
    /// A complex pair becomes two real roots.
    Split,
    /// Any other regrouping of roots between modes.
    Regrouping,
}

impl TrackEventKind {
    pub fn as_str(self) -> &'static str {
        match self {
            TrackEventKind::Coalescence => "coalescence",
            TrackEventKind::Split => "split",
            TrackEventKind::Regrouping => "regrouping",
        }
    }
}

/// A coalescence, split or regrouping between sweep points `index` and `index + 1`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackEvent {
    pub analysis: Analysis,
    pub kind: TrackEventKind,
    /// The point before the event; the event lies between it and the next.
    pub index: usize,
    /// The modes involved at `index`, by their labels there.
    pub before: Vec<ModeLabel>,
    /// The modes involved at `index + 1`.
    pub after: Vec<ModeLabel>,
}

/// The two lists of one sweep point.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    /// Modes of the coupled model, as [`modes`] orders them.
    pub coupled: Vec<Mode>,
    /// Modes of the decoupled subsystems, as [`decoupled_modes`] orders them.
    pub decoupled: Vec<Mode>,
}

/// The modes of a sweep, named along their branches (module doc: over a sweep).
#[derive(Debug)]
pub struct Sweep {
    /// One entry per input point; [`ModesError::Missing`] where no matrix was given.
    pub points: Vec<Result<SweepPoint, ModesError>>,
    /// Every coalescence, split and regrouping, decoupled lists first, each in sweep order.
    pub events: Vec<TrackEvent>,
}

/// The coupled and decoupled modes of every matrix of a sweep (in sweep order, e.g. by
/// airspeed), each mode keeping one label along its branch, labels unique in every list.
pub fn sweep(matrices: &[Option<&DMatrix<f64>>]) -> Sweep {
    let decoupled: Vec<Result<Vec<Mode>, ModesError>> = matrices
        .iter()
        .map(|a| a.ok_or(ModesError::Missing).and_then(raw_decoupled))
        .collect();
    let coupled: Vec<Result<Vec<Mode>, ModesError>> = matrices
        .iter()
        .map(|a| a.ok_or(ModesError::Missing).and_then(raw_coupled))
        .collect();
    // A point is usable when both analyses succeeded.
    let usable = |k: usize| decoupled[k].is_ok() && coupled[k].is_ok();
    let lists_d: Vec<Option<&[Mode]>> = (0..matrices.len())
        .map(|k| usable(k).then(|| decoupled[k].as_deref().unwrap_or(&[])))
        .collect();
    let (labels_d, mut events) = track(
        &lists_d,
        &|_: usize, m: &Mode, l: ModeLabel| decoupled_cost(m, l),
        Analysis::Decoupled,
    );
    let named_d: Vec<Option<Vec<Mode>>> = lists_d
        .iter()
        .zip(&labels_d)
        .map(|(list, labels)| {
            list.zip(labels.as_ref()).map(|(list, labels)| {
                let mut out = list.to_vec();
                for (m, &l) in out.iter_mut().zip(labels) {
                    m.set_label(l);
                }
                out
            })
        })
        .collect();
    let lists_c: Vec<Option<&[Mode]>> = (0..matrices.len())
        .map(|k| usable(k).then(|| coupled[k].as_deref().unwrap_or(&[])))
        .collect();
    let coupled_cost_at =
        |k: usize, m: &Mode, l: ModeLabel| coupled_cost(m, l, named_d[k].as_deref().unwrap_or(&[]));
    let (labels_c, events_c) = track(&lists_c, &coupled_cost_at, Analysis::Coupled);
    events.extend(events_c);
    let points = (0..matrices.len())
        .map(|k| {
            decoupled[k].as_ref().map_err(Clone::clone)?;
            coupled[k].as_ref().map_err(Clone::clone)?;
            let mut c = lists_c[k].unwrap_or(&[]).to_vec();
            for (m, &l) in c.iter_mut().zip(labels_c[k].as_deref().unwrap_or(&[])) {
                m.set_label(l);
            }
            Ok(SweepPoint {
                coupled: c,
                decoupled: named_d[k].clone().unwrap_or_default(),
            })
        })
        .collect();
    Sweep { points, events }
}

/// A root of a list: eigenvalue, shape, the mode it belongs to.
struct Root {
    lambda: Complex<f64>,
    shape: Vec<Complex<f64>>,
    mode: usize,
}

/// Both members of every pair and every real root of a list.
fn roots(list: &[Mode]) -> Vec<Root> {
    let mut out = Vec::with_capacity(2 * list.len());
    for (i, m) in list.iter().enumerate() {
        out.push(Root {
            lambda: m.eigenvalue(),
            shape: m.shape.clone(),
            mode: i,
        });
        if m.is_oscillatory() {
            out.push(Root {
                lambda: m.eigenvalue().conj(),
                shape: m.shape.iter().map(|c| c.conj()).collect(),
                mode: i,
            });
        }
    }
    out
}

/// The one-to-one matching of the roots of `a` to those of `b` (as many as the shorter list)
/// by relative distance plus 1 − MAC: (root of a, root of b).
fn match_roots(a: &[Root], b: &[Root]) -> Vec<(usize, usize)> {
    let cost = |x: &Root, y: &Root| {
        relative_distance(x.lambda, y.lambda) + (1.0 - modal_assurance(&x.shape, &y.shape))
    };
    if a.len() <= b.len() {
        let table: Vec<Vec<f64>> = a
            .iter()
            .map(|x| b.iter().map(|y| cost(x, y)).collect())
            .collect();
        assignment(&table).into_iter().enumerate().collect()
    } else {
        let table: Vec<Vec<f64>> = b
            .iter()
            .map(|y| a.iter().map(|x| cost(x, y)).collect())
            .collect();
        assignment(&table)
            .into_iter()
            .enumerate()
            .map(|(j, i)| (i, j))
            .collect()
    }
}

/// Largest relative eigenvalue move ([`relative_distance`]) between neighbouring points that
/// still counts as a continuation: beyond it the root has moved by more than its own size, and
/// a one-to-one match says nothing about which mode it became (module doc: over a sweep).
pub const MAX_CONTINUATION_MOVE: f64 = 1.0;

/// A branch: its members (point, mode index), one per point, at consecutive points.
struct Branch {
    members: Vec<(usize, usize)>,
}

impl Branch {
    fn start(&self) -> usize {
        self.members[0].0
    }
    fn end(&self) -> usize {
        self.members[self.members.len() - 1].0
    }
}

/// Names the lists of a sweep along their branches (module doc); `None` lists break every
/// branch. Returns the labels of every list, in its order, and the events.
fn track(
    lists: &[Option<&[Mode]>],
    cost: &dyn Fn(usize, &Mode, ModeLabel) -> f64,
    analysis: Analysis,
) -> (Vec<Option<Vec<ModeLabel>>>, Vec<TrackEvent>) {
    let mut next_of: Vec<Vec<Option<usize>>> = lists
        .iter()
        .map(|l| vec![None; l.map_or(0, <[Mode]>::len)])
        .collect();
    // Event links: (point, mode) before → mode at the next point, and the raw events.
    let mut linked: HashSet<((usize, usize), usize)> = HashSet::new();
    let mut raw_events: Vec<(TrackEventKind, usize, Vec<usize>, Vec<usize>)> = Vec::new();
    for k in 0..lists.len().saturating_sub(1) {
        let (Some(a), Some(b)) = (lists[k], lists[k + 1]) else {
            continue;
        };
        let (ra, rb) = (roots(a), roots(b));
        // The bipartite graph of modes linked by a matched root, as connected components.
        let mut succ: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); a.len()];
        let mut pred: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); b.len()];
        for (x, y) in match_roots(&ra, &rb) {
            succ[ra[x].mode].insert(rb[y].mode);
            pred[rb[y].mode].insert(ra[x].mode);
        }
        let mut seen_a = vec![false; a.len()];
        for start in 0..a.len() {
            if seen_a[start] || succ[start].is_empty() {
                continue;
            }
            let (mut ia, mut ib) = (BTreeSet::from([start]), BTreeSet::new());
            let mut frontier = vec![start];
            while let Some(i) = frontier.pop() {
                seen_a[i] = true;
                for &j in &succ[i] {
                    if ib.insert(j) {
                        for &i2 in &pred[j] {
                            if ia.insert(i2) {
                                frontier.push(i2);
                            }
                        }
                    }
                }
            }
            let ia: Vec<usize> = ia.into_iter().collect();
            let ib: Vec<usize> = ib.into_iter().collect();
            let osc = |list: &[Mode], i: &usize| list[*i].is_oscillatory();
            let kind = match (ia.as_slice(), ib.as_slice()) {
                ([i], [j])
                    if a[*i].is_oscillatory() == b[*j].is_oscillatory()
                        && relative_distance(a[*i].eigenvalue(), b[*j].eigenvalue())
                            < MAX_CONTINUATION_MOVE =>
                {
                    next_of[k][*i] = Some(*j);
                    continue;
                }
                ([_, _], [j]) if b[*j].is_oscillatory() && !ia.iter().any(|i| osc(a, i)) => {
                    TrackEventKind::Coalescence
                }
                ([i], [_, _]) if a[*i].is_oscillatory() && !ib.iter().any(|j| osc(b, j)) => {
                    TrackEventKind::Split
                }
                _ => TrackEventKind::Regrouping,
            };
            for &i in &ia {
                for &j in &ib {
                    linked.insert(((k, i), j));
                }
            }
            raw_events.push((kind, k, ia, ib));
        }
    }
    // Branches: chains of continuations.
    let mut has_prev: Vec<Vec<bool>> = next_of.iter().map(|n| vec![false; n.len()]).collect();
    for k in 0..next_of.len() {
        for j in next_of[k].iter().flatten() {
            has_prev[k + 1][*j] = true;
        }
    }
    let mut branches: Vec<Branch> = Vec::new();
    for (k, starts) in has_prev.iter().enumerate() {
        for (i, &continued) in starts.iter().enumerate() {
            if continued {
                continue;
            }
            let mut members = vec![(k, i)];
            let (mut kk, mut ii) = (k, i);
            while let Some(j) = next_of[kk][ii] {
                kk += 1;
                ii = j;
                members.push((kk, ii));
            }
            branches.push(Branch { members });
        }
    }
    // Longest first, then by start (the order of construction breaks remaining ties).
    let mut order: Vec<usize> = (0..branches.len()).collect();
    order.sort_by(|&x, &y| {
        let (bx, by) = (&branches[x], &branches[y]);
        by.members
            .len()
            .cmp(&bx.members.len())
            .then(bx.start().cmp(&by.start()))
    });
    let longest = lists
        .iter()
        .map(|l| l.map_or(0, <[Mode]>::len))
        .max()
        .unwrap_or(0);
    let mut label_of: Vec<Option<ModeLabel>> = vec![None; branches.len()];
    for &b in &order {
        let branch = &branches[b];
        let taken = |label: ModeLabel| {
            branches.iter().enumerate().any(|(o, other)| {
                if label_of[o] != Some(label) {
                    return false;
                }
                let overlap = branch.start() <= other.end() && other.start() <= branch.end();
                let (first, last) = (
                    branch.members[0],
                    *branch.members.last().unwrap_or(&branch.members[0]),
                );
                let (o_first, o_last) = (
                    other.members[0],
                    *other.members.last().unwrap_or(&other.members[0]),
                );
                let after =
                    other.end() + 1 == branch.start() && !linked.contains(&(o_last, first.1));
                let before =
                    branch.end() + 1 == other.start() && !linked.contains(&(last, o_first.1));
                overlap || after || before
            })
        };
        let mut best: Option<(f64, ModeLabel)> = None;
        for name in ModeName::ALL {
            let mut instance: u8 = 1;
            loop {
                let label = ModeLabel { name, instance };
                if !taken(label) {
                    let total: f64 = branch
                        .members
                        .iter()
                        .map(|&(k, i)| cost(k, &lists[k].unwrap_or(&[])[i], label))
                        .sum();
                    if best.is_none_or(|(c, _)| total < c) {
                        best = Some((total, label));
                    }
                }
                // Every instance up to the longest list is a candidate (a coupled mode may fit
                // a decoupled mode's higher instance best); beyond it only the first free one.
                if (usize::from(instance) >= longest.max(1) && !taken(label)) || instance == u8::MAX
                {
                    break;
                }
                instance += 1;
            }
        }
        label_of[b] = best.map(|(_, l)| l);
    }
    let mut labels: Vec<Option<Vec<ModeLabel>>> = lists
        .iter()
        .map(|l| {
            l.map(|l| {
                vec![
                    ModeLabel {
                        name: ModeName::Other,
                        instance: 1
                    };
                    l.len()
                ]
            })
        })
        .collect();
    for (b, branch) in branches.iter().enumerate() {
        if let Some(label) = label_of[b] {
            for &(k, i) in &branch.members {
                if let Some(l) = labels[k].as_mut() {
                    l[i] = label;
                }
            }
        }
    }
    let events = raw_events
        .into_iter()
        .map(|(kind, index, ia, ib)| {
            let at = |k: usize, idx: &[usize]| -> Vec<ModeLabel> {
                idx.iter()
                    .filter_map(|&i| labels[k].as_ref().map(|l| l[i]))
                    .collect()
            };
            TrackEvent {
                analysis,
                kind,
                index,
                before: at(index, &ia),
                after: at(index + 1, &ib),
            }
        })
        .collect();
    (labels, events)
}
