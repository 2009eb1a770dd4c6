//! Order statistics: the median, percentiles and the summary every table of
//! the project quotes (median, p99, max).

/// The `q`-quantile of `sorted` (ascending) by nearest rank: the element at
/// round((len - 1) q). NaN when empty. `q` is clamped to [0, 1].
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let at = ((sorted.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
    sorted[at]
}

/// The median of `values` in any order (the upper middle element of an even
/// count, as [`percentile`] at 0.5 gives it). NaN when empty.
pub fn median(values: &[f64]) -> f64 {
    Summary::of(values).median
}

/// Count, min, median, p99 and max of a sample (NaN for an empty one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    /// How many values.
    pub count: usize,
    /// The smallest value.
    pub min: f64,
    /// The 0.5-quantile.
    pub median: f64,
    /// The 0.99-quantile.
    pub p99: f64,
    /// The largest value.
    pub max: f64,
}

impl Summary {
    /// The summary of `values` (in any order; a sorted copy is made).
    pub fn of(values: &[f64]) -> Summary {
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        Summary::of_sorted(&sorted)
    }

    /// The summary of values already in ascending order.
    pub fn of_sorted(sorted: &[f64]) -> Summary {
        Summary {
            count: sorted.len(),
            min: sorted.first().copied().unwrap_or(f64::NAN),
            median: percentile(sorted, 0.5),
            p99: percentile(sorted, 0.99),
            max: sorted.last().copied().unwrap_or(f64::NAN),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_on_known_samples() {
        let v: Vec<f64> = (1..=101).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.5), 51.0);
        assert_eq!(percentile(&v, 0.99), 100.0);
        assert_eq!(percentile(&v, 0.0), 1.0);
        assert_eq!(percentile(&v, 1.0), 101.0);
        assert_eq!(percentile(&v, 2.0), 101.0);
        assert_eq!(percentile(&v, -1.0), 1.0);
        // even count: the upper middle
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 3.0);
        assert_eq!(median(&[2.0]), 2.0);
        assert!(median(&[]).is_nan());
        let s = Summary::of(&[5.0, -1.0, 3.0]);
        assert_eq!((s.count, s.min, s.median, s.max), (3, -1.0, 3.0, 5.0));
        assert_eq!(s.p99, 5.0);
        let e = Summary::of(&[]);
        assert!(e.count == 0 && e.min.is_nan() && e.max.is_nan() && e.p99.is_nan());
    }
}
