//! Model: validated descriptions of what is simulated (lumped parameter sets, scenes).
//! Nothing here steps time.

pub mod bushing;
pub mod car;
pub mod curve;
pub mod mechanism;
pub mod params;
pub mod source;
pub mod tire;
pub mod urdf;
pub mod urdf_edit;
