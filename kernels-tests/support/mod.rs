//! What the tests share: whether the GPU tests run and the device they run
//! on, the `bodygen` binary, and fresh temporary folders. Each test file
//! includes this module; not every file needs all of it.
#![allow(dead_code, reason = "each test crate uses what it needs")]

use std::path::PathBuf;
use std::process::{Command, Output};

use bodygen::gpu::context::{AdapterRequest, GpuContext};

/// Runs the `bodygen` binary with `args`.
pub fn bodygen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bodygen"))
        .args(args)
        .output()
        .expect("run bodygen")
}

/// Runs `bodygen` with `args`, which must succeed; its stdout.
pub fn bodygen_ok(args: &[&str]) -> String {
    let out = bodygen(args);
    assert!(
        out.status.success(),
        "bodygen {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8 output")
}

/// An empty folder `bodygen-<name>-<pid>` in the system's temporary folder.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bodygen-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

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
