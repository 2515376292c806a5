//! Evaluating a generated model allocates nothing: a counting global allocator around every
//! method of the trait, for the numeric and the symbolic reference spec.

use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};

#[path = "it/common/mod.rs"]
mod common;

use common::symbolic::GLimitSymbolic as Symbolic;
use glimit::IsolatorModel;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: the caller's contract is passed through.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract is passed through.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: the caller's contract is passed through.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/glimit.toml")]
struct GLimit;

fn evaluate_all<M, const NU: usize, const NY: usize, const NS: usize, const NG: usize>(
    m: &M,
) -> usize
where
    M: IsolatorModel<NU, NY, NS, NG>,
{
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for _ in 0..10 {
        black_box(m.check()).ok();
        black_box(m.mass_matrix());
        black_box(m.damping_matrix());
        black_box(m.stiffness_matrix());
        black_box(m.minv_k());
        black_box(m.minv_c());
        black_box(m.position_sensor());
        black_box(m.accel_sensor());
        black_box(m.accel_base());
        black_box(m.state_space());
        black_box(m.sensor_output());
        black_box(m.uncertainty());
        black_box(m.try_state_space()).ok();
    }
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

#[test]
fn evaluation_does_not_allocate() {
    let symbolic = black_box(Symbolic::REFERENCE);
    // The counter itself works: a Vec allocates.
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    black_box(vec![1u8; 16]);
    assert!(ALLOCATIONS.load(Ordering::SeqCst) > before);

    assert_eq!(evaluate_all(&GLimit), 0);
    assert_eq!(evaluate_all(&symbolic), 0);
}
