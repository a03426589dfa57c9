//! `bodygen stream`: a posterior per frame as frames arrive (see [`crate::stream`]).

use std::path::{Path, PathBuf};

use crate::error::Error;
use crate::scene::Scene;
use crate::stats::quantile;
use crate::stream::StreamOptions;
use crate::stream::live::{Source, run};

/// Where the frames come from, as the flags say.
pub fn source(
    replay: Option<PathBuf>,
    realtime: bool,
    follow: Option<PathBuf>,
    body: Option<i64>,
    idle: f64,
) -> Result<Source, Error> {
    if !(idle.is_finite() && idle > 0.0) {
        return Err(Error::Usage(format!("--idle {idle}: seconds > 0")));
    }
    Ok(match (replay, follow) {
        (Some(path), _) => Source::Replay { path, realtime },
        (None, Some(dir)) => Source::Follow {
            dir,
            body,
            idle: std::time::Duration::from_secs_f64(idle),
        },
        (None, None) => Source::Stdin,
    })
}

/// Runs the stream and reports its latencies on stderr (and as JSON in `stats`).
pub fn stream(
    scene: &str,
    actor: &str,
    models: &[String],
    source: Source,
    sync: bool,
    adapter: Option<String>,
    stats: Option<&Path>,
) -> Result<(), Error> {
    let scene = Scene::load(scene, actor)?;
    let heuristics = models
        .iter()
        .filter(|m| m.trim() != "bodygen")
        .map(|m| crate::heuristics::Heuristic::named(m.trim()))
        .collect::<Result<Vec<_>, _>>()?;
    let bodygen = models
        .iter()
        .any(|m| m.trim() == "bodygen")
        .then(crate::inference::BodyGenConfig::default);
    let q = bodygen.as_ref().map(|b| b.q.clone()).unwrap_or_default();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let summary = run(
        &scene,
        StreamOptions {
            heuristics,
            bodygen,
        },
        source,
        sync,
        adapter,
        &mut out,
    )?;
    let ms = |x: f64| x * 1000.0;
    let (f50, f99) = (
        quantile(&summary.frame_seconds, 0.5),
        quantile(&summary.frame_seconds, 0.99),
    );
    eprintln!(
        "stream: {} frames taken, {} lines skipped; {} frames kept at most",
        summary.frames, summary.skipped, summary.kept_frames
    );
    if summary.frames == 0 {
        return Err(Error::Usage(format!(
            "stream: no frame could be taken ({} lines skipped)",
            summary.skipped
        )));
    }
    eprintln!(
        "  per frame (taken → update written{}): median {:.2} ms, p99 {:.2} ms — sustains {:.1} frames/s",
        if sync {
            ", waiting for its windows"
        } else {
            ""
        },
        ms(f50),
        ms(f99),
        1.0 / f99
    );
    let (w50, w99) = (
        quantile(&summary.window_seconds, 0.5),
        quantile(&summary.window_seconds, 0.99),
    );
    if !summary.window_seconds.is_empty() {
        let shortest = q.iter().copied().min().unwrap_or(1) as f64;
        eprintln!(
            "  BodyGen windows (q {q:?}): {} planned, each back {:.0} ms (median), {:.0} ms (p99) after its last frame — sustains {:.1} frames/s (a window of {shortest} frames per median plan)",
            summary.window_seconds.len(),
            ms(w50),
            ms(w99),
            shortest / w50
        );
    }
    if let Some(path) = stats {
        let json = serde_json::json!({
            "frames": summary.frames,
            "skipped": summary.skipped,
            "kept_frames": summary.kept_frames,
            "frame_ms": {"median": ms(f50), "p99": ms(f99)},
            "window_ms": {"count": summary.window_seconds.len(), "median": ms(w50), "p99": ms(w99)},
            "sync": sync,
        });
        crate::io::write_file(path, format!("{json}\n").as_bytes())?;
    }
    Ok(())
}
