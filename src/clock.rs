//! The wall clock that elapsed times (`elapsed_s`, seconds) are read from.
//!
//! Natively this is `std::time::Instant`; on wasm32 (the browser build in web/) std's clock
//! panics, so it is `web_time::Instant`, which reads `performance.now()`.

#[cfg(not(target_arch = "wasm32"))]
pub use std::time::Instant;
#[cfg(target_arch = "wasm32")]
pub use web_time::Instant;
