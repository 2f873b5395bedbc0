//! The links between robots: every message goes to every other robot, each copy lost with the
//! configured probability or delivered after the latency plus a jitter (a normal draw, cut so
//! that nothing arrives before it is sent). Copies may overtake each other; receivers keep the
//! newest stamp.

use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::model::Network;

/// Messages in flight between the robots.
#[derive(Debug, Clone)]
pub struct Links<M> {
    latency: f64,
    jitter: f64,
    loss: f64,
    robots: usize,
    /// (delivery time, receiver, message)
    in_flight: Vec<(f64, usize, M)>,
    rng: Xoshiro256PlusPlus,
    sent: usize,
    lost: usize,
    /// Each link's loss probability from a fault (from → to, row-major), on top of `loss`.
    fault_loss: Option<Vec<f64>>,
}

impl<M: Copy> Links<M> {
    /// Links between `robots` robots; noise from the run's generator seeded with `seed`
    /// (a stream of its own, three jumps past the plant's).
    #[must_use]
    pub fn new(network: &Network, robots: usize, seed: u64) -> Self {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        for _ in 0..3 {
            rng.jump();
        }
        Self {
            latency: network.latency,
            jitter: network.jitter,
            loss: network.loss,
            robots,
            // Room for a second's messages of every robot to every robot at 1 kHz: nothing
            // in flight lasts that long, so sending never allocates.
            in_flight: Vec::with_capacity(robots * robots * 64),
            rng,
            sent: 0,
            lost: 0,
            fault_loss: None,
        }
    }

    /// Robot `from` sends `message` at true time `t` to every other robot.
    pub fn send(&mut self, t: f64, from: usize, message: M) {
        for to in (0..self.robots).filter(|&to| to != from) {
            self.sent += 1;
            let loss = match &self.fault_loss {
                Some(links) => self.loss.max(links[from * self.robots + to]),
                None => self.loss,
            };
            if self.rng.random::<f64>() < loss {
                self.lost += 1;
                continue;
            }
            let jitter: f64 = self.rng.sample(StandardNormal);
            let delay = (self.latency + self.jitter * jitter).max(0.0);
            self.in_flight.push((t + delay, to, message));
        }
    }

    /// Hands every message due by true time `t` to `deliver(receiver, message)`.
    pub fn deliver(&mut self, t: f64, mut deliver: impl FnMut(usize, &M)) {
        let mut i = 0;
        while i < self.in_flight.len() {
            if self.in_flight[i].0 <= t {
                let (_, to, message) = self.in_flight.swap_remove(i);
                deliver(to, &message);
            } else {
                i += 1;
            }
        }
    }

    /// Each link's loss probability from a fault, from → to (row-major, robots × robots), on
    /// top of the network's own; `None` for none. The draws per message stay the same.
    pub fn set_fault_loss(&mut self, links: Option<&[f64]>) {
        match links {
            Some(l) if l.iter().any(|p| *p > 0.0) => {
                self.fault_loss.get_or_insert_with(Vec::new).clear();
                if let Some(v) = self.fault_loss.as_mut() {
                    v.extend_from_slice(l);
                }
            }
            _ => self.fault_loss = None,
        }
    }

    /// Copies sent and copies lost so far.
    #[must_use]
    pub fn counts(&self) -> (usize, usize) {
        (self.sent, self.lost)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn losses_and_delays_follow_the_configuration() {
        let network = Network {
            latency: 0.005,
            jitter: 0.002,
            loss: 0.2,
        };
        let mut links = Links::new(&network, 4, 3);
        let sends = 5000;
        for i in 0..sends {
            links.send(i as f64 * 1e-3, i % 4, i);
        }
        let (sent, lost) = links.counts();
        assert_eq!(sent, 3 * sends);
        // 15000 copies at 20 %: 1σ of the loss fraction is 0.33 %.
        let fraction = lost as f64 / sent as f64;
        assert!((fraction - 0.2).abs() < 0.013, "{fraction}");
        let mut delays = Vec::new();
        let mut t = 0.0;
        while t < 6.0 {
            t += 1e-4;
            links.deliver(t, |to, &i| {
                assert_ne!(to, i % 4, "nothing goes back to its sender");
                delays.push(t - i as f64 * 1e-3);
            });
        }
        assert_eq!(delays.len(), sent - lost);
        let mean = delays.iter().sum::<f64>() / delays.len() as f64;
        let std =
            (delays.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / delays.len() as f64).sqrt();
        // Delivered on a 0.1 ms grid: the mean is late by half a tick.
        assert!((mean - 0.005 - 5e-5).abs() < 1e-4, "{mean}");
        assert!((std - 0.002).abs() < 2e-4, "{std}");
        assert!(delays.iter().all(|d| *d >= 0.0));
    }
}
