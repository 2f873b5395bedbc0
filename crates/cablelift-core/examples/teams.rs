//! Monte-Carlo flights of several teams on their scenario files: completion, tracking and the
//! consistency of every filter, one row per team.
//!
//! `cargo run --release --example teams -- [--seeds N] [--threads T] [--set key=value …]
//! [--attitude-ff on|off] FILE_OR_NAME …` (`--attitude-ff` sets the agents' attitude-rate
//! feed-forward, `AgentOptions::attitude_rate_feedforward`).
//!
//! A flight counts as completed when its outcome is `completed`, robot 1 reached `Done` and its
//! `Fly` window lasted the trajectory's planned length. Per team it prints: completions,
//! tracking RMSE per axis (x, y, z in cm; yaw in rad) averaged over the completed flights, and
//! the NEES of each robot's cable EKF (4 dof; the worst robot and the range over robots) and of
//! robot 1's payload ESKF (12 dof), each averaged over the completed flights at every step of
//! the window and then over the window, against the two-sided 95 % χ² band of an average of
//! that many runs (as `examples/consistency.rs` computes it). `examples/payload_parts.rs` gives
//! the payload filter's NEES by block.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use cablelift_core::estimation::chi_square_quantile;
use cablelift_core::model::ScenarioDocument;
use cablelift_core::world::{Phase, World};

#[derive(Default, Clone)]
struct Run {
    completed: bool,
    reason: String,
    rmse: [f64; 6],
    cable_nees: Vec<Vec<f64>>,
    payload_nees: Vec<f64>,
    angle_rmse: f64,
    rate_rmse: f64,
}

fn fly(document: &ScenarioDocument, seed: usize, attitude_ff: Option<bool>) -> Result<Run, String> {
    let scenario = document
        .with_override_str("seed", &seed.to_string())
        .and_then(|d| d.scenario())
        .map_err(|e| e.to_string())?;
    let dt = 1.0 / scenario.rates.control;
    let mut world = World::new(&scenario).map_err(|e| e.to_string())?;
    match attitude_ff {
        Some(true) => world = world.with_attitude_rate_feedforward(),
        Some(false) => world = world.without_attitude_rate_feedforward(),
        None => {}
    }
    let log = world.run().map_err(|e| e.to_string())?;
    let counts: Vec<String> = world
        .agents()
        .iter()
        .map(|a| {
            let c = a.detection_counts();
            format!("{}/{}/{}/{}", c.applied, c.gated, c.invalid, c.too_old)
        })
        .collect();
    let window = log.window();
    let summary = log.summary();
    let length = window.len() as f64 * dt;
    let outcome_ok = summary.outcome.as_ref().is_some_and(|o| o.completed());
    let completed = outcome_ok
        && summary.last_phase == Phase::Done
        && (length - cablelift_core::agent::trajectory_duration(&scenario.trajectory)).abs()
            <= 2.0 * dt;
    let reason = if completed {
        String::new()
    } else {
        format!(
            "{:?}, last phase {:?}, window {length:.2} s, detections applied/gated/invalid/old {}",
            summary.outcome,
            summary.last_phase,
            counts.join(" ")
        )
    };
    let n = scenario.team.len();
    let m = log.metrics();
    let angle_rmse = (m.cable.iter().map(|c| c.angle.rmse.powi(2)).sum::<f64>() / n as f64).sqrt();
    let rate_rmse = (m.cable.iter().map(|c| c.rate.rmse.powi(2)).sum::<f64>() / n as f64).sqrt();
    Ok(Run {
        completed,
        reason,
        rmse: summary.rmse,
        cable_nees: (0..n)
            .map(|k| window.iter().map(|&i| log.cable_nees[i][k]).collect())
            .collect(),
        payload_nees: window
            .iter()
            .map(|&i| log.payload_nees[i].unwrap_or(f64::NAN))
            .collect(),
        angle_rmse,
        rate_rmse,
    })
}

/// Mean over steps of the seed-averaged series, and the band of a `runs`-run average.
fn consistency(series: &[&Vec<f64>], dof: usize) -> (f64, f64, f64) {
    let runs = series.len();
    let len = series.iter().map(|s| s.len()).min().unwrap_or(0);
    let mut mean = 0.0;
    for j in 0..len {
        mean += series.iter().map(|s| s[j]).sum::<f64>() / runs as f64;
    }
    mean /= len.max(1) as f64;
    let low = chi_square_quantile(dof * runs, 0.025) / runs as f64;
    let high = chi_square_quantile(dof * runs, 0.975) / runs as f64;
    (mean, low, high)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut seeds = 20usize;
    let mut attitude_ff = None;
    let mut threads = 2usize;
    let mut sets: Vec<(String, String)> = Vec::new();
    let mut files: Vec<String> = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--seeds" => seeds = args.next().ok_or("--seeds N")?.parse()?,
            "--attitude-ff" => {
                attitude_ff = Some(args.next().ok_or("--attitude-ff on|off")? == "on")
            }
            "--threads" => threads = args.next().ok_or("--threads T")?.parse()?,
            "--set" => {
                let s = args.next().ok_or("--set key=value")?;
                let (k, v) = s.split_once('=').ok_or("overrides are key=value")?;
                sets.push((k.into(), v.into()));
            }
            _ => files.push(a),
        }
    }
    println!(
        "| team | done | x cm | y cm | z cm | yaw rad | cable NEES (4) worst [min–max] | band | payload NEES (12) | band | ξ rad | ξ̇ 1/s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for file in &files {
        let mut document = ScenarioDocument::load(file)?;
        for (k, v) in &sets {
            document = document.with_override_str(k, v)?;
        }
        let next = AtomicUsize::new(0);
        let runs: Mutex<Vec<(usize, Result<Run, String>)>> = Mutex::new(Vec::new());
        std::thread::scope(|scope| {
            for _ in 0..threads {
                scope.spawn(|| loop {
                    let seed = next.fetch_add(1, Ordering::SeqCst);
                    if seed >= seeds {
                        break;
                    }
                    let run = fly(&document, seed, attitude_ff);
                    runs.lock().unwrap().push((seed, run));
                });
            }
        });
        let mut runs = runs.into_inner().unwrap();
        runs.sort_by_key(|(s, _)| *s);
        let done: Vec<&Run> = runs
            .iter()
            .filter_map(|(_, r)| r.as_ref().ok().filter(|r| r.completed))
            .collect();
        for (seed, r) in &runs {
            match r {
                Err(e) => eprintln!("  {file} seed {seed}: error {e}"),
                Ok(r) if !r.completed => eprintln!("  {file} seed {seed}: {}", r.reason),
                _ => {}
            }
        }
        let name = std::path::Path::new(file)
            .file_stem()
            .map_or(file.clone(), |s| s.to_string_lossy().into_owned());
        if done.is_empty() {
            println!("| {name} | 0/{seeds} | | | | | | | | | | |");
            continue;
        }
        let k = done.len() as f64;
        let mean = |i: usize| done.iter().map(|r| r.rmse[i]).sum::<f64>() / k;
        let robots = done[0].cable_nees.len();
        let cables: Vec<f64> = (0..robots)
            .map(|j| {
                let s: Vec<&Vec<f64>> = done.iter().map(|r| &r.cable_nees[j]).collect();
                consistency(&s, 4).0
            })
            .collect();
        let s: Vec<&Vec<f64>> = done.iter().map(|r| &r.cable_nees[0]).collect();
        let (_, clo, chi) = consistency(&s, 4);
        let worst = cables
            .iter()
            .copied()
            .max_by(|a, b| ((a - 4.0).abs()).total_cmp(&(b - 4.0).abs()))
            .unwrap_or(f64::NAN);
        let cmin = cables.iter().copied().fold(f64::INFINITY, f64::min);
        let cmax = cables.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let s: Vec<&Vec<f64>> = done.iter().map(|r| &r.payload_nees).collect();
        let (pn, plo, phi) = consistency(&s, 12);
        let flag = |v: f64, lo: f64, hi: f64| if (lo..=hi).contains(&v) { "" } else { " ✗" };
        let cable_ok = cables.iter().all(|v| (clo..=chi).contains(v));
        println!(
            "| {name} | {}/{seeds} | {:.2} | {:.2} | {:.2} | {:.4} | {worst:.2} [{cmin:.2}–{cmax:.2}]{} | [{clo:.2}, {chi:.2}] | {pn:.2}{} | [{plo:.2}, {phi:.2}] | {:.4} | {:.3} |",
            done.len(),
            100.0 * mean(0),
            100.0 * mean(1),
            100.0 * mean(2),
            mean(5),
            if cable_ok { "" } else { " ✗" },
            flag(pn, plo, phi),
            done.iter().map(|r| r.angle_rmse).sum::<f64>() / k,
            done.iter().map(|r| r.rate_rmse).sum::<f64>() / k,
        );
    }
    Ok(())
}
