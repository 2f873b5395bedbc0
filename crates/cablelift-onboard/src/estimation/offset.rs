//! The take-off calibration of a robot's VIO offset d_k0, EQUATIONS (17).
//!
//! A robot's VIO reports its position in its own frame I_k, whose origin is where the robot
//! started. While the payload rests at the plan's start (L = I at the origin, so its attach
//! point is p_k = ρ_k) and the cable is taut, every sample `d = ρ_k − x_k − l ξ` of the VIO
//! position x_k and the cable estimate ξ is the offset from I_k to I; their mean is d_k0, and
//! `x_k + d_k0` is the robot's position in the payload's frame at its start for the rest of
//! the flight.

use nalgebra::Vector3;

use crate::error::{Error, Result};

/// The running mean of the offset samples, and the offset once fixed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VioOffset {
    sum: Vector3<f64>,
    count: usize,
    fixed: Option<Vector3<f64>>,
}

impl VioOffset {
    /// A calibration with no sample yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// One sample of (17) from the attach point `rho` (m, in L), the VIO position `position`
    /// (m, in I_k), the cable direction `xi` (unit, I) and the cable length `length` (m).
    /// Samples after [`Self::fix`] change nothing; non-finite ones are refused.
    pub fn sample(
        &mut self,
        rho: &Vector3<f64>,
        position: &Vector3<f64>,
        xi: &Vector3<f64>,
        length: f64,
    ) -> Result<()> {
        let d = rho - position - xi * length;
        if !d.iter().all(|v| v.is_finite()) {
            return Err(Error::InvalidInput(format!(
                "a VIO offset sample is not finite: [{}, {}, {}]",
                d.x, d.y, d.z
            )));
        }
        if self.fixed.is_none() {
            self.sum += d;
            self.count += 1;
        }
        Ok(())
    }

    /// Fixes d_k0 as the mean of the samples so far (zero without any) and returns it; later
    /// calls return the same.
    pub fn fix(&mut self) -> Vector3<f64> {
        *self.fixed.get_or_insert(if self.count > 0 {
            self.sum / self.count as f64
        } else {
            Vector3::zeros()
        })
    }

    /// d_k0 once fixed.
    #[must_use]
    pub fn offset(&self) -> Option<Vector3<f64>> {
        self.fixed
    }

    /// The number of samples taken.
    #[must_use]
    pub fn samples(&self) -> usize {
        self.count
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// A robot that hovers at ρ − l ξ − d in its own frame gives back d, whatever the
        /// samples' number; samples after the offset is fixed change nothing.
        #[test]
        fn recovers_the_offset_of_a_still_robot(
            d in prop::array::uniform3(-2.0f64..2.0),
            rho in prop::array::uniform3(-0.5f64..0.5),
            tilt in prop::array::uniform2(-0.3f64..0.3),
            length in 0.2f64..1.5,
            n in 1usize..50,
        ) {
            let (d, rho) = (Vector3::from(d), Vector3::from(rho));
            let xi = Vector3::new(tilt[0], tilt[1], -1.0).normalize();
            let position = rho - xi * length - d;
            let mut c = VioOffset::new();
            prop_assert_eq!(c.offset(), None);
            for _ in 0..n {
                c.sample(&rho, &position, &xi, length).unwrap();
            }
            let fixed = c.fix();
            prop_assert!((fixed - d).norm() < 1e-12);
            c.sample(&rho, &(position + Vector3::x()), &xi, length).unwrap();
            prop_assert_eq!(c.fix(), fixed);
            prop_assert_eq!(c.samples(), n);
        }
    }

    #[test]
    fn no_sample_is_a_zero_offset_and_bad_numbers_are_refused() {
        let mut c = VioOffset::new();
        let xi = -Vector3::z();
        assert!(c
            .sample(
                &Vector3::zeros(),
                &Vector3::new(f64::NAN, 0.0, 0.0),
                &xi,
                0.5
            )
            .is_err());
        assert_eq!(c.samples(), 0);
        assert_eq!(c.fix(), Vector3::zeros());
    }
}
