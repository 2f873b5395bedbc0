//! Estimation on board: the attach point a robot sees in its camera (25)–(26), its cable's
//! EKF (27)–(30), the payload's pose from the attach points the robots share (17)–(20), the
//! payload's ESKF (21)–(24), the payload's unrealized acceleration that the cable EKF's input
//! lacks, and the take-off calibration of the VIO offsets d_k0.

pub mod cable;
mod checks;
pub mod kalman;
pub mod offset;
pub mod payload;
pub mod pose;
pub mod rotors;
pub mod tag;
pub mod unrealized;

pub use cable::{
    AttachMeasurement, CableEkf, CableInput, MAX_CABLE_RATE, MAX_HISTORY_STEPS, MAX_TUNING_RATE,
    RECOVERY_FRAMES,
};
pub use checks::MAX_TIME;
pub use kalman::{chi_square_quantile, Update};
pub use offset::VioOffset;
pub use payload::{PayloadEskf, PayloadState};
pub use pose::{payload_pose, pose_covariance, rigid_velocity, PoseMethod};
pub use tag::{attach_point_from_pixel, bearing, passes_range_gate, project, project_through_lens};
pub use unrealized::UnrealizedAcceleration;
