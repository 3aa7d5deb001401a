//! Reduce: what a mechanism implies for the lumped models — the corner's equivalent 2-DOF,
//! its force elements at the wheel (the nonlinear 2-DOF's map), the corner's exact
//! linearisation in its own coordinates, the 7-DOF from a car.
//! Depends on `model` and `kinematics`.

pub mod bicycle;
pub mod car_equivalent;
pub mod equivalent;
pub mod linearised;
pub mod wheel_map;
