//! When a robot's cable becomes taut in its take-off, from what its rotors reveal: the
//! vertical thrust its speed controllers measure beyond its own weight is the cable's pull,
//! low-passed; a pull above a share of the robot's part of the payload's weight for a few
//! control steps in a row ends the take-off.

/// Tension that ends a robot's take-off, as a share of its part of the payload's weight.
pub(super) const TAUT_SHARE: f64 = 0.3;
/// Control steps in a row above that tension before the cable counts as taut.
const TAUT_STEPS: usize = 5;
/// Time constant of the low-pass filter on the tension the rotors reveal, s.
const TENSION_TIME_CONSTANT: f64 = 0.02;

/// The watch on one robot's cable (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct TautWatch {
    /// The robot's own weight and its share of the payload's, N.
    weight: f64,
    share: f64,
    /// The low-pass filter's gain per control step.
    gain: f64,
    tension: f64,
    streak: usize,
    since: Option<f64>,
}

impl TautWatch {
    /// For a robot of `mass` (kg) under `gravity` (m/s²) carrying `share` (N) of the payload's
    /// weight, stepped every `control_dt` s.
    pub(super) fn new(mass: f64, gravity: f64, share: f64, control_dt: f64) -> Self {
        Self {
            weight: mass * gravity,
            share,
            gain: (control_dt / TENSION_TIME_CONSTANT).min(1.0),
            tension: 0.0,
            streak: 0,
            since: None,
        }
    }

    /// One control step at `t` (the robot's clock, s) with the measured vertical thrust
    /// `thrust_z` (N, I); `taking_off` while the mission is in its take-off. Returns whether
    /// the cable has just become taut.
    pub(super) fn update(&mut self, t: f64, thrust_z: f64, taking_off: bool) -> bool {
        let tension = thrust_z - self.weight;
        self.tension += self.gain * (tension - self.tension);
        if self.since.is_some() {
            return false;
        }
        self.streak = if self.tension > TAUT_SHARE * self.share {
            self.streak + 1
        } else {
            0
        };
        if self.streak >= TAUT_STEPS && taking_off {
            self.since = Some(t);
            return true;
        }
        false
    }

    /// When the cable became taut (the robot's clock, s).
    pub(super) fn since(&self) -> Option<f64> {
        self.since
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pull_above_the_share_for_five_steps_ends_the_take_off_once() {
        // 0.25 kg robot, a third of a 0.25 kg payload, 250 Hz: the filter's gain is 0.2.
        let (g, share) = (9.81, 0.25 * 9.81 / 3.0);
        let mut w = TautWatch::new(0.25, g, share, 0.004);
        // Hovering alone: no pull, never taut.
        for i in 0..100 {
            assert!(!w.update(f64::from(i) * 0.004, 0.25 * g, true));
        }
        // A pull of the whole share from step 100: the low-passed tension is 0.2 share after it
        // and 1 − 0.8² = 0.36 share, above 0.3, after step 101; the fifth step in a row above
        // it, 105, makes the cable taut, once.
        let mut became = Vec::new();
        for i in 100..120 {
            let t = f64::from(i) * 0.004;
            if w.update(t, 0.25 * g + share, true) {
                became.push(i);
            }
        }
        assert_eq!(became, vec![105]);
        assert_eq!(w.since(), Some(105.0 * 0.004));
        // Outside the take-off a pull is not a cable becoming taut.
        let mut late = TautWatch::new(0.25, g, share, 0.004);
        assert!((0..50).all(|i| !late.update(f64::from(i) * 0.004, 0.25 * g + share, false)));
        assert_eq!(late.since(), None);
    }
}
