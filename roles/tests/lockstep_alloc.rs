//! The lock-step executor's queue allocates nothing in steady state: a flow whose nodes
//! allocate nothing themselves, stepped through many instants after a warm-up, leaves the
//! global allocator's count unchanged.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use glide_roles::lockstep::{Flow, LockStep};
use glide_roles::Edge;

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Three nodes in a chain (a sensor tick fans out to a filter and a controller, the
/// controller commands an actuator), like a role's flow, with plain-number payloads.
#[derive(Default)]
struct Chain {
    handled: u64,
}

impl Flow for Chain {
    type Delivery = (usize, u64);
    type Output = (usize, u64);
    fn node_count(&self) -> usize {
        3
    }
    fn node_of(&self, d: &(usize, u64)) -> usize {
        d.0
    }
    fn route(&mut self, (from, v): (usize, u64), deliver: &mut dyn FnMut(Edge, (usize, u64))) {
        match from {
            0 => {
                deliver(Edge::Latest, (1, v));
                deliver(Edge::Event, (2, v));
            }
            1 => deliver(Edge::Event, (2, v + 1)),
            _ => {}
        }
    }
    fn handle(&mut self, _now_us: u64, (node, v): (usize, u64), emit: &mut dyn FnMut((usize, u64))) {
        self.handled += 1;
        if node < 2 {
            emit((node, v));
        }
    }
}

fn step(ex: &mut LockStep<Chain>, k: u64) {
    ex.advance(k * 33_333);
    ex.inject(10, (0, k));
    ex.deliver(11, (1, k));
    ex.settle().unwrap();
}

#[test]
fn stepping_allocates_nothing_once_warm() {
    let mut ex = LockStep::new(Chain::default()).permute(3);
    for k in 0..10 {
        step(&mut ex, k);
    }
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for k in 10..10_010 {
        step(&mut ex, k);
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert_eq!(after - before, 0, "allocations in 10 000 steady-state instants");
    assert!(ex.flow().handled > 40_000, "the flow ran: {}", ex.flow().handled);
}
