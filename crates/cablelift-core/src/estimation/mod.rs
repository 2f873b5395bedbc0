//! Estimation: the payload's pose from the attach points the robots share (17)–(20), and the
//! attach point a robot sees in its camera (25)–(26).

pub mod pose;
pub mod tag;

pub use pose::{payload_pose, PoseMethod};
pub use tag::attach_point_from_pixel;
