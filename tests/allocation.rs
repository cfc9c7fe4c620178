//! The closed loop does not allocate per step: the number of heap allocations of a flight does
//! not grow with its length.

use quadnav::control::ControllerKind;
use quadnav::experiment::prepare;
use quadnav::scene;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_of_flight(scene_name: &str, settle: f64, kind: ControllerKind) -> (usize, usize) {
    let s = scene::load(scene_name, &[format!("sim.settle_time_s={settle}")]).unwrap();
    let p = prepare(s).unwrap();
    let before = ALLOCS.load(Ordering::Relaxed);
    let f = p.fly(kind);
    (ALLOCS.load(Ordering::Relaxed) - before, f.log.len())
}

#[test]
fn a_flight_allocates_the_same_whatever_its_length() {
    // GIVEN the same flight with 1 s and with 20 s of settling at the goal (4 000 more steps),
    // including contacts (se3 in office and moving) and the moving obstacle
    for (scene_name, kind) in [
        ("office", ControllerKind::Se3),
        ("office", ControllerKind::Vrf),
        ("moving", ControllerKind::Se3),
        ("moving", ControllerKind::Vrf),
    ] {
        // (one flight first: the per-thread EPA buffers of the penetration query warm up)
        allocations_of_flight(scene_name, 20.0, kind);
        let (short, n_short) = allocations_of_flight(scene_name, 1.0, kind);
        let (long, n_long) = allocations_of_flight(scene_name, 20.0, kind);
        assert!(n_long > n_short + 3000);
        // THEN the count is the same small number (buffers set up before the loop)
        assert_eq!(short, long, "{scene_name}/{kind}: {short} vs {long}");
        assert!(short < 50, "{scene_name}/{kind}: {short} allocations");
    }
}
