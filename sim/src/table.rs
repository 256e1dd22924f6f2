//! Interpolated lookup tables (1-D and 2-D) with clamping at the edges, reported by a flag.
//!
//! Breakpoints are strictly increasing (checked at construction). Outside the breakpoints the
//! value at the nearest edge is returned and the lookup says so (`clamped = true`), so that a
//! caller can report that a table was driven past its data instead of silently extrapolating.
//! Lookups are allocation-free; a uniform breakpoint vector is detected at construction and then
//! indexed in O(1) (aerofoil tables over ±180° are looked up ~10⁵ times per simulated second).

use crate::validate::{self, ConfigError};

/// Locates `x` among breakpoints: the lower index, the fraction to the next point, and whether
/// `x` was outside the range (and clamped to it).
#[derive(Debug, Clone, PartialEq)]
struct Axis {
    points: Vec<f64>,
    /// `Some(1/step)` when the breakpoints are uniformly spaced.
    inv_step: Option<f64>,
}

impl Axis {
    fn new(key: &str, points: Vec<f64>) -> Result<Self, ConfigError> {
        validate::breakpoints(key, &points, 2)?;
        let n = points.len();
        let step = (points[n - 1] - points[0]) / (n - 1) as f64;
        let uniform = points
            .iter()
            .enumerate()
            .all(|(i, &p)| (p - (points[0] + step * i as f64)).abs() <= 1e-9 * step.abs().max(1.0));
        Ok(Self {
            inv_step: uniform.then_some(1.0 / step),
            points,
        })
    }

    #[inline]
    fn locate(&self, x: f64) -> (usize, f64, bool) {
        locate_in(&self.points, x, self.inv_step)
    }
}

/// Locates `x` among strictly increasing `points` (at least two): the lower index of its
/// interval, the fraction across it, and whether `x` was outside (then clamped to the nearest
/// end; NaN counts as outside the first point).
#[inline]
pub fn locate(points: &[f64], x: f64) -> (usize, f64, bool) {
    locate_in(points, x, None)
}

/// As [`locate`], indexing in O(1) when the points are uniform with `1/step = inv_step`.
#[inline]
fn locate_in(p: &[f64], x: f64, inv_step: Option<f64>) -> (usize, f64, bool) {
    let n = p.len();
    if x.is_nan() {
        return (0, 0.0, true);
    }
    if x <= p[0] {
        return (0, 0.0, x < p[0]);
    }
    if x >= p[n - 1] {
        return (n - 2, 1.0, x > p[n - 1]);
    }
    let i = match inv_step {
        Some(inv) => (((x - p[0]) * inv) as usize).min(n - 2),
        None => p.partition_point(|&b| b <= x).saturating_sub(1).min(n - 2),
    };
    (i, (x - p[i]) / (p[i + 1] - p[i]), false)
}

/// The result of a lookup: the interpolated value and whether an input was clamped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lookup {
    pub value: f64,
    pub clamped: bool,
}

/// Where a value falls among a [`Table1`]'s breakpoints: the interval's lower index, the
/// fraction across it and whether the value was clamped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Position {
    i: usize,
    f: f64,
    clamped: bool,
}

/// A piecewise-linear function of one variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Table1 {
    x: Axis,
    y: Vec<f64>,
}

impl Table1 {
    /// Builds a table; `key` names the table in errors (`key.x`, `key.y`).
    pub fn new(key: &str, x: Vec<f64>, y: Vec<f64>) -> Result<Self, ConfigError> {
        let x = Axis::new(&validate::key(key, "x"), x)?;
        if y.len() != x.points.len() {
            return Err(ConfigError::invalid(
                key,
                format!("{} breakpoints but {} values", x.points.len(), y.len()),
            ));
        }
        validate::all_in_range(&validate::key(key, "y"), &y, -1e12, 1e12)?;
        Ok(Self { x, y })
    }

    /// Interpolated value at `x`, clamped at the edges.
    #[inline]
    pub fn lookup(&self, x: f64) -> Lookup {
        self.at_position(self.position(x))
    }

    /// Where `x` falls among the breakpoints, for [`Table1::at_position`] of this table and of
    /// every other on the same breakpoints (one search for several tables of one variable).
    #[inline]
    pub fn position(&self, x: f64) -> Position {
        let (i, f, clamped) = self.x.locate(x);
        Position { i, f, clamped }
    }

    /// The interpolated value at a position found by [`Table1::position`] on these
    /// breakpoints (the value at `x` when the position is that of `x`).
    #[inline]
    pub fn at_position(&self, p: Position) -> Lookup {
        let Position { i, f, clamped } = p;
        Lookup {
            value: self.y[i] + f * (self.y[i + 1] - self.y[i]),
            clamped,
        }
    }

    /// Interpolated value at `x`, clamped at the edges (flag dropped).
    #[inline]
    pub fn at(&self, x: f64) -> f64 {
        self.lookup(x).value
    }

    /// The breakpoints.
    pub fn x(&self) -> &[f64] {
        &self.x.points
    }

    /// The values at the breakpoints.
    pub fn y(&self) -> &[f64] {
        &self.y
    }
}

/// A bilinear function of two variables, `z[i][j]` at `(x[i], y[j])`.
#[derive(Debug, Clone, PartialEq)]
pub struct Table2 {
    x: Axis,
    y: Axis,
    /// Row-major, `x` outer.
    z: Vec<f64>,
}

impl Table2 {
    /// Builds a table from rows `z[i]` (one per `x[i]`, each with one value per `y[j]`).
    pub fn new(key: &str, x: Vec<f64>, y: Vec<f64>, z: Vec<Vec<f64>>) -> Result<Self, ConfigError> {
        let x = Axis::new(&validate::key(key, "x"), x)?;
        let y = Axis::new(&validate::key(key, "y"), y)?;
        if z.len() != x.points.len() {
            return Err(ConfigError::invalid(
                key,
                format!(
                    "{} rows expected (one per x), found {}",
                    x.points.len(),
                    z.len()
                ),
            ));
        }
        let mut flat = Vec::with_capacity(x.points.len() * y.points.len());
        for (i, row) in z.iter().enumerate() {
            if row.len() != y.points.len() {
                return Err(ConfigError::invalid(
                    format!("{key}[{i}]"),
                    format!(
                        "{} values expected (one per y), found {}",
                        y.points.len(),
                        row.len()
                    ),
                ));
            }
            validate::all_in_range(&format!("{key}[{i}]"), row, -1e12, 1e12)?;
            flat.extend_from_slice(row);
        }
        Ok(Self { x, y, z: flat })
    }

    /// Bilinear value at `(x, y)`, clamped at the edges.
    #[inline]
    pub fn lookup(&self, x: f64, y: f64) -> Lookup {
        let (i, fx, cx) = self.x.locate(x);
        let (j, fy, cy) = self.y.locate(y);
        let ny = self.y.points.len();
        let z00 = self.z[i * ny + j];
        let z01 = self.z[i * ny + j + 1];
        let z10 = self.z[(i + 1) * ny + j];
        let z11 = self.z[(i + 1) * ny + j + 1];
        let a = z00 + fy * (z01 - z00);
        let b = z10 + fy * (z11 - z10);
        Lookup {
            value: a + fx * (b - a),
            clamped: cx || cy,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn exact_at_nodes_linear_between_clamped_outside() {
        let t = Table1::new("t", vec![0.0, 1.0, 3.0], vec![0.0, 2.0, -2.0]).unwrap();
        assert_eq!(
            t.lookup(1.0),
            Lookup {
                value: 2.0,
                clamped: false
            }
        );
        assert_relative_eq!(t.at(0.5), 1.0);
        assert_relative_eq!(t.at(2.0), 0.0);
        assert_eq!(
            t.lookup(5.0),
            Lookup {
                value: -2.0,
                clamped: true
            }
        );
        assert_eq!(
            t.lookup(-1.0),
            Lookup {
                value: 0.0,
                clamped: true
            }
        );
    }

    #[test]
    fn uniform_and_nonuniform_axes_agree() {
        let xs: Vec<f64> = (0..=36).map(|i| -180.0 + 10.0 * i as f64).collect();
        let ys: Vec<f64> = xs.iter().map(|x| (x * 0.0174).sin()).collect();
        let uni = Table1::new("u", xs.clone(), ys.clone()).unwrap();
        assert!(uni.x.inv_step.is_some());
        let mut xs2 = xs.clone();
        xs2[1] += 1e-3; // break uniformity
        let non = Table1::new("n", xs2, ys).unwrap();
        assert!(non.x.inv_step.is_none());
        for k in 0..100 {
            let x = -175.0 + 3.5 * k as f64;
            assert_relative_eq!(uni.at(x), non.at(x), epsilon = 1e-3);
        }
    }

    #[test]
    fn bilinear_is_exact_for_bilinear_function() {
        let f = |x: f64, y: f64| 1.0 + 2.0 * x - 3.0 * y + 0.5 * x * y;
        let xs = vec![0.0, 1.0, 2.5];
        let ys = vec![-1.0, 0.0, 4.0];
        let z = xs
            .iter()
            .map(|&x| ys.iter().map(|&y| f(x, y)).collect())
            .collect();
        let t = Table2::new("t", xs, ys, z).unwrap();
        for (x, y) in [(0.3, -0.2), (1.7, 3.1), (2.5, 4.0)] {
            let l = t.lookup(x, y);
            assert_relative_eq!(l.value, f(x, y), epsilon = 1e-12);
            assert!(!l.clamped);
        }
        assert!(t.lookup(3.0, 0.0).clamped);
    }

    #[test]
    fn bad_tables_are_refused_with_key() {
        let e = Table1::new("wing.cl", vec![0.0, 0.0], vec![1.0, 2.0]).unwrap_err();
        assert_eq!(e.key(), Some("wing.cl.x[1]"));
        let e = Table1::new("wing.cl", vec![0.0, 1.0], vec![1.0]).unwrap_err();
        assert_eq!(e.key(), Some("wing.cl"));
        let e = Table1::new("wing.cl", vec![0.0, 1.0], vec![1.0, f64::NAN]).unwrap_err();
        assert_eq!(e.key(), Some("wing.cl.y[1]"));
    }
}
