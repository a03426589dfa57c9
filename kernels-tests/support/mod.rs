//! What the tests share: whether the GPU tests run and the device they run
//! on, the `bodygen` binary, the repository's files, fresh temporary folders
//! and synthetic trials. Each test file includes this module; not every file
//! needs all of it.
#![allow(dead_code, reason = "each test crate uses what it needs")]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

use bodygen::gpu::context::{AdapterRequest, GpuContext};
use bodygen::scene::Scene;
use bodygen::synth::{Hand, SynthOptions, synthesize};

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

/// The repository's root (where `Cargo.toml` is).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `name` in `kernels-tests/data/fit`: the fitting's fixture and references.
pub fn fit_data(name: &str) -> PathBuf {
    root().join("kernels-tests/data/fit").join(name)
}

/// A results folder at `folder` holding `whole`'s trials of one condition,
/// its `run.json` that of a run of `settings` over `environment` alone: what
/// a run made a condition at a time leaves.
pub fn one_condition(
    whole: &Path,
    settings: &bodygen::experiment::run::RunSettings,
    environment: &str,
    folder: &Path,
) -> PathBuf {
    std::fs::create_dir_all(folder.join("trials")).expect("trials folder");
    let mut own = settings.clone();
    own.experiment
        .conditions
        .retain(|c| c.environment == environment);
    let json = serde_json::to_string_pretty(&own).expect("json");
    std::fs::write(folder.join("run.json"), json).expect("run.json");
    for t in own.experiment.trials() {
        let file = format!("trials/{}.json", t.name);
        std::fs::copy(whole.join(&file), folder.join(&file)).expect("trial");
    }
    folder.to_path_buf()
}

/// `p` as a command-line argument.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf8 path")
}

/// A fresh, empty folder `bodygen-<name>-<pid>-<n>` in the system's temporary
/// folder: `n` counts this process's calls, so no two calls (no two tests
/// running in parallel, nor two test binaries) share one, whatever names they
/// pass. A leftover of an earlier process with the same id is emptied. The
/// folder goes when the returned guard does, unless its thread is panicking:
/// a failed test leaves what it wrote, for a look.
pub fn temp_dir(name: &str) -> TempDir {
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("bodygen-{name}-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    TempDir(dir)
}

/// A folder of [`temp_dir`], removed on drop unless the thread is panicking.
pub struct TempDir(PathBuf);

impl std::ops::Deref for TempDir {
    type Target = Path;

    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept {} (the test failed)", self.0.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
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

/// The default trial to `target` without keypoint noise.
pub fn noise_free(scene: &Scene, target: usize) -> bodygen::synth::SynthTrial {
    let options = SynthOptions {
        noise: 0.0,
        ..SynthOptions::default()
    };
    synthesize(scene, target, &options)
        .unwrap_or_else(|e| panic!("{}/{}: {e}", scene.environment, scene.actor))
}

/// `env`'s `actor` reaching for `target`, the hand chosen as usual, with
/// keypoint noise `noise` (m per axis) and seed `seed`.
pub fn trial(
    env: &str,
    actor: &str,
    target: usize,
    noise: f64,
    seed: u64,
) -> (Scene, bodygen::synth::SynthTrial) {
    let scene = Scene::load(env, actor).expect("scene");
    let t = synthesize(
        &scene,
        target,
        &SynthOptions {
            hand: Hand::Auto,
            seed,
            noise,
        },
    )
    .expect("synth");
    (scene, t)
}
