//! Wind: a constant velocity plus gusts, each axis a first-order Gauss–Markov process
//! `τ ġ = −g + σ√(2τ) η(t)`, sampled exactly at the physics step so that its stationary
//! standard deviation is σ whatever the step.

use nalgebra::Vector3;
use rand::Rng;
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::model::Wind;

/// The wind at the team (uniform in space).
#[derive(Debug, Clone)]
pub struct WindField {
    mean: Vector3<f64>,
    gust: Vector3<f64>,
    decay: f64,
    kick: f64,
}

impl WindField {
    /// Gusts start from a draw of their stationary distribution.
    pub fn new(wind: &Wind, dt: f64, rng: &mut Xoshiro256PlusPlus) -> Self {
        let decay = (-dt / wind.gust_time_constant).exp();
        let kick = wind.gust_std * (1.0 - decay * decay).sqrt();
        let gust = if wind.gust_std > 0.0 {
            Vector3::from_fn(|_, _| wind.gust_std * rng.sample::<f64, _>(StandardNormal))
        } else {
            Vector3::zeros()
        };
        Self {
            mean: Vector3::from(wind.velocity),
            gust,
            decay,
            kick,
        }
    }

    /// Wind velocity now, m/s in I.
    #[inline]
    #[must_use]
    pub fn velocity(&self) -> Vector3<f64> {
        self.mean + self.gust
    }

    /// Advances the gusts by one physics step.
    #[inline]
    pub fn step(&mut self, rng: &mut Xoshiro256PlusPlus) {
        if self.kick > 0.0 {
            for g in self.gust.iter_mut() {
                *g = *g * self.decay + self.kick * rng.sample::<f64, _>(StandardNormal);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn gusts_have_the_configured_spread_and_correlation_time() {
        let wind = Wind {
            velocity: [1.0, 0.0, 0.0],
            gust_std: 0.5,
            gust_time_constant: 0.2,
        };
        let dt = 0.01;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut field = WindField::new(&wind, dt, &mut rng);
        let n = 200_000;
        let (mut sum, mut sum_sq, mut lag_sum) = (0.0, 0.0, 0.0);
        let lag = (wind.gust_time_constant / dt) as usize; // one correlation time
        let mut history = vec![0.0; lag];
        for i in 0..n {
            let g = field.velocity().x - 1.0;
            sum += g;
            sum_sq += g * g;
            if i >= lag {
                lag_sum += g * history[i % lag];
            }
            history[i % lag] = g;
            field.step(&mut rng);
        }
        let var = sum_sq / n as f64 - (sum / n as f64).powi(2);
        // 200 000 samples with a correlation of 20 steps: ≈ 10 000 independent ones, so the
        // variance is within ±3 % (3σ of its estimate) of σ² = 0.25.
        assert!((var - 0.25).abs() < 0.03 * 0.25, "variance {var}");
        // Autocorrelation after one time constant: e⁻¹.
        let rho = lag_sum / (n - lag) as f64 / var;
        assert!(
            (rho - (-1.0f64).exp()).abs() < 0.03,
            "autocorrelation {rho}"
        );
    }
}
