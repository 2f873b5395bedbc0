//! The plant: the team's physics stepped in time, what disturbs it (wind), and what the robots'
//! sensors make of it, and the network between them.

mod network;
mod plant;
mod sensors;
mod wind;

pub use network::Links;
pub use plant::{
    AnalyticPlant, Plant, PlantData, PlantModel, SolverParameters, StepReport,
    MAX_FRICTION_CONTACTS,
};
pub use sensors::{Detection, ImuReading, Sensors};
pub use wind::WindField;
