//! Experiments: what to run on a plant. Each works on any [`crate::plant::Plant`].

pub mod assemble;
pub mod bench;
pub mod compare;
pub mod constraint;
pub mod converge;
pub mod cosim;
pub mod design;
pub mod expect;
pub mod explain;
pub mod handling;
pub mod identify;
pub mod kc;
pub mod kinematics;
pub mod optimize;
pub mod simulate;
pub mod sweep;
pub mod tune;
pub mod work_precision;
pub mod work_precision_car;
