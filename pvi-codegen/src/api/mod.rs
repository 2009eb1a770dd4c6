//! The front ends around the pure generator: the `build.rs` API and the
//! proc-macro's parser.

pub mod builder;
pub mod macro_front;
