//! A physics step allocates nothing on the heap (a counting global allocator watches it).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use cablelift_core::sim::{AnalyticPlant, Plant};

struct Counting;

thread_local! {
    // Per thread, so that tests running side by side do not count each other's allocations.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

// SAFETY: forwards to the system allocator, only counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn physics_steps_do_not_allocate() {
    // Wind gusts on, ground on, take-off with cables going taut: every branch of the step.
    let s = common::circle(&[("wind.gust_std", "0.5")]);
    let mut plant = AnalyticPlant::new(&s).unwrap();
    let w = 0.93 * s.team.robots[0].rotor.speed_max;
    let commands = [[w; 4]; 3];
    plant.step(&commands, 10).unwrap();
    let before = allocations();
    plant.step(&commands, 2000).unwrap();
    let after = allocations();
    assert!(
        plant.cable_taut().iter().all(|t| *t),
        "the cables are taut by now"
    );
    assert_eq!(
        after - before,
        0,
        "{} allocations in 2000 steps",
        after - before
    );
}

#[test]
fn controller_calls_do_not_allocate() {
    use cablelift_core::control::mixer::Mixer;
    use cablelift_core::control::robot::{
        attitude_for_thrust, attitude_moment, cable_thrust, CableState, CableTarget,
    };
    use cablelift_core::control::{Allocation, PayloadController, PayloadPose, PayloadTarget};
    use nalgebra::{Rotation3, Vector3};
    let s = common::circle(&[]);
    let rho: Vec<Vector3<f64>> = s.team.robots.iter().map(|r| r.attach_point).collect();
    let allocation = Allocation::new(&rho).unwrap();
    let mut controller =
        PayloadController::new(&s.gains.payload, 0.25, s.team.payload.inertia, 9.81);
    let mixer = Mixer::new(&s.team.robots[0]);
    let mut mu = vec![Vector3::zeros(); 3];
    let pose = PayloadPose {
        position: Vector3::new(0.0, 0.0, 0.29),
        velocity: Vector3::zeros(),
        attitude: Rotation3::identity(),
        angular_velocity: Vector3::zeros(),
    };
    let target = PayloadTarget {
        position: Vector3::new(0.0, 0.0, 0.3),
        velocity: Vector3::zeros(),
        acceleration: Vector3::zeros(),
        attitude: Rotation3::identity(),
        angular_velocity: Vector3::zeros(),
        angular_acceleration: Vector3::zeros(),
    };
    let spec = &s.team.robots[0];
    let before = allocations();
    for _ in 0..1000 {
        let cmd = controller.update(&pose, &target, 0.004);
        allocation.distribute(&rho, &pose.attitude, &cmd.force, &cmd.moment, &mut mu);
        let t = CableTarget::new(mu[0], Vector3::zeros(), Vector3::zeros()).unwrap();
        let cable = CableState {
            direction: t.direction,
            angular_velocity: Vector3::zeros(),
        };
        let u = cable_thrust(
            &s.gains.cable,
            spec.mass,
            spec.cable_length,
            &cable,
            &t,
            &cmd.acceleration,
        );
        let r = attitude_for_thrust(&u, 0.0);
        let m = attitude_moment(
            &s.gains.robot,
            &spec.inertia,
            &Rotation3::identity(),
            &Vector3::zeros(),
            &r,
            &Vector3::zeros(),
            &Vector3::zeros(),
        );
        std::hint::black_box(mixer.speeds(u.norm(), &m));
    }
    assert_eq!(allocations() - before, 0);
}

#[test]
fn an_agent_step_in_flight_does_not_allocate() {
    // Robot 1 of the default circle 3 s into its trajectory, on its own estimates: a second of
    // IMU readings, messages, late detections and control steps, counted.
    let s = cablelift_core::model::load_scenario("circle").unwrap();
    let mut replay = cablelift_core::world::AgentReplay::in_flight(&s, 12.0).unwrap();
    replay.step().unwrap();
    let before = allocations();
    for _ in 0..250 {
        replay.step().unwrap();
    }
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "{} allocations in 250 agent steps",
        after - before
    );
    // The steps did the work: the late detections were fused, not refused.
    let counts = replay.agent().detection_counts();
    assert!(counts.applied >= 20, "{counts:?}");
}
