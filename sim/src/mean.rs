//! Means of reports of one shape (e.g. the derivative's report over a rotor revolution):
//! the [`Mean`] trait and the [`impl_mean!`](crate::impl_mean) macro that implements it for a
//! struct field by field. Floating-point quantities are averaged (a NaN stays a NaN), flags
//! OR-ed, counts and names kept from the first report.

/// A quantity with a mean over n equally weighted samples, built as the first divided by n
/// plus each other one divided by n (x₁/n + x₂/n + …, in the samples' order).
pub trait Mean {
    /// Divides the averaged parts by `n` (counts, flags and names are left as they are).
    fn divide(&mut self, n: f64);
    /// Adds `other`'s averaged parts divided by `n`; flags are OR-ed.
    fn add_divided(&mut self, other: &Self, n: f64);
}

impl Mean for f64 {
    /// As a sum started at +0 (0 + x₁/n), so that a mean of negative zeros is 0, not −0.
    fn divide(&mut self, n: f64) {
        *self = 0.0 + *self / n;
    }
    fn add_divided(&mut self, other: &Self, n: f64) {
        *self += other / n;
    }
}

impl Mean for bool {
    fn divide(&mut self, _: f64) {}
    fn add_divided(&mut self, other: &Self, _: f64) {
        *self |= *other;
    }
}

/// Counts: the first report's.
impl Mean for usize {
    fn divide(&mut self, _: f64) {}
    fn add_divided(&mut self, _: &Self, _: f64) {}
}

/// Names: the first report's.
impl Mean for String {
    fn divide(&mut self, _: f64) {}
    fn add_divided(&mut self, _: &Self, _: f64) {}
}

impl<T: Mean, const N: usize> Mean for [T; N] {
    fn divide(&mut self, n: f64) {
        divide_each(self, n);
    }
    fn add_divided(&mut self, other: &Self, n: f64) {
        add_each(self, other, n);
    }
}

/// Element by element over the first report's length (reports of one aircraft have the same
/// components).
impl<T: Mean> Mean for Vec<T> {
    fn divide(&mut self, n: f64) {
        divide_each(self, n);
    }
    fn add_divided(&mut self, other: &Self, n: f64) {
        add_each(self, other, n);
    }
}

fn divide_each<T: Mean>(xs: &mut [T], n: f64) {
    xs.iter_mut().for_each(|x| x.divide(n));
}

fn add_each<T: Mean>(xs: &mut [T], ys: &[T], n: f64) {
    xs.iter_mut().zip(ys).for_each(|(x, y)| x.add_divided(y, n));
}

/// The mean of `items` (`None` when there are none).
pub fn mean<T: Mean + Clone>(items: &[T]) -> Option<T> {
    let (first, rest) = items.split_first()?;
    let n = items.len() as f64;
    let mut acc = first.clone();
    acc.divide(n);
    for x in rest {
        acc.add_divided(x, n);
    }
    Some(acc)
}

/// Implements [`Mean`] for a struct field by field. Every field must be named: the
/// destructuring is exhaustive, so a field added to the struct and not here does not compile.
#[macro_export]
macro_rules! impl_mean {
    ($t:ty { $($field:ident),* $(,)? }) => {
        impl $crate::mean::Mean for $t {
            fn divide(&mut self, n: f64) {
                let Self { $($field),* } = self;
                $($crate::mean::Mean::divide($field, n);)*
            }
            fn add_divided(&mut self, other: &Self, n: f64) {
                let Self { $($field),* } = self;
                $($crate::mean::Mean::add_divided($field, &other.$field, n);)*
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Clone, Debug, PartialEq)]
    struct Sample {
        name: String,
        value: f64,
        flag: bool,
        count: usize,
        pair: [f64; 2],
        list: Vec<f64>,
    }
    crate::impl_mean!(Sample {
        name,
        value,
        flag,
        count,
        pair,
        list
    });

    fn sample(value: f64, flag: bool, count: usize) -> Sample {
        Sample {
            name: format!("s{count}"),
            value,
            flag,
            count,
            pair: [value, -value],
            list: vec![2.0 * value],
        }
    }

    #[test]
    fn numbers_are_averaged_flags_ored_counts_and_names_kept() {
        let m = mean(&[
            sample(1.0, false, 3),
            sample(2.0, true, 7),
            sample(6.0, false, 9),
        ])
        .unwrap();
        assert_eq!(m.value, 3.0);
        assert_eq!(m.pair, [3.0, -3.0]);
        assert_eq!(m.list, vec![6.0]);
        assert!(m.flag);
        assert_eq!(m.count, 3);
        assert_eq!(m.name, "s3");
        assert!(mean::<Sample>(&[]).is_none());
        let zeros = mean(&[sample(-0.0, false, 1), sample(-0.0, false, 2)]).unwrap();
        assert!(zeros.value.is_sign_positive(), "{}", zeros.value);
    }

    /// A NaN sample makes the mean NaN (a JSON round trip turned it into null, then failed).
    #[test]
    fn a_nan_stays_a_nan() {
        let m = mean(&[sample(1.0, false, 1), sample(f64::NAN, false, 2)]).unwrap();
        assert!(m.value.is_nan() && m.pair[0].is_nan());
        assert_eq!(m.count, 1);
    }
}
