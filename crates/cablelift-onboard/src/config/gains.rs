//! Controller gains: payload (6)–(7), cable (14), attitude (13), and the allocation (9).

/// Controller gains. Diagonal gains are written as their three diagonal entries.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Gains {
    pub payload: PayloadGains,
    pub robot: RobotGains,
    pub cable: CableGains,
    #[cfg_attr(feature = "serde", serde(default))]
    pub allocation: AllocationOptions,
}

/// How the payload's wrench is shared among the cables, (9).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct AllocationOptions {
    /// Keep every cable within this angle of vertical (rad, in (0, π/2)) by internal forces
    /// from P's null space; absent: the minimum-norm forces P†.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub max_cable_angle: Option<f64>,
}

/// Payload controller (6)–(7).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PayloadGains {
    /// K_p, 1/s² (acceleration per metre of error).
    pub kp: [f64; 3],
    /// K_d, 1/s.
    pub kd: [f64; 3],
    /// K_i, 1/s³.
    pub ki: [f64; 3],
    /// Anti-windup bound on each axis of ∫e_x dτ, m s.
    pub integral_limit: f64,
    /// K_R, N m.
    pub kr: [f64; 3],
    /// K_Ω, N m s.
    pub komega: [f64; 3],
}

/// Robot attitude controller (13).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct RobotGains {
    /// K_R, N m.
    pub kr: [f64; 3],
    /// K_Ω, N m s.
    pub komega: [f64; 3],
}

/// Cable direction controller (14).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct CableGains {
    /// K_ξ, 1/s².
    pub kxi: [f64; 3],
    /// K_ω, 1/s.
    pub komega: [f64; 3],
}
