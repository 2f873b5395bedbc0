//! The cable EKF and the payload ESKF on their own models: consistency over Monte-Carlo runs
//! (NEES in the χ² band), latency handled by the state history exactly as if on time, the
//! S² constraint kept, outliers gated.
#![allow(clippy::needless_range_loop)]

use cablelift_core::estimation::{
    chi_square_quantile, AttachMeasurement, CableEkf, CableInput, PayloadEskf, PayloadState,
    Update, RECOVERY_FRAMES,
};
use cablelift_core::model::{CableFilter, PayloadFilter};
use nalgebra::{Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

const MASS: f64 = 0.25;
const LENGTH: f64 = 0.5;
const IMU_DT: f64 = 0.004;
const FRAME_STEPS: usize = 10; // 25 Hz
const LATENCY_STEPS: usize = 8; // 32 ms
const PIXEL_SIGMA: f64 = 0.001; // m on each axis of p^B

fn normal3(rng: &mut Xoshiro256PlusPlus, sigma: f64) -> Vector3<f64> {
    Vector3::from_fn(|_, _| sigma * rng.sample::<f64, _>(StandardNormal))
}

/// The input at step `i`: a swinging thrust and a slowly turning attitude.
/// Of NEES sums over `runs` runs at each settled step: the mean NEES per run and step, and
/// the share of steps whose run average lies in the 95 % χ² band of a `runs`-run average.
fn nees_summary(name: &str, settled: &[f64], runs: usize, dof: usize) -> (f64, f64) {
    let r = runs as f64;
    let low = chi_square_quantile(dof * runs, 0.025) / r;
    let high = chi_square_quantile(dof * runs, 0.975) / r;
    let inside = settled
        .iter()
        .filter(|&&s| (low..=high).contains(&(s / r)))
        .count() as f64
        / settled.len() as f64;
    let mean = settled.iter().sum::<f64>() / (settled.len() as f64 * r);
    eprintln!(
        "{name}: mean NEES {mean:.3} ({dof} dof), {:.1} % of steps in [{low:.2}, {high:.2}]",
        100.0 * inside
    );
    (mean, inside)
}

fn input(i: usize) -> CableInput {
    let t = i as f64 * IMU_DT;
    CableInput {
        thrust: Vector3::new(0.4 * (1.3 * t).sin(), 0.3 * (0.7 * t).cos(), 3.27),
        acceleration: Vector3::new(0.0, 0.0, 9.81),
        attitude: Rotation3::from_euler_angles(0.1 * (0.5 * t).sin(), -0.05, 0.3 * t),
        angular_velocity: Vector3::new(0.05 * (0.5 * t).cos(), 0.0, 0.3),
    }
}

/// The true cable, integrated in fine substeps with white ξ̈ noise of density `q`.
struct Truth {
    xi: Vector3<f64>,
    v: Vector3<f64>,
}

impl Truth {
    fn advance(&mut self, u: &CableInput, q: f64, rng: &mut Xoshiro256PlusPlus) {
        let substeps = 40;
        let h = IMU_DT / substeps as f64;
        for _ in 0..substeps {
            let f = (u.thrust - u.acceleration * MASS) / (MASS * LENGTH);
            let pi = Matrix3::identity() - self.xi * self.xi.transpose();
            let noise = pi * normal3(rng, q / h.sqrt());
            let accel = self.xi.cross(&self.xi.cross(&f)) - self.xi * self.v.norm_squared() + noise;
            self.v += accel * h;
            self.xi = (self.xi + self.v * h).normalize();
            self.v -= self.xi * self.xi.dot(&self.v);
        }
    }
}

fn measurement(
    truth: &Truth,
    u: &CableInput,
    stamp: f64,
    rng: &mut Xoshiro256PlusPlus,
) -> AttachMeasurement {
    AttachMeasurement {
        stamp,
        position: u.attitude.inverse() * truth.xi * LENGTH + normal3(rng, PIXEL_SIGMA),
        position_covariance: Matrix3::identity() * PIXEL_SIGMA.powi(2),
        rate: None,
    }
}

/// The filter told the truth's noise, with its gate opened (a 0.999 gate would rightly
/// refuse a few of the thousands of detections of a Monte-Carlo study).
fn filter_tuning(q: f64) -> CableFilter {
    CableFilter {
        process_noise: q.into(),
        gate: 1.0 - 1e-12,
        ..CableFilter::default()
    }
}

/// One run on a cable whose truth follows (29) with white ξ̈ of density `q`: at every IMU
/// step the truth moves and `ekf` predicts, every frame a detection is taken and fused
/// `LATENCY_STEPS` later (`check` sees each update's outcome at its step), and the NEES of each
/// step is added to `total`.
fn run_cable(
    ekf: &mut CableEkf,
    truth: &mut Truth,
    q: f64,
    rng: &mut Xoshiro256PlusPlus,
    total: &mut [f64],
    check: &dyn Fn(usize, Update, &CableEkf, &Truth),
) {
    let mut pending: Vec<(usize, AttachMeasurement)> = Vec::new();
    for (i, sum) in total.iter_mut().enumerate() {
        let u = input(i);
        truth.advance(&u, q, rng);
        let t = (i + 1) as f64 * IMU_DT;
        ekf.predict(t, &input(i + 1)).unwrap();
        if (i + 1) % FRAME_STEPS == 0 {
            pending.push((
                i + 1 + LATENCY_STEPS,
                measurement(truth, &input(i + 1), t, rng),
            ));
        }
        pending.retain(|(due, m)| {
            if *due == i + 1 {
                let outcome = ekf.update(m).unwrap();
                check(i, outcome, ekf, truth);
                false
            } else {
                true
            }
        });
        *sum += ekf.nees(&truth.xi, &truth.v);
    }
}

#[test]
fn the_cable_ekf_is_consistent_on_its_own_model() {
    // 20 runs of 8 s: the truth follows (29) with the noise the filter assumes, detections
    // arrive 32 ms late. At every step the NEES averaged over the runs must lie in the
    // two-sided 95 % band of χ²(4·20)/20 about as often as that band promises.
    let runs = 20;
    let steps = 2000;
    let q = 1.0;
    let mut total = vec![0.0; steps];
    for seed in 0..runs {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut truth = Truth {
            xi: Vector3::new(0.05, -0.03, -1.0).normalize(),
            v: Vector3::zeros(),
        };
        let mut ekf = CableEkf::new(MASS, LENGTH, &filter_tuning(q), IMU_DT).unwrap();
        // Start from the truth perturbed by the initial uncertainty it is told.
        let tuning = filter_tuning(q);
        let start = Rotation3::new(
            (Matrix3::identity() - truth.xi * truth.xi.transpose())
                * normal3(&mut rng, tuning.initial_direction),
        ) * truth.xi;
        ekf.reset(
            0.0,
            &start,
            &Vector3::zeros(),
            tuning.initial_direction,
            tuning.initial_rate,
        )
        .unwrap();
        run_cable(
            &mut ekf,
            &mut truth,
            q,
            &mut rng,
            &mut total,
            &|i, o, ekf, truth| {
                assert!(
                    o.applied(),
                    "{o:?} at step {i} seed {seed}: truth {} est {} P {}",
                    truth.xi,
                    ekf.direction(),
                    ekf.covariance()
                );
            },
        );
    }
    let (mean, inside) = nees_summary("cable EKF", &total[250..], runs as usize, 4);
    assert!((3.6..=4.4).contains(&mean), "mean NEES {mean}");
    assert!(inside >= 0.85, "{inside}");
}

/// 20 runs of 8 s of an adaptive cable EKF (`process_noise = "auto"`, seeds from `seed`) on a
/// cable whose truth follows (29) with white noise of density `q_true`; `prepare` sets the
/// filter up before it starts. Returns the density it adapted to (geometric mean over the
/// runs) and the NEES summed over the runs at every step. With `gated_until`, a detection
/// gated after that step fails the test.
fn adaptive_runs(
    q_true: f64,
    seed: u64,
    prepare: &dyn Fn(&mut CableEkf),
    gated_until: Option<usize>,
) -> (f64, Vec<f64>) {
    let runs = 20;
    let steps = 2000;
    let mut total = vec![0.0; steps];
    let mut adapted = 0.0;
    for run in 0..runs {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed + run);
        let mut truth = Truth {
            xi: Vector3::new(0.05, -0.03, -1.0).normalize(),
            v: Vector3::zeros(),
        };
        let tuning = CableFilter {
            gate: 1.0 - 1e-12,
            ..CableFilter::default()
        };
        let mut ekf = CableEkf::new(MASS, LENGTH, &tuning, IMU_DT).unwrap();
        assert!(ekf.adaptive());
        assert!((ekf.process_noise().0 - 0.035).abs() < 1e-12);
        prepare(&mut ekf);
        ekf.reset(0.0, &truth.xi, &Vector3::zeros(), 1e-3, 1e-2)
            .unwrap();
        ekf.set_adapting(true);
        run_cable(
            &mut ekf,
            &mut truth,
            q_true,
            &mut rng,
            &mut total,
            &|i, o, _, _| {
                if let Some(until) = gated_until {
                    assert!(o.applied() || i < until, "gated at step {i}");
                }
            },
        );
        adapted += ekf.process_noise().0.ln() / runs as f64;
    }
    (adapted.exp(), total)
}

#[test]
fn an_adaptive_cable_ekf_finds_the_noise_of_its_cable() {
    // `process_noise = "auto"` starts at 0.0175 m/s² per √Hz over l = 0.035 1/s² per √Hz and
    // must find the truth's density ten times larger from its innovations alone, and be
    // consistent once it has (after 4 s of the 8); told three times too much, it must lower it.
    for q_true in [0.35, 0.012] {
        // Until it has adapted, a filter told a tenth of the noise gates some detections
        // (which count in its adaptation); afterwards none.
        let (adapted, total) = adaptive_runs(q_true, 100, &|_| {}, Some(1000));
        eprintln!("truth q {q_true}: adapted to {adapted:.4} (geometric mean over the runs)");
        let (mean, _) = nees_summary("adaptive cable EKF", &total[1000..], 20, 4);
        if q_true > 0.035 {
            assert!(
                (0.6 * q_true..=1.6 * q_true).contains(&adapted),
                "adapted {adapted}, truth {q_true}"
            );
            assert!((3.4..=4.6).contains(&mean), "mean NEES {mean}");
        } else {
            // Down is slower: where the detections' noise dominates the innovations, a
            // smaller q changes them little. The filter moves the right way and stays on the
            // safe side (measured: 0.022 after 8 s, NEES 2.4).
            assert!(adapted < 0.75 * 0.035, "adapted {adapted}");
            assert!((1.5..=4.4).contains(&mean), "mean NEES {mean}");
        }
    }
}

#[test]
fn an_adaptive_cable_ekf_finds_its_noise_under_a_gain_of_its_own() {
    // The gain follows a payload mode of 7 rad/s (its density 0.18, five times the truth's):
    // the innovations of such a filter hardly show the process noise, and matched on them the
    // density would sink. Matched on its twin's (whose gain is the error model's), the filter
    // must find the truth's 0.1 and report the error covariance of its own gain consistently.
    let q_true = 0.1;
    let follow = |ekf: &mut CableEkf| {
        ekf.follow_mode(7.0, 0.002, 0.04).unwrap();
        assert!(ekf.process_noise().1 > 5.0 * ekf.process_noise().0);
    };
    let (adapted, total) = adaptive_runs(q_true, 300, &follow, None);
    eprintln!("truth q {q_true}, gain 0.18: adapted to {adapted:.4} (geometric mean)");
    let (mean, _) = nees_summary("adaptive cable EKF, gain of its own", &total[1000..], 20, 4);
    assert!(
        (0.6 * q_true..=1.6 * q_true).contains(&adapted),
        "adapted {adapted}, truth {q_true}"
    );
    // Inside the two-sided 95 % band of a 20-run average of χ²(4).
    assert!((2.86..=5.33).contains(&mean), "mean NEES {mean}");
}

#[test]
fn a_cable_ekf_follows_the_payloads_mode_with_its_gain_only() {
    // The gain's density has the floor of three times the mode's bandwidth, the covariance it
    // reports does not; a fixed tuning is left alone.
    let mut ekf = CableEkf::new(MASS, LENGTH, &CableFilter::default(), IMU_DT).unwrap();
    ekf.follow_mode(7.0, 0.002, 0.04).unwrap();
    let (q, gain) = ekf.process_noise();
    let floor = cablelift_core::estimation::cable::noise_for_bandwidth(21.0, 0.002, 0.04);
    assert!(
        (gain - floor).abs() < 1e-12 && q < gain,
        "{q} {gain} {floor}"
    );
    let mut fixed = CableEkf::new(MASS, LENGTH, &filter_tuning(0.1), IMU_DT).unwrap();
    fixed.follow_mode(7.0, 0.002, 0.04).unwrap();
    assert_eq!(fixed.process_noise(), (0.1, 0.1));
    assert!(!fixed.adaptive());
    assert!(ekf.follow_mode(f64::NAN, 0.002, 0.04).is_err());
    // The paper's team: yaw √(m g Σ r²/l / (n J)) = 6.1 rad/s, faster than its swing √(g/l).
    let rho = [
        Vector3::new(-0.154, 0.267, 0.011),
        Vector3::new(0.308, 0.0, 0.011),
        Vector3::new(-0.154, -0.267, 0.011),
    ];
    let omega = cablelift_core::estimation::cable::payload_mode_frequency(
        0.25, 0.01246, &rho, &[0.5; 3], 9.81,
    );
    assert!((omega - 6.11).abs() < 0.01, "{omega}");
}

#[test]
fn a_late_detection_lands_where_it_belongs() {
    // Two filters see the same inputs and detections; one gets each detection on time, the
    // other 32 ms later. Replaying the history must make them agree to rounding.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let mut truth = Truth {
        xi: Vector3::new(0.1, 0.05, -1.0).normalize(),
        v: Vector3::new(0.02, -0.01, 0.0),
    };
    let tuning = filter_tuning(1.0);
    let mut on_time = CableEkf::new(MASS, LENGTH, &tuning, IMU_DT).unwrap();
    let mut late = on_time.clone();
    let mut pending = Vec::new();
    // Frames for 2 s, then 0.1 s more so that the last one is delivered too.
    for i in 0..525 {
        truth.advance(&input(i), 1.0, &mut rng);
        let t = (i + 1) as f64 * IMU_DT;
        on_time.predict(t, &input(i + 1)).unwrap();
        late.predict(t, &input(i + 1)).unwrap();
        if (i + 1) % FRAME_STEPS == 0 && i < 500 {
            let m = measurement(&truth, &input(i + 1), t, &mut rng);
            assert!(on_time.update(&m).unwrap().applied());
            pending.push((i + 1 + LATENCY_STEPS, m));
        }
        pending.retain(|(due, m)| {
            if *due == i + 1 {
                assert!(late.update(m).unwrap().applied());
                false
            } else {
                true
            }
        });
    }
    assert!(pending.is_empty());
    let diff_state = (on_time.state() - late.state()).norm();
    let diff_cov = (on_time.covariance() - late.covariance()).norm();
    assert!(
        diff_state < 1e-10 && diff_cov < 1e-12,
        "{diff_state} {diff_cov}"
    );
    // The state stays on the manifold.
    let xi = late.direction();
    assert!((xi.norm() - 1.0).abs() < 1e-12);
    assert!(xi.dot(&late.direction_rate()).abs() < 1e-12);
}

#[test]
fn a_detection_older_than_the_history_is_refused_and_an_outlier_gated() {
    let tuning = CableFilter {
        process_noise: 1.0.into(),
        ..CableFilter::default()
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let mut truth = Truth {
        xi: Vector3::new(0.05, 0.0, -1.0).normalize(),
        v: Vector3::zeros(),
    };
    let mut ekf = CableEkf::new(MASS, LENGTH, &tuning, IMU_DT).unwrap();
    for i in 0..250 {
        truth.advance(&input(i), 1.0, &mut rng);
        let t = (i + 1) as f64 * IMU_DT;
        ekf.predict(t, &input(i + 1)).unwrap();
        if (i + 1) % FRAME_STEPS == 0 {
            assert!(ekf
                .update(&measurement(&truth, &input(i + 1), t, &mut rng))
                .unwrap()
                .applied());
        }
    }
    let before = (ekf.state(), ekf.covariance());
    let old = AttachMeasurement {
        stamp: ekf.time() - 0.5,
        ..measurement(&truth, &input(250), ekf.time(), &mut rng)
    };
    assert_eq!(ekf.update(&old).unwrap(), Update::TooOld);
    // A detection 0.2 rad off the cable (a reflection, another robot's tag).
    let u = input(250);
    let off = Rotation3::new(Vector3::new(0.2, 0.0, 0.0)) * truth.xi;
    let wrong = AttachMeasurement {
        stamp: ekf.time(),
        position: u.attitude.inverse() * off * LENGTH,
        position_covariance: Matrix3::identity() * PIXEL_SIGMA.powi(2),
        rate: None,
    };
    let outcome = ekf.update(&wrong).unwrap();
    assert!(
        matches!(outcome, Update::Rejected { nis } if nis > chi_square_quantile(3, 0.999)),
        "{outcome:?}"
    );
    assert_eq!((ekf.state(), ekf.covariance()), before);
}

#[test]
fn the_payload_eskf_is_consistent_on_its_own_model() {
    // A payload whose acceleration and angular acceleration are white noise of the densities
    // the filter assumes, pose measurements at 250 Hz with the covariance it is told.
    let runs = 20;
    let steps = 1500;
    let dt = 0.004;
    let filter = PayloadFilter {
        gate: 1.0 - 1e-12,
        ..PayloadFilter::default()
    };
    let (qa, qw) = (
        filter.process_acceleration,
        filter.process_angular_acceleration,
    );
    let sigma = [0.004, 0.01];
    let mut cov = Matrix6::zeros();
    for i in 0..3 {
        cov[(i, i)] = sigma[0] * sigma[0];
        cov[(3 + i, 3 + i)] = sigma[1] * sigma[1];
    }
    let mut total = vec![0.0; steps];
    for seed in 0..runs {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(100 + seed);
        let mut truth = PayloadState {
            position: Vector3::new(0.0, 0.0, 0.3),
            attitude: UnitQuaternion::identity(),
            velocity: Vector3::new(0.3, 0.0, 0.0),
            angular_velocity: Vector3::new(0.0, 0.0, 0.2),
        };
        let start = PayloadState {
            position: truth.position + normal3(&mut rng, 0.005),
            attitude: truth.attitude * UnitQuaternion::from_scaled_axis(normal3(&mut rng, 0.01)),
            velocity: truth.velocity + normal3(&mut rng, 0.01),
            angular_velocity: truth.angular_velocity + normal3(&mut rng, 0.02),
        };
        let mut eskf = PayloadEskf::new(0.0, &start, [0.005, 0.01, 0.01, 0.02], &filter).unwrap();
        let none = (Vector3::zeros(), Vector3::zeros());
        for i in 0..steps {
            // Truth: fine substeps of white (angular) acceleration.
            let substeps = 20;
            let h = dt / substeps as f64;
            for _ in 0..substeps {
                let a = normal3(&mut rng, qa / h.sqrt());
                let alpha = normal3(&mut rng, qw / h.sqrt());
                truth.position += truth.velocity * h + a * (0.5 * h * h);
                truth.velocity += a * h;
                truth.attitude *= UnitQuaternion::from_scaled_axis(truth.angular_velocity * h);
                truth.angular_velocity += alpha * h;
            }
            let t = (i + 1) as f64 * dt;
            eskf.predict(t, &none, &Matrix6::zeros()).unwrap();
            let z_x = truth.position + normal3(&mut rng, sigma[0]);
            let z_q =
                truth.attitude * UnitQuaternion::from_scaled_axis(normal3(&mut rng, sigma[1]));
            let o = eskf.update(&z_x, &z_q, &cov).unwrap();
            assert!(o.applied(), "{o:?} at step {i}");
            total[i] += eskf.nees(&truth);
        }
    }
    let (mean, inside) = nees_summary("payload ESKF", &total[250..], runs as usize, 12);
    assert!((11.0..=13.0).contains(&mean), "mean NEES {mean}");
    assert!(inside >= 0.85, "{inside}");
}

#[test]
fn the_eskf_keeps_the_uncertainty_of_a_drifting_measurement() {
    // Pose measurements carrying a bias that random-walks as the filter is told: the
    // covariance of the position must grow with the bias's, not shrink to the white noise's.
    let filter = PayloadFilter::default();
    let state = PayloadState {
        position: Vector3::zeros(),
        attitude: UnitQuaternion::identity(),
        velocity: Vector3::zeros(),
        angular_velocity: Vector3::zeros(),
    };
    let mut eskf = PayloadEskf::new(0.0, &state, [0.001, 0.001, 0.001, 0.001], &filter).unwrap();
    let growth = Matrix6::identity() * 1e-4; // (1 cm)² per second
    let cov = Matrix6::identity() * 1e-6;
    let none = (Vector3::zeros(), Vector3::zeros());
    for i in 0..2500 {
        eskf.predict((i + 1) as f64 * 0.004, &none, &growth)
            .unwrap();
        eskf.update(&Vector3::zeros(), &UnitQuaternion::identity(), &cov)
            .unwrap();
    }
    // After 10 s the bias alone has σ² = 1e-3 m². The filter separates some of it by its
    // roughness (a random walk, against a smooth payload), but the position's variance must
    // stay of its order, three decades above what the white noise alone would leave.
    let var = eskf.covariance()[(0, 0)];
    eprintln!("position variance {var:.3e} m² with a bias of variance 1e-3 m²");
    assert!(var > 0.25e-3 && var < 1.2e-3, "{var}");
}

/// A filter on its cable, told an attach-point acceleration `bias` off the truth's from step
/// `wrong.0` to `wrong.1` (an input its model cannot know, as a wind taking the payload off
/// the ground), with the default gate. Returns, per detection, its step and outcome, the
/// filter's angle from the truth after it (rad) and the filter.
fn wrongly_driven(
    tuning: &CableFilter,
    bias: Vector3<f64>,
    wrong: (usize, usize),
    steps: usize,
    seed: u64,
) -> (Vec<(usize, Update, f64)>, CableEkf) {
    let q = 0.05;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut truth = Truth {
        xi: Vector3::new(0.05, 0.0, -1.0).normalize(),
        v: Vector3::zeros(),
    };
    let tuning = CableFilter {
        process_noise: q.into(),
        ..tuning.clone()
    };
    let mut ekf = CableEkf::new(MASS, LENGTH, &tuning, IMU_DT).unwrap();
    ekf.follow_mode(5.0, PIXEL_SIGMA / LENGTH, FRAME_STEPS as f64 * IMU_DT)
        .unwrap();
    let told = |i: usize| {
        let mut u = input(i);
        if (wrong.0..wrong.1).contains(&i) {
            u.acceleration += bias;
        }
        u
    };
    let mut seen = Vec::new();
    for i in 0..steps {
        truth.advance(&input(i), q, &mut rng);
        let t = (i + 1) as f64 * IMU_DT;
        ekf.predict(t, &told(i + 1)).unwrap();
        if (i + 1) % FRAME_STEPS == 0 {
            let outcome = ekf
                .update(&measurement(&truth, &input(i + 1), t, &mut rng))
                .unwrap();
            let angle = ekf.direction().angle(&truth.xi);
            seen.push((i + 1, outcome, angle));
        }
    }
    (seen, ekf)
}

#[test]
fn a_filter_whose_gate_refuses_its_cable_takes_it_back_after_a_run_of_agreeing_detections() {
    // 2 m/s² sideways for 0.6 s: a ξ̈ error of 4 1/s² that the density (0.05 1/s² per √Hz)
    // cannot explain; the prediction leaves the gate within a few frames.
    let bias = Vector3::new(2.0, 0.0, 0.0);
    let (wrong, steps) = ((250, 400), 750);
    let stuck = CableFilter {
        recover: false,
        ..CableFilter::default()
    };
    let (without, ekf) = wrongly_driven(&stuck, bias, wrong, steps, 3);
    assert_eq!(ekf.recoveries(), 0);
    let first_refused = without
        .iter()
        .position(|(_, o, _)| matches!(o, Update::Rejected { .. }))
        .expect("the wrong input takes the prediction out of the gate");
    // Without recovery it never comes back: every later detection is refused, and the
    // estimate ends far from the cable even though the input is right again.
    assert!(without[first_refused..]
        .iter()
        .all(|(_, o, _)| matches!(o, Update::Rejected { .. })));
    assert!(without.last().unwrap().2 > 0.1, "{:?}", without.last());

    let (with, ekf) = wrongly_driven(&CableFilter::default(), bias, wrong, steps, 3);
    // The same detections up to the first refusal; then runs of exactly RECOVERY_FRAMES − 1
    // refused detections, each ended by one fused with the covariance inflated.
    assert_eq!(with[..first_refused], without[..first_refused]);
    let mut run = 0;
    for (step, outcome, _) in &with[first_refused..] {
        match outcome {
            Update::Rejected { .. } => run += 1,
            Update::Applied { .. } => {
                assert!(
                    run == 0 || run == RECOVERY_FRAMES - 1,
                    "a run of {run} refused detections ended at step {step}"
                );
                run = 0;
            }
            other => panic!("{other:?}"),
        }
    }
    assert!(ekf.recoveries() >= 1);
    // Once the input is right again, the filter is back on its cable: within 3σ of the
    // detection noise (1 mm on a 0.5 m cable) at every frame of the last 0.5 s.
    let settled: Vec<_> = with.iter().filter(|(s, _, _)| *s > steps - 125).collect();
    assert!(
        settled
            .iter()
            .all(|(_, o, a)| o.applied() && *a < 3.0 * 3.0 * PIXEL_SIGMA / LENGTH),
        "{settled:?}"
    );
}

#[test]
fn detections_that_do_not_agree_never_open_the_gate() {
    // A filter on its cable, every frame a false detection instead of the tag: 0.5–1.2 rad off
    // the cable on alternate sides (no two in a row agree), or one standing still 0.6 rad off
    // it, across, for RECOVERY_FRAMES − 1 frames at a time. None is fused: the state is that
    // of a filter that saw nothing.
    let tuning = CableFilter {
        process_noise: 0.02.into(),
        ..CableFilter::default()
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let mut ekf = CableEkf::new(MASS, LENGTH, &tuning, IMU_DT).unwrap();
    ekf.follow_mode(5.0, PIXEL_SIGMA / LENGTH, FRAME_STEPS as f64 * IMU_DT)
        .unwrap();
    // On its cable, hanging, to 2 mrad.
    ekf.reset(0.0, &-Vector3::z(), &Vector3::zeros(), 0.002, 0.01)
        .unwrap();
    let mut blind = ekf.clone();
    let standing = Rotation3::new(Vector3::new(0.0, 0.6, 0.0)) * Vector3::new(0.0, 0.0, -1.0);
    let mut refused = 0;
    // 4 s: the covariance, growing without a fused detection, stays 5σ inside the nearest.
    for i in 0..1000 {
        let t = (i + 1) as f64 * IMU_DT;
        let u = input(i + 1);
        ekf.predict(t, &u).unwrap();
        blind.predict(t, &u).unwrap();
        if (i + 1) % FRAME_STEPS == 0 {
            let frame = (i + 1) / FRAME_STEPS;
            let direction = if (5..5 + RECOVERY_FRAMES - 1).contains(&(frame % 10)) {
                standing
            } else {
                let side = if frame.is_multiple_of(2) { 1.0 } else { -1.0 };
                let off = side * rng.random_range(0.5..1.2);
                Rotation3::new(Vector3::new(off, 0.0, 0.0)) * ekf.direction()
            };
            let m = AttachMeasurement {
                stamp: t,
                position: u.attitude.inverse() * direction * LENGTH,
                position_covariance: Matrix3::identity() * PIXEL_SIGMA.powi(2),
                rate: None,
            };
            let outcome = ekf.update(&m).unwrap();
            assert!(
                matches!(outcome, Update::Rejected { .. }),
                "frame {frame}: {outcome:?}"
            );
            refused += 1;
        }
    }
    assert_eq!(refused, 100);
    assert_eq!(ekf.recoveries(), 0);
    assert_eq!(
        (ekf.state(), ekf.covariance()),
        (blind.state(), blind.covariance())
    );
}
