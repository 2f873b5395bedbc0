//! What the cable EKF's process model (29) misses, measured in flight: the true tangential ξ̈
//! of every cable against the model's, with the measured thrust and the controller's a_k,c
//! that the filter uses, split into the thrust's part (rotor-speed noise) and the attach
//! point's (a_k − a_k,c)/l. For each part: RMS per tangent axis, and the white-noise density
//! that carries the same variance of the rate error over a horizon τ,
//! `q_eq(τ) = sqrt(Var(∫₀^τ e dt) / τ)` (1/s² per √Hz), for τ of one camera frame, 0.2 s and
//! 1 s: a white error has the same q_eq at every τ, a slow one a q_eq that grows with τ.
//!
//! `cargo run --release --example cable_model_error -- SCENARIO [seeds] [key=value …]`

use cablelift_core::model::ScenarioDocument;
use cablelift_core::sim::Plant;
use cablelift_core::world::{FlightLog, Phase, World};
use nalgebra::{Matrix3, Vector3};

struct Sample {
    fly: bool,
    u_meas: Vector3<f64>,
    a_c: Vector3<f64>,
    u_true: Vector3<f64>,
    xi: Vector3<f64>,
    xi_dot: Vector3<f64>,
    attach_vel: Vector3<f64>,
    nees: (f64, f64),
}

fn q_eq(e: &[Vector3<f64>], dt: f64, tau: f64) -> f64 {
    let n = (tau / dt).round().max(1.0) as usize;
    if e.len() <= n {
        return f64::NAN;
    }
    let mut sum = 0.0;
    let mut count = 0.0;
    for start in 0..e.len() - n {
        let s: Vector3<f64> = e[start..start + n].iter().sum::<Vector3<f64>>() * dt;
        sum += s.norm_squared() / 2.0; // per tangent axis
        count += 1.0;
    }
    (sum / count / (n as f64 * dt)).sqrt()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "circle".into());
    let seeds: usize = args.next().map_or(Ok(1), |s| s.parse())?;
    let mut document = ScenarioDocument::load(&name)?;
    for set in args {
        let (key, value) = set.split_once('=').ok_or("overrides are key=value")?;
        document = document.with_override_str(key, value)?;
    }
    let mut parts: Vec<Vec<Vec<Vector3<f64>>>> = Vec::new(); // [part][robot] → series
    let mut nees: Vec<(f64, f64, usize)> = Vec::new();
    let mut dt = 0.0;
    for seed in 0..seeds {
        let scenario = document
            .with_override_str("seed", &seed.to_string())?
            .scenario()?;
        dt = 1.0 / scenario.rates.control;
        let g = scenario.physics.gravity;
        let n = scenario.team.len();
        let mut world = World::new(&scenario)?;
        let mut log = FlightLog::default();
        let mut samples: Vec<Vec<Sample>> = (0..n).map(|_| Vec::new()).collect();
        let mut t = 0.0;
        while !world.done() {
            t += dt;
            world.run_until(t, &mut log)?;
            let state = world.plant().state();
            let pl = &state.payload;
            let r_l = pl.orientation.to_rotation_matrix();
            let fly = world.agents()[0].phase() == Phase::Fly;
            for (k, agent) in world.agents().iter().enumerate() {
                let robot = &scenario.team.robots[k];
                let rs = &state.robots[k];
                let input = agent.cable_filter().input_at(f64::INFINITY);
                let kf = robot.rotor.thrust_coefficient;
                let f: f64 = rs.rotor_speeds.iter().map(|w| kf * w * w).sum();
                let u_true = rs.body.orientation * Vector3::z() * f;
                let rho = robot.attach_point;
                let p = pl.position + r_l * rho;
                let pv = pl.velocity + r_l * pl.angular_velocity.cross(&rho);
                let d = p - rs.body.position;
                let xi = d.normalize();
                let dv = pv - rs.body.velocity;
                let xi_dot = (dv - xi * xi.dot(&dv)) / d.norm();
                let (nd, nr) = agent.cable_filter().nees_parts(&xi, &xi_dot);
                let (u_meas, a_c) =
                    input.map_or((u_true, Vector3::z() * g), |i| (i.thrust, i.acceleration));
                samples[k].push(Sample {
                    fly,
                    u_meas,
                    a_c,
                    u_true,
                    xi,
                    xi_dot,
                    attach_vel: pv,
                    nees: (nd, nr),
                });
            }
        }
        if parts.is_empty() {
            parts = vec![vec![Vec::new(); n]; 4];
            nees = vec![(0.0, 0.0, 0); n];
        }
        for (k, s) in samples.iter().enumerate() {
            let robot = &scenario.team.robots[k];
            let (m, l) = (robot.mass, robot.cable_length);
            let model = |u: &Vector3<f64>, a: &Vector3<f64>, xi: &Vector3<f64>| {
                let pi = Matrix3::identity() - xi * xi.transpose();
                -(pi * (u - a * m)) / (m * l)
            };
            for i in 1..s.len().saturating_sub(1) {
                if !(s[i].fly && s[i - 1].fly && s[i + 1].fly) {
                    continue;
                }
                let pi = Matrix3::identity() - s[i].xi * s[i].xi.transpose();
                let xi_ddot = pi * (s[i + 1].xi_dot - s[i - 1].xi_dot) / (2.0 * dt);
                let a_true =
                    (s[i + 1].attach_vel - s[i - 1].attach_vel) / (2.0 * dt) + Vector3::z() * g;
                let total = xi_ddot - model(&s[i].u_meas, &s[i].a_c, &s[i].xi);
                let thrust = model(&s[i].u_true, &s[i].a_c, &s[i].xi)
                    - model(&s[i].u_meas, &s[i].a_c, &s[i].xi);
                let attach = pi * (a_true - s[i].a_c) / l;
                let residual = xi_ddot - model(&s[i].u_true, &a_true, &s[i].xi);
                parts[0][k].push(total);
                parts[1][k].push(thrust);
                parts[2][k].push(attach);
                parts[3][k].push(residual);
                nees[k].0 += s[i].nees.0;
                nees[k].1 += s[i].nees.1;
                nees[k].2 += 1;
            }
        }
    }
    println!(
        "{name}, {seeds} seeds: ξ̈ model error per tangent axis, 1/s² (RMS) and q_eq(τ) 1/s²/√Hz"
    );
    let names = [
        "total (what the EKF sees)",
        "thrust (rotor-speed noise)",
        "attach (a_k − a_k,c)/l",
        "residual (model with truth)",
    ];
    for (k, _) in parts[0].iter().enumerate() {
        println!(
            "robot {}: NEES parts direction {:.2} (2), rate {:.2} (2)",
            k + 1,
            nees[k].0 / nees[k].2 as f64,
            nees[k].1 / nees[k].2 as f64
        );
        for (p, what) in names.iter().enumerate() {
            let e = &parts[p][k];
            let rms =
                (e.iter().map(|v| v.norm_squared() / 2.0).sum::<f64>() / e.len() as f64).sqrt();
            println!(
                "  {what:<30} RMS {rms:8.3}  q_eq 0.04 s {:.4}  0.2 s {:.4}  1 s {:.4}",
                q_eq(e, dt, 0.04),
                q_eq(e, dt, 0.2),
                q_eq(e, dt, 1.0)
            );
        }
    }
    Ok(())
}
