//! A histogram of times on logarithmic bins (about 1.2 % wide): the tick
//! and solve times of millions of control periods in a few kilobytes, and
//! mergeable, so that the percentiles of a campaign split into shards are
//! those of the whole.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Bins per decade.
const PER_DECADE: f64 = 200.0;

/// Counts of values (us) per logarithmic bin, and the exact extremes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LogHistogram {
    /// Bin index (round(PER_DECADE log10 v)) to count.
    bins: BTreeMap<i32, u64>,
    /// Values seen.
    pub count: u64,
    /// The largest value seen.
    pub max: f64,
}

impl LogHistogram {
    /// Counts `value` (values at or below 1e-3 share the lowest bin; a
    /// non-finite value is not counted).
    pub fn add(&mut self, value: f64) {
        if !value.is_finite() {
            return;
        }
        let bin = (value.max(1e-3).log10() * PER_DECADE).round() as i32;
        *self.bins.entry(bin).or_default() += 1;
        self.count += 1;
        self.max = self.max.max(value);
    }

    /// Adds every count of `other`.
    pub fn merge(&mut self, other: &LogHistogram) {
        for (bin, n) in &other.bins {
            *self.bins.entry(*bin).or_default() += n;
        }
        self.count += other.count;
        self.max = self.max.max(other.max);
    }

    /// The q-quantile (0 to 1), to the bin's width; 0 when empty.
    pub fn quantile(&self, q: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let rank = ((q * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut seen = 0;
        for (bin, n) in &self.bins {
            seen += n;
            if seen >= rank {
                return 10f64.powf(*bin as f64 / PER_DECADE).min(self.max);
            }
        }
        self.max
    }
}

#[cfg(test)]
mod tests {
    use super::LogHistogram;

    #[test]
    fn quantiles_are_within_a_bin_and_merging_equals_adding_everything() {
        let values: Vec<f64> = (1..=1000).map(|i| i as f64 * 0.37).collect();
        let (mut all, mut a, mut b) = Default::default();
        for (i, v) in values.iter().enumerate() {
            LogHistogram::add(&mut all, *v);
            if i % 3 == 0 {
                LogHistogram::add(&mut a, *v)
            } else {
                LogHistogram::add(&mut b, *v)
            }
        }
        let mut merged: LogHistogram = a;
        merged.merge(&b);
        assert_eq!(merged, all);
        let all: LogHistogram = all;
        for (q, exact) in [(0.5, 185.0), (0.99, 366.3)] {
            let got = all.quantile(q);
            assert!((got / exact - 1.0).abs() < 0.012, "{q}: {got} vs {exact}");
        }
        assert_eq!(all.max, 370.0);
        assert_eq!(all.quantile(1.0), 370.0);
    }
}
