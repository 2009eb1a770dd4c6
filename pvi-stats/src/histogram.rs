//! Counts of small integers (iterations per solve, say), printed in order.

use std::collections::BTreeMap;
use std::fmt;

/// How often each value occurred, in ascending order of the value.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Histogram(BTreeMap<u32, usize>);

impl Histogram {
    /// An empty histogram.
    pub fn new() -> Histogram {
        Histogram::default()
    }

    /// Counts one occurrence of `value`.
    pub fn add(&mut self, value: u32) {
        *self.0.entry(value).or_default() += 1;
    }

    /// (value, count) in ascending order of the value.
    pub fn iter(&self) -> impl Iterator<Item = (u32, usize)> + '_ {
        self.0.iter().map(|(&v, &c)| (v, c))
    }

    /// How many values were counted.
    pub fn total(&self) -> usize {
        self.0.values().sum()
    }

    /// The largest value counted, if any.
    pub fn max(&self) -> Option<u32> {
        self.0.keys().next_back().copied()
    }

    /// How often `value` occurred.
    pub fn count(&self, value: u32) -> usize {
        self.0.get(&value).copied().unwrap_or(0)
    }
}

impl FromIterator<u32> for Histogram {
    fn from_iter<I: IntoIterator<Item = u32>>(values: I) -> Histogram {
        let mut h = Histogram::new();
        for v in values {
            h.add(v);
        }
        h
    }
}

/// `0: 150, 1: 283, 8: 44`: each value with its count.
impl fmt::Display for Histogram {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, (v, c)) in self.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{v}: {c}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::Histogram;

    #[test]
    fn counts_in_order() {
        let h: Histogram = [3, 1, 3, 0, 3].into_iter().collect();
        assert_eq!(h.to_string(), "0: 1, 1: 1, 3: 3");
        assert_eq!(
            (h.total(), h.max(), h.count(3), h.count(2)),
            (5, Some(3), 3, 0)
        );
        assert_eq!(Histogram::new().to_string(), "");
        assert_eq!(Histogram::new().max(), None);
    }
}
