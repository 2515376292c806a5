//! The analysis around the model: the g-LIMIT controllers and their closed loop
//! ([`control`]), zero-order-hold discretization ([`discrete`], `no_std`), time responses
//! ([`simulate`]) and the TM's section 5 cases run on them ([`cases`]), frequency responses
//! ([`freq`]), modes ([`modes`]), bounded-time eigenvalues ([`eigen`]) and robustness over
//! the declared uncertainty set (`robust`, with `std`).

pub mod discrete;

#[cfg(feature = "alloc")]
pub mod cases;
#[cfg(feature = "alloc")]
pub mod control;
#[cfg(feature = "alloc")]
pub mod eigen;
#[cfg(feature = "alloc")]
pub mod freq;
#[cfg(feature = "alloc")]
pub mod modes;
#[cfg(feature = "std")]
pub mod noise;
#[cfg(all(feature = "std", feature = "spec"))]
pub mod report;
#[cfg(feature = "std")]
pub mod robust;
#[cfg(feature = "std")]
pub mod sampled;
#[cfg(feature = "alloc")]
pub mod simulate;
#[cfg(feature = "alloc")]
pub mod stability;
#[cfg(feature = "alloc")]
pub mod synthesis;
