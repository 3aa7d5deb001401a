//! Kinematics: the linkage solved by Newton on its loop equations (travel, rack), the static
//! position of a corner by virtual work, and the car's static position and assembly.
//! Depends on `model` only.

pub mod car;
pub mod linkage;
pub mod statics;
