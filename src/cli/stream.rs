//! `bodygen stream`: a posterior per frame as frames arrive (see
//! [`crate::stream`]), and the latencies it kept up with.

use std::path::PathBuf;

use clap::Args;

use crate::error::Error;
use crate::inference::BodyGenConfig;
use crate::scene::Scene;
use crate::stats::quantile;
use crate::stream::StreamOptions;
use crate::stream::live::{Source, run};

/// `bodygen stream`'s flags.
#[derive(Args, Debug)]
pub struct StreamArgs {
    /// Environment (name or MJCF path).
    #[arg(long, default_value = "standing")]
    scene: String,
    /// Actor (name or MJCF path).
    #[arg(long, default_value = "male")]
    actor: String,
    /// Models, comma-separated: bodygen (plans on the GPU), distance, linh, paramh.
    #[arg(long, value_delimiter = ',', default_value = "distance,linh,paramh")]
    models: Vec<String>,
    /// Read the frames of this recording (Panoptic folder or compact CSV) instead of stdin.
    #[arg(long)]
    replay: Option<PathBuf>,
    /// With --replay: send each frame at its recorded time (as a camera would), not at once.
    #[arg(long, requires = "replay")]
    realtime: bool,
    /// Follow a Panoptic folder: take its body3DScene_*.json files as they appear.
    #[arg(long, conflicts_with = "replay")]
    follow: Option<PathBuf>,
    /// With --follow: the Panoptic body id (default: the only one).
    #[arg(long, requires = "follow")]
    body: Option<i64>,
    /// With --follow: end after this many seconds without a new file (at most a day).
    #[arg(long, default_value_t = 5.0)]
    idle: f64,
    /// Write a frame's line only once its BodyGen windows are planned (every line then equals `bodygen infer`).
    #[arg(long)]
    sync: bool,
    /// GPU adapter (substring of its name).
    #[arg(long)]
    adapter: Option<String>,
    /// Write the latency figures as JSON here.
    #[arg(long)]
    stats: Option<PathBuf>,
}

/// Longest `--idle` wait, s.
const MAX_IDLE: f64 = 86_400.0;

impl TryFrom<&StreamArgs> for Source {
    type Error = Error;

    /// Where the frames come from, as the flags say.
    fn try_from(args: &StreamArgs) -> Result<Source, Error> {
        let idle = args.idle;
        if !(idle > 0.0 && idle <= MAX_IDLE) {
            return Err(Error::Usage(format!(
                "--idle {}: needs seconds > 0 and ≤ {MAX_IDLE} (a day)",
                crate::error::readable(idle)
            )));
        }
        Ok(match (&args.replay, &args.follow) {
            (Some(path), _) => Source::Replay {
                path: path.clone(),
                realtime: args.realtime,
            },
            (None, Some(dir)) => Source::Follow {
                dir: dir.clone(),
                body: args.body,
                idle: std::time::Duration::from_secs_f64(idle),
            },
            (None, None) => Source::Stdin,
        })
    }
}

impl StreamArgs {
    /// Runs the stream to stdout and reports its latencies on stderr (and
    /// as JSON in `--stats`).
    pub fn run(self) -> Result<(), Error> {
        let source = Source::try_from(&self)?;
        if let (Some(stats), Some(replay)) = (&self.stats, &self.replay) {
            crate::io::refuse_inputs("--stats", stats, [replay.as_path()])?;
        }
        let scene = Scene::load(&self.scene, &self.actor)?;
        let (heuristics, with_bodygen) = crate::inference::split_models(&self.models)?;
        let bodygen = with_bodygen.then(BodyGenConfig::default);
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
            self.sync,
            self.adapter,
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
            return Err(Error::Invalid(format!(
                "stream: no frame could be taken ({} lines skipped)",
                summary.skipped
            )));
        }
        eprintln!(
            "  per frame (taken → update written{}): median {:.2} ms, p99 {:.2} ms — sustains {:.1} frames/s",
            if self.sync {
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
        if let Some(path) = &self.stats {
            let json = serde_json::json!({
                "frames": summary.frames,
                "skipped": summary.skipped,
                "kept_frames": summary.kept_frames,
                "frame_ms": {"median": ms(f50), "p99": ms(f99)},
                "window_ms": {"count": summary.window_seconds.len(), "median": ms(w50), "p99": ms(w99)},
                "sync": self.sync,
            });
            crate::io::write_file(path, format!("{json}\n").as_bytes())?;
        }
        Ok(())
    }
}
