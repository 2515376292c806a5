pub use glimit_runtime::*;
