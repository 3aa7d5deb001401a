//! Wishbone: a 3D multibody double-wishbone suspension simulator with the classic lumped
//! quarter-, half- and full-car models beside it.
//!
//! Data flows one way: [`model`] (validated descriptions) → [`plant`] (things that step in
//! time) → [`experiment`] (what to run) → [`output`] (CSV, PNG, tables, JSON).
//! Conventions: SI units, ISO 8855 axes (X forward, Y left, Z up), displacements from static
//! equilibrium, positive up.

pub mod control;
pub mod error;
pub mod experiment;
pub mod ga;
pub mod inputs;
pub mod kinematics;
pub mod metrics;
pub mod model;
pub mod output;
pub mod plant;
pub mod record;
pub mod reduce;
pub mod road;
pub mod scene;

pub use error::{Error, Result};
