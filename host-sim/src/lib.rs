//! The simulated snake robot: the stand-in for the physical robot until it exists.
//!
//! A [`RobotSpec`] (TOML, thesis values by default) builds a [`Sim`]: N modules in rapier3d joined by
//! two-axis joints, on one of two ground models (explicit anisotropic friction, or wheels on free
//! axles), on a named or user-defined [`Surface`], with plant faults. The sim is stepped with joint
//! torques and read through encoder-like sensors and module states in the commanded frame.
#![warn(missing_docs)]

pub mod gait;
mod ground;
pub mod report;
mod robot;
pub mod run;
mod sim;
pub mod soak;
pub mod spec;
mod surface;

pub use ground::FastGround;
/// The math types the sim's states are in.
pub use rapier3d::math::{Rotation, Vector};
pub use robot::wheel_contacts;
pub use sim::{CommandedFrame, JointReading, ModuleState, Sim};
pub use spec::{FaultSpec, GroundModel, RobotSpec, SensorSpec, SpecError, SurfaceChoice};
pub use surface::Surface;
