//! The memory bound is the memory taken: a counting allocator measures the bytes a
//! lattice and its propagator hold, and they match `params::memory_bytes` (issue 10,
//! item 10: the old cap counted the `q` coefficients only, a third of a tall lattice).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use arching::params::memory_bytes;
use arching::{DefaultRng, Lattice, Params, Propagator};
use rand::SeedableRng;

/// The system allocator, counting the bytes live.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is forwarded to `System` with the same arguments.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size(), Ordering::SeqCst);
        // SAFETY: the caller's contract, passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::SeqCst);
        // SAFETY: the caller's contract, passed on.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

/// The tests of this file measure one at a time.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Bytes held by a lattice of `(l, h)` and a propagator that has run on it.
fn held(l: usize, h: usize) -> usize {
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let params = Params::builder()
        .with_half_width(l)
        .with_height(h)
        .with_alpha(1.0)
        .build()
        .unwrap();
    let mut rng = DefaultRng::seed_from_u64(1);
    let before = LIVE.load(Ordering::SeqCst);
    let lattice = Lattice::uniform(&params, &mut rng).unwrap();
    let mut propagator = Propagator::new(&params);
    propagator.transmits(&lattice).unwrap();
    let after = LIVE.load(Ordering::SeqCst);
    drop((lattice, propagator));
    after - before
}

#[test]
fn lattice_and_propagator_take_what_memory_bytes_says() {
    for (l, h) in [
        (1, 1),
        (1, 100_000),
        (3, 40),
        (30, 60),
        (1000, 3),
        (50_000, 1),
    ] {
        let held = held(l, h);
        let bound = memory_bytes(l, h);
        // Exactly, but for the handful of small allocations of the rest of the test
        // harness that may happen at the same time.
        assert!(held <= bound + 4096, "L = {l}, H = {h}: {held} > {bound}");
        assert!(held + 4096 >= bound, "L = {l}, H = {h}: {held} << {bound}");
    }
}
