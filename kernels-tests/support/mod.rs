//! What the GPU tests share: whether they run, and the device they run on.
//! Each test file includes this module; not every file needs both.
#![allow(dead_code, reason = "each test crate uses what it needs")]

use bodygen::gpu::context::{AdapterRequest, GpuContext};

/// Whether `BODYGEN_SKIP_GPU_TESTS=1` asks to skip the GPU tests (then says so).
pub fn gpu_tests_skipped() -> bool {
    let skip = std::env::var("BODYGEN_SKIP_GPU_TESTS").is_ok_and(|v| v == "1");
    if skip {
        eprintln!("GPU test skipped: BODYGEN_SKIP_GPU_TESTS=1");
    }
    skip
}

/// The default adapter (lavapipe in CI), or None when the GPU tests are skipped;
/// no adapter is a failure that says how to skip.
pub fn device() -> Option<GpuContext> {
    if gpu_tests_skipped() {
        return None;
    }
    match GpuContext::new(&AdapterRequest::default()) {
        Ok(ctx) => Some(ctx),
        Err(e) => panic!("{e} (set BODYGEN_SKIP_GPU_TESTS=1 to skip the GPU tests)"),
    }
}
