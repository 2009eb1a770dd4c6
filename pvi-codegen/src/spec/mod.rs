//! The spec file: its syntax (a serde mirror of the TOML with spans), its
//! validation into a [`Problem`](crate::Problem), and the diagnostics that
//! name each mistake's key and line.

pub mod diagnostic;
pub(crate) mod syntax;
pub(crate) mod validate;

#[cfg(test)]
mod tests;
