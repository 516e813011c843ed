//! The hot path does not allocate: after the first frames have sized every buffer, pushing a
//! frame (flow, mask, components, features) makes no heap allocation on the calling thread.

use actors::perception::{Perception, PerceptionParams};
use sim::config::{SceneConfig, SceneKind};
use sim::world::Sim;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn note() {
    // `try_with`: the thread-locals may be gone while a thread shuts down.
    let _ = COUNTING.try_with(|c| {
        if c.get() {
            let _ = COUNT.try_with(|n| n.set(n.get() + 1));
        }
    });
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

#[test]
fn push_does_not_allocate_once_warm() {
    let mut sim = Sim::new(SceneConfig::new(SceneKind::Mirror, 1)).unwrap();
    let frames: Vec<_> = (0..40).map(|_| sim.next_wave_frame().clone()).collect();
    let mut p = Perception::new(PerceptionParams::default()).unwrap();
    let mut detected = 0;
    let mut cold = 0;
    for (k, img) in frames.iter().enumerate() {
        let warm = k >= 30;
        if k == 30 {
            cold = COUNT.with(|n| n.replace(0));
        }
        COUNTING.with(|c| c.set(warm || k < 2));
        let f = p
            .push(&img.data, img.width, img.height, img.encoding.name())
            .unwrap();
        let blobs = f.map_or(0, |f| f.blobs.len());
        COUNTING.with(|c| c.set(false));
        if warm {
            detected += usize::from(blobs > 0);
        }
    }
    let n = COUNT.with(Cell::get);
    assert_eq!(n, 0, "{n} allocations in 10 warm frames");
    // The counter works (the first two pushes size the buffers) and the warm frames did
    // exercise the segmentation: the check is not vacuous.
    assert!(
        cold > 5,
        "only {cold} allocations counted in the first two pushes"
    );
    assert!(detected > 0, "no blob in the warm frames");
}
