//! Trajectories and controllers: the payload controller (6)–(8) with the allocation (9)–(10).

pub mod allocation;
pub mod mixer;
pub mod payload;
pub mod robot;
pub mod trajectory;

pub use allocation::{allocation_gram, distribute_wrench, Allocation, RANK_TOLERANCE};
pub use payload::{PayloadCommand, PayloadController, PayloadPose, PayloadTarget};
pub use trajectory::{Circle, FlatOutput, Lissajous, MinSnapPath, MinSnapSegment, Reference};
