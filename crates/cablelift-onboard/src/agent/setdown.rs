//! A robot's set-down once the payload is on the ground: a swing about its attach point on a
//! slack cable, out and down beside the payload, a creep to the ground, and its rotors stopped
//! when the ground holds it.
//!
//! Above its attach point the robot cannot come straight down (the payload is below it), and
//! flying outwards at its height would pull its cable taut and drag the payload. It swings on
//! a circle about the attach point instead, at the distance it holds when the payload has
//! landed (the cable's length less the start's slack): the cable stays that much slack the
//! whole way, whatever the robot's height, as long as the payload stays where it landed (one
//! sliding on a frictionless floor can take a cable taut: the circle is fixed at the start). A quarter turn brings it level with the attach
//! point, away from the payload along the attach point's horizontal direction from the
//! payload's centre (the team spreads out as it sets down); it then creeps on down the same
//! circle until the ground stops it. Where the ground is the robot does not need to know: it
//! finds it by its reference running ahead of it, as flight stacks' land detectors do. Held
//! still behind its reference, it spools its thrust down; still held with no thrust, it is on
//! the ground and stops its rotors. A robot held up by something else (the cushion of its
//! own downwash near the floor) starts to sink as the thrust goes, and flies on.
//!
//! It starts at the distance from its attach point it holds when the payload has landed, and
//! closes in over the first [`RADIAL_TIME`] to the cable's length less the start's slack
//! (a cable still taut at the landing's end, its robot pulling, goes slack then).

use std::f64::consts::FRAC_PI_2;

use nalgebra::Vector3;

use super::mission::{climb_profile, smoothstep, SETDOWN_CREEP};
use crate::control::FlatOutput;

/// How far the creep goes past level with the attach point, rad: an eighth of a turn, the
/// robot then 0.7 of its swing's radius below its attach point (0.6 m for a 1 m cable), lower
/// than the attach points of any payload that rests on the ground under its team. A robot that
/// has found no ground by then (a world without one) holds there.
const CREEP_REACH: f64 = std::f64::consts::FRAC_PI_4;

/// How far the robot must lag its creeping reference, m, moving slower than
/// [`GROUND_STILL`], for [`GROUND_HOLD`] s, to be taken as on the ground. The creep's reference
/// runs ahead of a robot the ground holds at [`SETDOWN_CREEP`] (5 cm in 0.17 s); a robot in
/// the air follows it within its position loop's error (about a centimetre) and moves with it.
const GROUND_LAG: f64 = 0.05;

/// How far above the height it rested at before its take-off (its own VIO's, which drifts a
/// few centimetres over a flight: 0.3–0.8 % of the distance flown) a robot held behind its
/// reference may be on the ground, m. Higher, what holds it is something else: its cable,
/// taut to a payload that slid away as it landed (a robot hanging on a 0.5 m cable beside a
/// landed payload is 0.3 m up or more), and stopping its rotors would drop it.
pub const GROUND_NEAR: f64 = 0.2;
/// m/s: a third of the creep's speed.
const GROUND_STILL: f64 = 0.1;
/// s: fifty control steps at 250 Hz, longer than the bounce of a landing gear's touch-down.
const GROUND_HOLD: f64 = 0.2;

/// How long the thrust takes to spool down to nothing once the robot is held, s.
const SPOOL: f64 = 0.5;

/// How long the robot takes to reach its swing's radius, s (at most the swing's length).
const RADIAL_TIME: f64 = 1.0;

/// One robot's set-down: the circle it swings on and where it is on it.
#[derive(Debug, Clone)]
pub(crate) struct SetDown {
    /// The circle's centre (the attach point, as the robot believes it) and the robot's
    /// offset across its plane, m in I.
    centre: Vector3<f64>,
    across: Vector3<f64>,
    /// Radius in the circle's plane at the start and after [`RADIAL_TIME`], m; horizontal
    /// unit vector away from the payload.
    start_radius: f64,
    radius: f64,
    outward: Vector3<f64>,
    /// Angle from straight above the attach point (outward positive) at the start and at the
    /// swing's end (level with the attach point, or where the robot already was if lower),
    /// rad, and the swing's length, s.
    from: f64,
    to: f64,
    duration: f64,
    /// Since when the robot has been held still behind its reference (its clock, s), and
    /// since when its thrust has been spooling down.
    held_since: Option<f64>,
    spool_since: Option<f64>,
    /// Whether the robot is within [`GROUND_NEAR`] of the height it rested at before its
    /// take-off (as its caller tells it): only there may what holds it be the ground.
    near_ground: bool,
}

/// What the robot has found at one step of its set-down.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Found {
    /// Still on its way.
    Nothing,
    /// The ground holds it: stop the rotors.
    Ground,
    /// Its creep's end, with no ground: hold there.
    NoGround,
}

impl SetDown {
    /// The set-down of a robot at `position`, its cable's attach point believed at `attach`,
    /// and the payload's centre at `centre` (m in I), on a cable kept `slack` m short of its
    /// `length`: it swings in `duration` s, `outward` taken from the attach point's offset
    /// from the payload's centre (or, for an attach point above the centre, the robot's own),
    /// or along `fallback` (a horizontal unit vector) if neither has a horizontal direction.
    pub fn new(
        position: &Vector3<f64>,
        attach: &Vector3<f64>,
        centre: &Vector3<f64>,
        fallback: &Vector3<f64>,
        (length, slack): (f64, f64),
        duration: f64,
    ) -> Self {
        let horizontal = |v: Vector3<f64>| Vector3::new(v.x, v.y, 0.0);
        // A centimetre off the vertical at least: closer, the direction is the estimates' noise.
        let outward = [attach - centre, position - centre]
            .into_iter()
            .map(horizontal)
            .find(|v| v.norm() > 0.01)
            .map_or(*fallback, |v| v.normalize());
        let d = position - attach;
        let out = d.dot(&outward);
        let up = d.z;
        let across = d - outward * out - Vector3::z() * up;
        // In the circle's plane, the radius that puts the robot `slack` inside its cable's
        // reach (its offset across the plane kept); a robot already closer stays as close.
        let reach = (length - slack).max(0.0);
        let start_radius = out.hypot(up);
        let radius = start_radius.min((reach * reach - across.norm_squared()).max(0.0).sqrt());
        Self {
            centre: *attach,
            across,
            start_radius,
            radius,
            outward,
            from: out.atan2(up),
            to: out.atan2(up).max(FRAC_PI_2),
            duration: duration.max(1e-3),
            held_since: None,
            spool_since: None,
            near_ground: true,
        }
    }

    /// The creep's angle (rad from straight above the attach point), rate and angular
    /// acceleration `since` s into the set-down, past the swing; `None` once it has ended.
    fn creep(&self, since: f64) -> Option<(f64, f64, f64)> {
        let omega = SETDOWN_CREEP / self.radius.max(1e-3);
        let (angle, rate, acceleration, _) = climb_profile(omega, since - self.duration);
        (self.to + angle < self.creep_end()).then_some((self.to + angle, rate, acceleration))
    }

    /// Where the creep ends, rad from straight above the attach point.
    fn creep_end(&self) -> f64 {
        self.to.max(FRAC_PI_2 + CREEP_REACH)
    }

    /// The radius in the circle's plane `since` s in, with its first two derivatives.
    fn radius_at(&self, since: f64) -> (f64, f64, f64) {
        let time = RADIAL_TIME.min(self.duration);
        let (s, ds, dds) = smoothstep(since / time);
        let change = self.radius - self.start_radius;
        (
            self.start_radius + change * s,
            change * ds / time,
            change * dds / (time * time),
        )
    }

    /// The robot's reference `since` s into its set-down: the swing to level with its attach
    /// point (smoothstep in angle, at rest at both ends), then the creep at [`SETDOWN_CREEP`]
    /// (reached over the take-off's climb ramp) to [`CREEP_REACH`] past level.
    pub fn target(&self, since: f64) -> FlatOutput {
        let (angle, rate, acceleration) = if since <= self.duration {
            let (s, ds, dds) = smoothstep(since / self.duration);
            let span = self.to - self.from;
            (
                self.from + span * s,
                span * ds / self.duration,
                span * dds / (self.duration * self.duration),
            )
        } else {
            self.creep(since).unwrap_or((self.creep_end(), 0.0, 0.0))
        };
        let (r, dr, ddr) = self.radius_at(since);
        let (sin, cos) = angle.sin_cos();
        let radial = self.outward * sin + Vector3::z() * cos;
        let tangent = self.outward * cos - Vector3::z() * sin;
        let mut target = FlatOutput::rest(self.centre + self.across + radial * r, 0.0);
        target.velocity = radial * dr + tangent * (r * rate);
        target.acceleration =
            radial * (ddr - r * rate * rate) + tangent * (r * acceleration + 2.0 * dr * rate);
        target
    }

    /// Whether the robot is held still behind its reference (and may be on the ground): it
    /// then pushes only down, so that on a slippery floor it does not slide after its
    /// reference.
    pub fn held(&self) -> bool {
        self.held_since.is_some() || self.spool_since.is_some()
    }

    /// The share of its thrust the robot gives now (1 but while it spools down), at time `t`
    /// (s, the robot's clock).
    pub fn thrust_share(&self, t: f64) -> f64 {
        self.spool_since
            .map_or(1.0, |start| (1.0 - (t - start) / SPOOL).clamp(0.0, 1.0))
    }

    /// Tells the set-down whether the robot is within [`GROUND_NEAR`] of the height it rested
    /// at before its take-off (true until told otherwise).
    pub fn set_near_ground(&mut self, near: bool) {
        self.near_ground = near;
    }

    /// What the robot at height `z` moving at `vz` (m, m/s; its own estimates) has found at
    /// time `t` (s, the robot's clock), `since` s into its set-down, its reference at
    /// `target_z`: held in the creep, lagging its reference by [`GROUND_LAG`] and still, for
    /// [`GROUND_HOLD`] s, it spools its thrust down over [`SPOOL`] s, and still held then it
    /// is on the ground; sinking while it spools, it was held up by something else and flies
    /// on.
    pub fn found(&mut self, t: f64, since: f64, z: f64, vz: f64, target_z: f64) -> Found {
        if since <= self.duration {
            return Found::Nothing;
        }
        let still = vz.abs() < GROUND_STILL;
        if let Some(start) = self.spool_since {
            if !still {
                self.spool_since = None;
                self.held_since = None;
                return Found::Nothing;
            }
            return if t - start >= SPOOL {
                Found::Ground
            } else {
                Found::Nothing
            };
        }
        let held = target_z - z < -GROUND_LAG && still && self.near_ground;
        if !held {
            self.held_since = None;
            // At the creep's end with its reference caught up: nothing below.
            return if self.creep(since).is_none() && (target_z - z).abs() < GROUND_LAG {
                Found::NoGround
            } else {
                Found::Nothing
            };
        }
        let start = *self.held_since.get_or_insert(t);
        if t - start >= GROUND_HOLD {
            self.spool_since = Some(t);
        }
        Found::Nothing
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ATTACH: Vector3<f64> = Vector3::new(0.3, 0.1, 0.15);

    /// A robot 0.95 m from its attach point on a 1 m cable, kept 0.1 m slack.
    fn setdown() -> (SetDown, Vector3<f64>) {
        let centre = Vector3::new(0.0, 0.0, 0.1);
        let position = ATTACH + Vector3::new(0.05, -0.02, 0.95);
        (
            SetDown::new(&position, &ATTACH, &centre, &Vector3::x(), (1.0, 0.1), 5.0),
            position,
        )
    }

    #[test]
    fn the_swing_starts_where_the_robot_is_and_closes_in_to_its_slack_distance() {
        let (s, position) = setdown();
        let start = s.target(0.0);
        assert!((start.position - position).norm() < 1e-12);
        assert!(start.velocity.norm() < 1e-12);
        let first = (position - ATTACH).norm();
        let mut t = 0.0;
        while t < 12.0 {
            let target = s.target(t);
            let distance = (target.position - ATTACH).norm();
            // Never farther from the attach point than at the start; from RADIAL_TIME on, the
            // cable's length less the slack.
            assert!(distance <= first + 1e-12, "t {t}");
            if t >= RADIAL_TIME {
                assert!((distance - 0.9).abs() < 1e-12, "t {t}: {distance}");
            }
            // Velocity and acceleration are the position's derivatives.
            let h = 1e-5;
            let ahead = s.target(t + h);
            let behind = s.target(t - h);
            if (t - s.duration).abs() > 2.0 * h && t > 2.0 * h {
                let v = (ahead.position - behind.position) / (2.0 * h);
                assert!(
                    (v - target.velocity).norm() < 1e-6,
                    "t {t}: {v} vs {}",
                    target.velocity
                );
                let a = (ahead.velocity - behind.velocity) / (2.0 * h);
                assert!((a - target.acceleration).norm() < 1e-5, "t {t}");
            }
            t += 0.01;
        }
        // Level with the attach point at the swing's end, outward along its offset from the
        // payload's centre, and at rest there.
        let end = s.target(5.0);
        let away = (end.position - ATTACH).xy();
        assert!((end.position.z - ATTACH.z).abs() < 1e-12);
        let outward = Vector3::new(0.3, 0.1, 0.0).normalize();
        assert!(away.dot(&outward.xy()) > 0.85);
        assert!(end.velocity.norm() < 1e-12);
        // The creep reaches its speed and goes down.
        let creep = s.target(6.5);
        assert!((creep.velocity.norm() - SETDOWN_CREEP).abs() < 1e-9);
        assert!(creep.velocity.z < -0.9 * SETDOWN_CREEP);
        // Past the radial time, the swing's peak speed is 35/16 of its mean.
        let peak = (100..500)
            .map(|i| s.target(i as f64 * 0.01).velocity.norm())
            .fold(0.0, f64::max);
        let mean = s.radius * (s.to - s.from) / 5.0;
        assert!((peak / mean - 35.0 / 16.0).abs() < 1e-2, "{}", peak / mean);
    }

    #[test]
    fn a_robot_inward_of_or_below_its_attach_point_starts_its_swing_where_it_is() {
        let centre = Vector3::new(0.0, 0.0, 0.1);
        for offset in [
            Vector3::new(-0.2, 0.0, 0.8), // inward of the attach point (over the payload)
            Vector3::new(0.85, 0.0, -0.1), // out and a little below it
        ] {
            let position = ATTACH + offset;
            let s = SetDown::new(&position, &ATTACH, &centre, &Vector3::x(), (1.0, 0.1), 5.0);
            assert!(
                (s.target(0.0).position - position).norm() < 1e-12,
                "{offset}"
            );
            // It ends its swing level with the attach point or, already lower, where it was.
            let end = s.target(5.0).position;
            assert!(end.z <= ATTACH.z.max(position.z) + 1e-12, "{offset}: {end}");
            // The reference is continuous through the swing and the creep.
            let mut last = s.target(0.0).position;
            for i in 1..1500 {
                let now = s.target(i as f64 * 0.01).position;
                assert!(
                    (now - last).norm() < 0.01,
                    "{offset} at {} s",
                    i as f64 * 0.01
                );
                last = now;
            }
        }
    }

    /// Flies the set-down on a robot that follows its reference exactly down to `cushion` m
    /// above `floor`, is held there while it gives more than `gives_way` of its thrust (the
    /// cushion of its downwash), sinks at 0.2 m/s below that, and is stopped by the floor;
    /// returns when the ground was found, s.
    fn land_on(floor: f64, cushion: f64, gives_way: f64) -> f64 {
        let (mut s, _) = setdown();
        let dt = 0.004;
        let mut t = 0.0;
        let mut z = s.target(0.0).position.z;
        loop {
            let target = s.target(t);
            let vz;
            if target.position.z > (floor + cushion).min(z) {
                (z, vz) = (target.position.z, target.velocity.z);
            } else if z > floor && s.thrust_share(t) < gives_way {
                z = (z - 0.2 * dt).max(floor);
                vz = if z > floor { -0.2 } else { 0.0 };
            } else {
                vz = 0.0;
            }
            if s.found(t, t, z, vz, target.position.z) == Found::Ground {
                assert!(z <= floor + 1e-12, "found the ground at {z}, floor {floor}");
                return t;
            }
            t += dt;
            assert!(t < 30.0, "never found");
        }
    }

    #[test]
    fn the_ground_is_found_by_the_reference_running_ahead_never_in_flight() {
        let (mut s, _) = setdown();
        let dt = 0.004;
        // In the swing, or following the creep closely, nothing is found.
        let mut t = 0.0;
        while t < 7.0 {
            let target = s.target(t);
            let z = target.position.z + 0.01;
            assert_eq!(
                s.found(t, t, z, target.velocity.z, target.position.z),
                Found::Nothing
            );
            assert_eq!(s.thrust_share(t), 1.0);
            t += dt;
        }
        // Held by the ground 0.3 m below the attach point: found once the reference has run
        // ahead, the hold has passed and the thrust has spooled down.
        let floor = ATTACH.z - 0.3;
        let found = land_on(floor, 0.0, 1.0);
        assert!(found > 5.0 + GROUND_HOLD + SPOOL, "{found} s");
        // Held up 4 cm above it by a cushion that gives way at 70 % thrust: the spool lets it
        // sink and it lands later, on the ground.
        let cushioned = land_on(floor, 0.04, 0.7);
        assert!(cushioned > found, "{cushioned} vs {found}");
        // Without a ground the creep ends and the robot holds there.
        let (mut s, _) = setdown();
        let end = s.target(30.0);
        assert_eq!(
            s.found(30.0, 30.0, end.position.z, 0.0, end.position.z),
            Found::NoGround
        );
    }

    #[test]
    fn a_robot_held_up_far_above_where_it_rested_is_not_on_the_ground() {
        // Held 0.3 m below its attach point (its cable taut to a payload that slid), still, its
        // reference creeping on below it: told it is not near its resting height, it never
        // spools down nor stops its rotors; told it is, it finds "ground" there.
        for near in [false, true] {
            let (mut s, _) = setdown();
            s.set_near_ground(near);
            let held = ATTACH.z - 0.3;
            let dt = 0.004;
            let mut found = None;
            let mut t = 0.0;
            while t < 20.0 && found.is_none() {
                let target = s.target(t);
                let z = target.position.z.max(held);
                let vz = if target.position.z > held {
                    target.velocity.z
                } else {
                    0.0
                };
                if s.found(t, t, z, vz, target.position.z) == Found::Ground {
                    found = Some(t);
                }
                assert!(near || s.thrust_share(t) == 1.0, "t {t}");
                t += dt;
            }
            assert_eq!(found.is_some(), near, "near {near}");
        }
    }
}
