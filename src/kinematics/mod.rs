//! Kinematics: the linkage solved by Newton on its loop equations (travel, rack), the static
//! position of a corner by virtual work, the car's static position and assembly, and the
//! kinematic curves' sensitivities to the hardpoints.
//! Depends on `model` only.

pub mod car;
pub mod curves;
pub mod linkage;
pub mod sensitivity;
pub mod statics;
