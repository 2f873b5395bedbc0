//! The plant: the team's physics stepped in time, and what disturbs it (wind).

mod plant;
mod wind;

pub use plant::{AnalyticPlant, Plant, StepReport};
pub use wind::WindField;
