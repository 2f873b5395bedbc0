//! SO(3) and S² helpers on nalgebra types.
//!
//! nalgebra provides rotations, quaternions and the cross-product matrix; this module adds only
//! what it lacks: the vee map, the geometric attitude errors of (8), the tangent-space projection
//! of S², conversions to and from the `wxyz` quaternion arrays used on the Python side, and
//! decompositions that always return ([`symmetric_eigen6`], [`svd3`], [`pseudo_inverse6`]).

mod decompose;
mod rotation;
mod sphere;

pub use decompose::{
    eigenvalue_range3, eigenvalue_range6, pseudo_inverse3, pseudo_inverse6, svd3, symmetric_eigen3,
    symmetric_eigen6, MAX_ITERATIONS,
};

pub use rotation::{
    angular_velocity_error, attitude_error, hat, quaternion_from_wxyz, rotation_from_matrix,
    rotation_from_rpy, rotation_from_wxyz, rpy_from_rotation, vee, wxyz_from_quaternion,
    wxyz_from_rotation, ORTHONORMAL_TOLERANCE,
};
pub use sphere::{normalize_on_sphere, project_tangent, tangent_projector};
