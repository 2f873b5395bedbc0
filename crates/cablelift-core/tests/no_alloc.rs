//! A physics step allocates nothing on the heap (a counting global allocator watches it).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use cablelift_core::sim::{AnalyticPlant, Plant};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator, only counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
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
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    plant.step(&commands, 2000).unwrap();
    let after = ALLOCATIONS.load(Ordering::SeqCst);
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
