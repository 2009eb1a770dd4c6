//! Runtime settings (contract 1.4): the iteration bound and the tolerance,
//! the spec's values by default, changed on a built solver through a
//! checked setter that refuses what the spec would refuse.

use crate::problem::{MAX_ITERATIONS_RANGE, TOLERANCE_BOUNDS};
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// `Settings` and `SettingsError`.
pub(crate) fn settings_types() -> TokenStream {
    let (iter_lo, iter_hi) = (
        Literal::u32_suffixed(*MAX_ITERATIONS_RANGE.start()),
        Literal::u32_suffixed(*MAX_ITERATIONS_RANGE.end()),
    );
    let (tol_lo, tol_hi) = (
        Literal::f64_suffixed(TOLERANCE_BOUNDS.0),
        Literal::f64_suffixed(TOLERANCE_BOUNDS.1),
    );
    quote! {
        /// The settings a built solver may change between solves.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Settings {
            /// Bound on the Newton steps of one solve (the finish counts as one).
            pub max_iterations: u32,
            /// Relative tolerance on the residuals and the gap.
            pub tolerance: f64,
        }

        impl Settings {
            /// The spec's settings: `MAX_ITERATIONS` and `TOLERANCE`.
            pub const DEFAULT: Settings = Settings { max_iterations: MAX_ITERATIONS, tolerance: TOLERANCE };
            /// The iteration bounds accepted, as in the spec.
            pub const MAX_ITERATIONS_RANGE: (u32, u32) = (#iter_lo, #iter_hi);
            /// The open interval a tolerance must lie in, as in the spec.
            pub const TOLERANCE_BOUNDS: (f64, f64) = (#tol_lo, #tol_hi);

            /// The settings, or which of them is out of range: a bound of 0
            /// never solves, one past the range is not real time, and a
            /// tolerance outside the open interval (or not finite) is
            /// unreachable or meaningless.
            pub fn checked(self) -> Result<Settings, SettingsError> {
                let (lo, hi) = Self::MAX_ITERATIONS_RANGE;
                if self.max_iterations < lo || self.max_iterations > hi {
                    return Err(SettingsError::MaxIterations(self.max_iterations));
                }
                let (t_lo, t_hi) = Self::TOLERANCE_BOUNDS;
                if !(self.tolerance > t_lo && self.tolerance < t_hi) {
                    return Err(SettingsError::Tolerance(self.tolerance));
                }
                Ok(self)
            }
        }

        impl Default for Settings {
            fn default() -> Self { Self::DEFAULT }
        }

        /// A setting `Solver::set_settings` refused, with the value given.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub enum SettingsError {
            /// `max_iterations` outside `Settings::MAX_ITERATIONS_RANGE`.
            MaxIterations(u32),
            /// `tolerance` not inside `Settings::TOLERANCE_BOUNDS` (NaN included).
            Tolerance(f64),
        }

        impl core::fmt::Display for SettingsError {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                match *self {
                    SettingsError::MaxIterations(n) => {
                        let (lo, hi) = Settings::MAX_ITERATIONS_RANGE;
                        write!(f, "max_iterations must be between {} and {}, found {}", lo, hi, n)
                    }
                    SettingsError::Tolerance(t) => {
                        let (lo, hi) = Settings::TOLERANCE_BOUNDS;
                        write!(f, "tolerance must be a number in ({}, {}), found {}", lo, hi, t)
                    }
                }
            }
        }
    }
}

/// `Solver::settings`, `Solver::set_settings` and `Solver::with_settings`.
pub(crate) fn settings_methods() -> TokenStream {
    quote! {
        /// A zeroed workspace with these settings, or the setting refused.
        pub fn with_settings(settings: Settings) -> Result<Self, SettingsError> {
            let mut solver = Self::new();
            solver.set_settings(settings)?;
            Ok(solver)
        }

        /// The settings the next solve uses.
        pub fn settings(&self) -> Settings { self.settings }

        /// Sets the iteration bound and the tolerance for the next solves.
        /// A value out of range is refused, not clamped: the solver keeps
        /// its settings and says which one.
        pub fn set_settings(&mut self, settings: Settings) -> Result<(), SettingsError> {
            self.settings = settings.checked()?;
            Ok(())
        }
    }
}
