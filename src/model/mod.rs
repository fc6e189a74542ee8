//! The assembled elevator model: substructures added by the DOF map into global M, C, K
//! (docs/model.md section 2), plus the static rope stresses of section 5.
//! A `Model` is a cheap value: assembling one takes microseconds.

mod assembled;
pub mod dofs;
pub mod en81;
pub mod export;
pub mod geometry;
pub mod substructures;

pub use assembled::{assemble, Model, StaticStress};
