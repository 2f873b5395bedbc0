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
        }
    }

    /// Robot `from` sends `message` at true time `t` to every other robot.
    pub fn send(&mut self, t: f64, from: usize, message: M) {
        for to in (0..self.robots).filter(|&to| to != from) {
            self.sent += 1;
            if self.rng.random::<f64>() < self.loss {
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

    /// Copies sent and copies lost so far.
    #[must_use]
    pub fn counts(&self) -> (usize, usize) {
        (self.sent, self.lost)
    }
}
