//! Evaluating a generated model allocates nothing: a counting global allocator around every
//! method of the trait, for the numeric and the symbolic reference spec.

use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};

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

#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/glimit-symbolic.toml")]
struct Symbolic {
    mass: f64,
    ixx: f64,
    iyy: f64,
    izz: f64,
    ixy: f64,
    ixz: f64,
    iyz: f64,
    cm_x: f64,
    cm_y: f64,
    cm_z: f64,
    k_scale_1: f64,
    k_scale_2: f64,
    c_scale_1: f64,
    c_scale_2: f64,
}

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
    let symbolic = black_box(Symbolic {
        mass: 25.0,
        ixx: 0.55,
        iyy: 0.60,
        izz: 0.95,
        ixy: 0.010,
        ixz: -0.020,
        iyz: 0.015,
        cm_x: 0.010,
        cm_y: -0.005,
        cm_z: 0.080,
        k_scale_1: 1.0,
        k_scale_2: 1.0,
        c_scale_1: 1.0,
        c_scale_2: 1.0,
    });
    // The counter itself works: a Vec allocates.
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    black_box(vec![1u8; 16]);
    assert!(ALLOCATIONS.load(Ordering::SeqCst) > before);

    assert_eq!(evaluate_all(&GLimit), 0);
    assert_eq!(evaluate_all(&symbolic), 0);
}
