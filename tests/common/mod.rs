//! Shared test problems of the static-solver tests.
#![allow(dead_code)]

pub mod chain;
pub mod laws;
pub mod specimens;
