//! Seeded random numbers and summary statistics, one implementation for
//! the whole PVI workspace: the simulator's sensor noise, `pvi-codegen
//! verify`'s instances, the benches, the examples and the tests draw from
//! [`Rng`], and every median, p99 and histogram they print comes from
//! [`Summary`], [`percentile`] and [`Histogram`].
//!
//! ```
//! use pvi_stats::{Rng, Summary};
//!
//! let mut rng = Rng::new(7);
//! let samples: Vec<f64> = (0..1000).map(|_| rng.range(1.0, 2.0)).collect();
//! let s = Summary::of(&samples);
//! assert!(1.0 <= s.min && s.median < s.p99 && s.p99 <= s.max && s.max < 2.0);
//! assert_eq!(Rng::new(7).next_u64(), Rng::new(7).next_u64()); // the same stream every run
//! ```

#![warn(missing_docs)]

mod histogram;
mod rng;
mod summary;

pub use histogram::Histogram;
pub use rng::Rng;
pub use summary::{median, percentile, Summary};
