//! Helpers shared by the integration tests.
#![allow(dead_code)]

use cablelift_core::model::{Scenario, ScenarioDocument};

/// The circle scenario with `key=value` overrides (TOML values).
pub fn circle(overrides: &[(&str, &str)]) -> Scenario {
    let mut doc = ScenarioDocument::builtin("circle").unwrap();
    for (k, v) in overrides {
        doc = doc.with_override_str(k, v).unwrap();
    }
    doc.scenario().unwrap()
}
