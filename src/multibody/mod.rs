//! Rigid-body dynamics: the kinematic tree built from URDF, and its algorithms.
//!
//! Model/data split as in Pinocchio: a [`Model`] is immutable, a [`Data`]
//! holds the results of one evaluation; algorithms are free functions
//! `alg(&model, &mut data, …)`. Joint order, frame names, configuration
//! layout (free-flyer `q = (x, y, z, qx, qy, qz, qw)`) and every convention
//! follow Pinocchio, so that results agree to the last digits.

pub mod algorithms;
pub mod centroidal;
pub mod configuration;
pub mod contact;
mod data;
pub mod derivatives;
pub mod jacobians;
mod joint;
mod link;
mod ltdl;
mod model;
pub mod srdf;
pub mod urdf;

pub use data::Data;
pub use joint::JointKind;
pub use model::{Frame, FrameKind, Joint, Model};
pub use urdf::{
    from_urdf_file, from_urdf_str, read_urdf_file, read_urdf_str_named, Pos, RootJoint, Urdf, UrdfError, UrdfWarning,
};
