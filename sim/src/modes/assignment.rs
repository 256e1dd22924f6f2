//! The matching tools the naming and the sweep tracking share: the minimum-cost assignment
//! (Hungarian method), the relative eigenvalue distance, the modal assurance criterion, and a
//! greedy nearest-eigenvalue matching.

use super::{DISTANCE_FLOOR_PER_S, FORBIDDEN};
use nalgebra::Complex;

/// |a − b| / max(|a|, |b|, [`DISTANCE_FLOOR_PER_S`]).
pub fn relative_distance(a: Complex<f64>, b: Complex<f64>) -> f64 {
    (a - b).norm() / a.norm().max(b.norm()).max(DISTANCE_FLOOR_PER_S)
}

/// The modal assurance criterion |aᴴ b| / (|a| |b|) of two shapes: 1 for parallel vectors
/// (whatever their complex scale), 0 for orthogonal ones or a zero vector.
pub fn modal_assurance(a: &[Complex<f64>], b: &[Complex<f64>]) -> f64 {
    let dot: Complex<f64> = a.iter().zip(b).map(|(x, y)| x.conj() * y).sum();
    let na = a.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
    let nb = b.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
    if na == 0.0 || nb == 0.0 {
        0.0
    } else {
        (dot.norm() / (na * nb)).min(1.0)
    }
}

/// The minimum-cost assignment of rows to distinct columns (rows ≤ columns): for each row, its
/// column. The Hungarian method with row and column potentials (shortest augmenting paths),
/// O(rows² · columns). Non-finite costs count as forbidden (a large finite cost). Chosen over
/// a crate's Kuhn–Munkres because the costs here are real numbers (those take integer, `Ord`
/// weights) and the lists are small (≤ 20 modes).
///
/// # Panics
/// If a row is shorter than the first row or there are more rows than columns.
pub fn assignment(cost: &[Vec<f64>]) -> Vec<usize> {
    let n = cost.len();
    if n == 0 {
        return Vec::new();
    }
    let m = cost[0].len();
    assert!(
        n <= m && cost.iter().all(|r| r.len() == m),
        "assignment needs rows ≤ columns and equal rows"
    );
    let c = |i: usize, j: usize| {
        let x = cost[i][j];
        if x.is_finite() { x } else { FORBIDDEN }
    };
    // 1-based rows and columns; column 0 is the virtual start of each augmenting path.
    let mut row_pot = vec![0.0; n + 1];
    let mut col_pot = vec![0.0; m + 1];
    let mut row_of_col = vec![0usize; m + 1];
    let mut previous = vec![0usize; m + 1];
    for row in 1..=n {
        row_of_col[0] = row;
        let mut col = 0;
        let mut slack = vec![f64::INFINITY; m + 1];
        let mut visited = vec![false; m + 1];
        loop {
            visited[col] = true;
            let i = row_of_col[col];
            let mut delta = f64::INFINITY;
            let mut next = 0;
            for j in 1..=m {
                if visited[j] {
                    continue;
                }
                let reduced = c(i - 1, j - 1) - row_pot[i] - col_pot[j];
                if reduced < slack[j] {
                    slack[j] = reduced;
                    previous[j] = col;
                }
                if slack[j] < delta {
                    delta = slack[j];
                    next = j;
                }
            }
            for j in 0..=m {
                if visited[j] {
                    row_pot[row_of_col[j]] += delta;
                    col_pot[j] -= delta;
                } else {
                    slack[j] -= delta;
                }
            }
            col = next;
            if row_of_col[col] == 0 {
                break;
            }
        }
        while col != 0 {
            let back = previous[col];
            row_of_col[col] = row_of_col[back];
            col = back;
        }
    }
    let mut out = vec![0; n];
    for j in 1..=m {
        if row_of_col[j] != 0 {
            out[row_of_col[j] - 1] = j - 1;
        }
    }
    out
}

/// A one-to-one matching of `a` to `b` by distance in the complex plane, greedy over all pairs
/// (closest pair first): the (index in `a`, index in `b`) pairs, as many as the shorter list.
pub fn match_nearest(a: &[Complex<f64>], b: &[Complex<f64>]) -> Vec<(usize, usize)> {
    let mut pairs: Vec<(f64, usize, usize)> = a
        .iter()
        .enumerate()
        .flat_map(|(i, x)| {
            b.iter()
                .enumerate()
                .map(move |(j, y)| ((x - y).norm(), i, j))
        })
        .collect();
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
    let (mut used_a, mut used_b) = (vec![false; a.len()], vec![false; b.len()]);
    let mut out = Vec::with_capacity(a.len().min(b.len()));
    for (_, i, j) in pairs {
        if !used_a[i] && !used_b[j] {
            used_a[i] = true;
            used_b[j] = true;
            out.push((i, j));
        }
    }
    out
}
