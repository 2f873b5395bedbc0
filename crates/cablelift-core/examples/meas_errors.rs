//! The errors of the payload ESKF's measurements against the truth, for telling how far their
//! claimed covariances and their whiteness hold: over the `Fly` phase of robot 1, every
//! robot's shared attach point (its VIO plus its cable EKF, as it would send it now) against
//! the true attach point, split into the VIO's and the cable's parts, and the pose and rigid
//! velocity those points give against the payload's true ones.
//!
//! `cargo run --release --example meas_errors -- SCENARIO [seeds] [key=value …]`
//!
//! Per part it prints the error's RMS per axis, its variance over the claimed one, and the
//! batch-means correlation factor `B · var(mean of B samples) / var(sample)` for blocks of
//! B = 10, 25, 50 and 125 control steps: the factor by which a filter that fuses the part at
//! every step as white noise over-counts its information (1 for white errors).

use cablelift_core::estimation::{payload_pose, pose_covariance, rigid_velocity, PoseMethod};
use cablelift_core::model::ScenarioDocument;
use cablelift_core::sim::Plant;
use cablelift_core::world::{FlightLog, Phase, World};
use nalgebra::{Matrix3, Vector3, Vector6};

const BLOCKS: [usize; 4] = [10, 25, 50, 125];

#[derive(Default)]
struct Series {
    /// Per seed, the samples (each a vector of components).
    runs: Vec<Vec<Vec<f64>>>,
    claimed: Vec<f64>,
}

impl Series {
    fn push(&mut self, new_run: bool, e: &[f64], claimed: f64) {
        if new_run || self.runs.is_empty() {
            self.runs.push(Vec::new());
        }
        self.runs.last_mut().unwrap().push(e.to_vec());
        self.claimed.push(claimed);
    }

    fn report(&self, name: &str) {
        let dims = self.runs[0].first().map_or(0, |v| v.len());
        let mut var = vec![0.0; dims];
        let mut count = 0.0;
        for r in &self.runs {
            for s in r {
                for (v, x) in var.iter_mut().zip(s) {
                    *v += x * x;
                }
                count += 1.0;
            }
        }
        let var: Vec<f64> = var.iter().map(|v| v / count).collect();
        let claimed = self.claimed.iter().sum::<f64>() / self.claimed.len() as f64;
        let mean_var = var.iter().sum::<f64>() / dims as f64;
        let factors: Vec<String> = BLOCKS
            .iter()
            .map(|&b| {
                // Block means of each component, around zero (the errors' mean belongs in them).
                let mut sum = 0.0;
                let mut n = 0.0;
                for r in &self.runs {
                    for chunk in r.chunks_exact(b) {
                        for d in 0..dims {
                            let m = chunk.iter().map(|s| s[d]).sum::<f64>() / b as f64;
                            sum += m * m;
                            n += 1.0;
                        }
                    }
                }
                format!("{:.1}", b as f64 * (sum / n) / mean_var)
            })
            .collect();
        println!(
            "{name:28} rms {} | var/claimed {:.2} | factor B={:?}: {}",
            var.iter()
                .map(|v| format!("{:.4}", v.sqrt()))
                .collect::<Vec<_>>()
                .join(" "),
            mean_var / claimed,
            BLOCKS,
            factors.join(" ")
        );
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "circle".into());
    let seeds: usize = args.next().map_or(Ok(4), |s| s.parse())?;
    let mut document = ScenarioDocument::load(&name)?;
    for set in args {
        let (key, value) = set.split_once('=').ok_or("overrides are key=value")?;
        document = document.with_override_str(key, value)?;
    }
    let mut vio_p = Series::default();
    let mut vio_v = Series::default();
    let mut cab_p = Series::default();
    let mut cab_v = Series::default();
    let mut pose_x = Series::default();
    let mut pose_t = Series::default();
    let mut vel_v = Series::default();
    let mut vel_w = Series::default();
    let mut drift_mean = Vec::new();
    let mut paths = (0.0, 0.0);
    for seed in 0..seeds {
        let scenario = document
            .with_override_str("seed", &seed.to_string())?
            .scenario()?;
        let dt = 1.0 / scenario.rates.control;
        let rho: Vec<Vector3<f64>> = scenario
            .team
            .robots
            .iter()
            .map(|r| r.attach_point)
            .collect();
        let lengths: Vec<f64> = scenario
            .team
            .robots
            .iter()
            .map(|r| r.cable_length)
            .collect();
        let method = match scenario.estimation.pose {
            cablelift_core::model::PoseMethodSpec::Svd => PoseMethod::Svd,
            cablelift_core::model::PoseMethodSpec::Kabsch => PoseMethod::Kabsch,
        };
        let mut world = World::new(&scenario)?;
        let mut log = FlightLog::default();
        let mut t = 0.0;
        let mut first = true;
        let mut pose_sum = Vector6::zeros();
        let mut pose_n = 0.0_f64;
        let mut last: Option<(Vector3<f64>, Vector3<f64>)> = None;
        while !world.done() {
            t += dt;
            world.run_until(t, &mut log)?;
            if world.agents()[0].phase() != Phase::Fly {
                continue;
            }
            let state = world.plant().state();
            let b = &state.payload;
            let now = (state.robots[0].body.position, b.position);
            if let Some((r, p)) = last {
                paths.0 += (now.0 - r).norm();
                paths.1 += (now.1 - p).norm();
            }
            last = Some(now);
            let r_l = b.orientation.to_rotation_matrix();
            let mut points = Vec::new();
            let mut velocities = Vec::new();
            let mut pcov = Vec::new();
            let mut vcov = Vec::new();
            for (k, a) in world.agents().iter().enumerate() {
                let Some(sp) = a.shared_point() else { continue };
                let arm = r_l * rho[k];
                let p_true = b.position + arm;
                let v_true = b.velocity + (r_l * b.angular_velocity).cross(&arm);
                let robot = &state.robots[k].body;
                let l = lengths[k];
                let est = a.estimates();
                let vio_pos = sp.position - est.cable_direction * l;
                let vio_vel = sp.velocity - est.cable_rate * l;
                let ep_vio = vio_pos - robot.position;
                let ev_vio = vio_vel - robot.velocity;
                let ep_cab = (sp.position - p_true) - ep_vio;
                let ev_cab = (sp.velocity - v_true) - ev_vio;
                let pc = a.cable_filter().covariance();
                let n = &scenario.noise;
                let cp = (pc.fixed_view::<3, 3>(0, 0) * (l * l)).trace() / 2.0;
                let cv = (pc.fixed_view::<3, 3>(3, 3) * (l * l)).trace() / 2.0;
                if k == 0 {
                    vio_p.push(first, ep_vio.as_slice(), n.vio_position.powi(2));
                    vio_v.push(first, ev_vio.as_slice(), n.vio_velocity.powi(2));
                    // Tangent plane: two dof of the three axes carry the cable's error.
                    cab_p.push(first, ep_cab.as_slice(), cp * 2.0 / 3.0);
                    cab_v.push(first, ev_cab.as_slice(), cv * 2.0 / 3.0);
                }
                points.push(sp.position);
                velocities.push(sp.velocity);
                pcov.push(sp.position_covariance);
                vcov.push(sp.velocity_covariance);
            }
            if points.len() == rho.len() {
                if let (Ok((x, r)), Some(c)) = (
                    payload_pose(&points, &rho, method),
                    pose_covariance(&rho, &r_l, &pcov),
                ) {
                    let ex = x - b.position;
                    let et = (r_l.inverse() * r).scaled_axis();
                    let cx = c.fixed_view::<3, 3>(0, 0).trace() / 3.0;
                    let ct = c.fixed_view::<3, 3>(3, 3).trace() / 3.0;
                    pose_x.push(first, ex.as_slice(), cx);
                    pose_t.push(first, et.as_slice(), ct);
                    let mut e6 = Vector6::zeros();
                    e6.fixed_rows_mut::<3>(0).copy_from(&ex);
                    e6.fixed_rows_mut::<3>(3).copy_from(&et);
                    pose_sum += e6;
                    pose_n += 1.0;
                }
                if let (Some((v, w)), Some(c)) = (
                    rigid_velocity(&rho, &r_l, &velocities),
                    pose_covariance(&rho, &r_l, &vcov),
                ) {
                    let ev = v - b.velocity;
                    let ew = w - b.angular_velocity;
                    vel_v.push(
                        first,
                        ev.as_slice(),
                        c.fixed_view::<3, 3>(0, 0).trace() / 3.0,
                    );
                    vel_w.push(
                        first,
                        ew.as_slice(),
                        c.fixed_view::<3, 3>(3, 3).trace() / 3.0,
                    );
                }
                first = false;
            }
        }
        let _ = Matrix3::<f64>::identity();
        drift_mean.push(pose_sum / pose_n.max(1.0));
    }
    println!("{name}, {seeds} seeds, robot 1's parts and the team's measurements; path of robot 1 / payload over the window {:.2}", paths.0 / paths.1);
    vio_p.report("robot 1 VIO position (m)");
    vio_v.report("robot 1 VIO velocity (m/s)");
    cab_p.report("robot 1 cable l·ξ (m)");
    cab_v.report("robot 1 cable l·ξ̇ (m/s)");
    pose_x.report("pose x (m)");
    pose_t.report("pose Θ (rad)");
    vel_v.report("velocity v (m/s)");
    vel_w.report("velocity Ω (rad/s)");
    let rms = |i: usize| {
        (drift_mean.iter().map(|d| d[i] * d[i]).sum::<f64>() / drift_mean.len() as f64).sqrt()
    };
    println!(
        "pose error's mean over the window, RMS over seeds: x {:.4} {:.4} {:.4} m, Θ {:.4} {:.4} {:.4} rad",
        rms(0), rms(1), rms(2), rms(3), rms(4), rms(5)
    );
    Ok(())
}
