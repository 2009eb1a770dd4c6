//! The front ends around the pure generator: the `build.rs` API, the
//! proc-macro's parser and the command line's arguments.

pub mod builder;
#[cfg(feature = "cli")]
pub mod command_line;
pub mod macro_front;
