//! `bodygen stream`'s loop: frames read on one thread, windows planned on
//! another (the device's), updates written as each frame is taken.
//!
//! - **Reader**: lines from stdin (or the frames of a recording, `--replay`).
//! - **Planner**: owns the GPU context and planner; plans each completed
//!   window (see [`super`]) — the windows that queued while it was busy in
//!   one call — and sends their evidence rows back.
//! - **Main**: takes a frame, hands its completed windows to the planner,
//!   folds in whatever evidence has come back, and writes one JSON line.
//!   With `sync`, it waits for a frame's windows before writing its line
//!   (replays whose every line must equal `bodygen infer`); otherwise a
//!   window's evidence counts from the first frame after it comes back.
//!
//! A bad line (malformed, NaN, unknown or missing joints, a time not after
//! the previous one) is reported on stderr with its line number and
//! skipped. After the input ends, the pending windows are waited for and a
//! last line (`"final": true`) holds them.

use std::collections::VecDeque;
use std::io::{BufRead, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::{Stream, StreamOptions, WindowJob, frame_line, parse_frame};
use crate::error::Error;
use crate::gpu::context::{AdapterRequest, GpuContext};
use crate::inference::{BodyGen, Evidence, Observer, WarmStarts, Window, executed_for};
use crate::planner::Planner;
use crate::scene::Scene;

/// Where frames come from.
#[derive(Clone, Debug)]
pub enum Source {
    /// JSON lines on stdin.
    Stdin,
    /// The frames of a recording, as lines: as fast as they are taken, or
    /// (`realtime`) each at its own time after the first.
    Replay {
        /// Panoptic folder or compact CSV.
        path: std::path::PathBuf,
        /// Pace the frames at their times.
        realtime: bool,
    },
    /// A Panoptic folder as its `body3DScene_*.json` files appear; the
    /// stream ends when no new file has come for `idle`.
    Follow {
        /// The folder.
        dir: std::path::PathBuf,
        /// Panoptic body id (default: the only one).
        body: Option<i64>,
        /// How long to wait for a new file.
        idle: Duration,
    },
}

/// What the loop measured.
#[derive(Clone, Debug, Default)]
pub struct Summary {
    /// Frames taken.
    pub frames: usize,
    /// Lines skipped as bad.
    pub skipped: usize,
    /// Per frame taken: from the loop taking its line to its update written, s
    /// (the work a frame costs; a replay's frames queue before that).
    pub frame_seconds: Vec<f64>,
    /// Per window: from its last frame being taken to its evidence being back, s.
    pub window_seconds: Vec<f64>,
    /// Frames kept (the bound on the stream's history).
    pub kept_frames: usize,
}

enum Event {
    Line(usize, String),
    Bad(String),
    End,
    Ready,
    Evidence(Vec<Evidence>, Instant),
    Failed(String),
}

/// Runs a stream from `source` to `out` until the input ends.
pub fn run(
    scene: &Scene,
    options: StreamOptions,
    source: Source,
    sync: bool,
    adapter: Option<String>,
    out: &mut dyn Write,
) -> Result<Summary, Error> {
    let (tx, rx) = mpsc::channel::<Event>();
    let mut planner = match &options.bodygen {
        Some(config) => Some(spawn_planner(scene, config, adapter, tx.clone())?),
        None => None,
    };
    if planner.is_some() {
        match rx.recv() {
            Ok(Event::Ready) => {}
            Ok(Event::Failed(e)) => return Err(Error::Gpu(e)),
            _ => return Err(Error::Gpu("stream: the planner thread stopped".into())),
        }
    }
    spawn_reader(source, tx)?;
    let mut stream = Stream::new(scene, options)?;
    let mut summary = Summary {
        kept_frames: stream.capacity(),
        ..Summary::default()
    };
    let mut deferred: VecDeque<Event> = VecDeque::new();
    let mut pending: VecDeque<Instant> = VecDeque::new();
    let mut ended = false;
    let fold = |event: Event,
                stream: &mut Stream,
                pending: &mut VecDeque<Instant>,
                summary: &mut Summary|
     -> Result<(), Error> {
        match event {
            Event::Evidence(rows, done) => {
                let sent = pending.pop_front().unwrap_or(done);
                summary.window_seconds.push((done - sent).as_secs_f64());
                stream.add_evidence(&rows);
                Ok(())
            }
            Event::Failed(e) => Err(Error::Gpu(e)),
            _ => Ok(()),
        }
    };
    loop {
        let event = match deferred.pop_front() {
            Some(e) => e,
            None => match rx.recv() {
                Ok(e) => e,
                Err(_) => break,
            },
        };
        match event {
            Event::Line(number, text) => {
                let taken = Instant::now();
                let frame = match parse_frame(&text) {
                    Ok(f) => f,
                    Err(why) => {
                        eprintln!("stream: line {number}: {why}; skipped");
                        summary.skipped += 1;
                        continue;
                    }
                };
                let jobs = match stream.push(&frame) {
                    Ok(jobs) => jobs,
                    Err(why) => {
                        eprintln!("stream: line {number}: {why}; skipped");
                        summary.skipped += 1;
                        continue;
                    }
                };
                for job in jobs {
                    if let Some(p) = &planner {
                        pending.push_back(Instant::now());
                        p.send(job)?;
                    }
                }
                // Whatever evidence is back already counts; with `sync`, wait for all.
                while let Ok(e) = rx.try_recv() {
                    match e {
                        Event::Line(..) | Event::Bad(_) | Event::End => deferred.push_back(e),
                        other => fold(other, &mut stream, &mut pending, &mut summary)?,
                    }
                }
                while sync && !pending.is_empty() {
                    match rx.recv() {
                        Ok(e @ (Event::Line(..) | Event::Bad(_) | Event::End)) => {
                            deferred.push_back(e)
                        }
                        Ok(other) => fold(other, &mut stream, &mut pending, &mut summary)?,
                        Err(_) => break,
                    }
                }
                write_update(out, &stream, pending.len(), false)?;
                summary.frame_seconds.push(taken.elapsed().as_secs_f64());
            }
            Event::Bad(why) => {
                eprintln!("stream: {why}; skipped");
                summary.skipped += 1;
            }
            Event::End => {
                ended = true;
                break;
            }
            other => fold(other, &mut stream, &mut pending, &mut summary)?,
        }
    }
    // No more windows: the planner finishes those it has, then stops.
    if let Some(p) = &mut planner {
        p.close();
    }
    if ended && stream.frames() > 0 && !pending.is_empty() {
        while !pending.is_empty() {
            match rx.recv_timeout(Duration::from_secs(600)) {
                Ok(e) => fold(e, &mut stream, &mut pending, &mut summary)?,
                Err(_) => break,
            }
        }
        write_update(out, &stream, pending.len(), true)?;
    }
    summary.frames = stream.frames();
    // Joined here, so the device is gone before the caller goes on.
    drop(planner);
    Ok(summary)
}

fn write_update(
    out: &mut dyn Write,
    stream: &Stream,
    pending: usize,
    last: bool,
) -> Result<(), Error> {
    let mut models = serde_json::Map::new();
    for p in stream.posteriors() {
        let value = match p.probabilities {
            Some(probs) => {
                let best = probs
                    .iter()
                    .enumerate()
                    .max_by(|a, b| a.1.total_cmp(b.1))
                    .map_or(0, |(i, _)| i + 1);
                serde_json::json!({"best": best, "posterior": probs})
            }
            None => serde_json::Value::Null,
        };
        models.insert(p.model, value);
    }
    let windows: serde_json::Map<String, serde_json::Value> = stream
        .windows()
        .into_iter()
        .map(|(q, n)| (q.to_string(), n.into()))
        .collect();
    let mut line = serde_json::json!({
        "frame": stream.frames() - 1,
        "time": stream.time().unwrap_or(0.0),
        "models": models,
    });
    if !windows.is_empty() {
        line["bodygen"] = serde_json::json!({"windows": windows, "pending": pending});
    }
    if last {
        line["final"] = true.into();
    }
    writeln!(out, "{line}")
        .and_then(|()| out.flush())
        .map_err(|e| Error::io("<stdout>", e))
}

fn spawn_reader(source: Source, tx: mpsc::Sender<Event>) -> Result<(), Error> {
    // Per line: when to send it after the start (None: at once).
    let lines: Box<dyn Iterator<Item = (std::io::Result<String>, Option<f64>)> + Send> =
        match source {
            Source::Stdin => Box::new(
                std::io::BufReader::new(std::io::stdin())
                    .lines()
                    .map(|l| (l, None)),
            ),
            Source::Follow { dir, body, idle } => {
                if !dir.is_dir() {
                    return Err(Error::Invalid(format!(
                        "--follow {}: not a folder",
                        dir.display()
                    )));
                }
                std::thread::spawn(move || follow(&dir, body, idle, &tx));
                return Ok(());
            }
            Source::Replay { path, realtime } => {
                let rec = crate::recording::Recording::load(&path, None)?;
                let t0 = rec.frames.first().map_or(0.0, |f| f.time);
                let lines: Vec<_> = rec
                    .frames
                    .iter()
                    .map(|f| {
                        (
                            Ok(frame_line(f.time, &f.joints)),
                            realtime.then_some(f.time - t0),
                        )
                    })
                    .collect();
                Box::new(lines.into_iter())
            }
        };
    let start = Instant::now();
    std::thread::spawn(move || {
        for (i, (line, at)) in lines.enumerate() {
            if let Some(at) = at {
                let wait = at - start.elapsed().as_secs_f64();
                if wait > 0.0 {
                    std::thread::sleep(Duration::from_secs_f64(wait));
                }
            }
            let Ok(line) = line else { break };
            if line.trim().is_empty() {
                continue;
            }
            if tx.send(Event::Line(i + 1, line)).is_err() {
                return;
            }
        }
        let _ = tx.send(Event::End);
    });
    Ok(())
}

/// Sends the frames of Panoptic folder `dir` as their files appear, in
/// frame order. The newest file is taken once a later one exists or its size
/// has stayed the same over one poll (a writer may still be writing it).
fn follow(dir: &std::path::Path, body: Option<i64>, idle: Duration, tx: &mpsc::Sender<Event>) {
    use crate::recording::{MIN_CONFIDENCE, panoptic_frame, panoptic_frame_number};
    let poll = Duration::from_millis(20);
    let mut taken: Option<u64> = None;
    let mut chosen = body;
    let mut t0: Option<f64> = None;
    let mut newest_size: Option<(u64, u64)> = None;
    let mut last_new = Instant::now();
    let mut number = 0;
    loop {
        let mut files: Vec<(u64, std::path::PathBuf, u64)> = std::fs::read_dir(dir)
            .into_iter()
            .flatten()
            .flatten()
            .filter_map(|e| {
                let path = e.path();
                let index = panoptic_frame_number(&path)?.ok()?;
                let size = e.metadata().ok()?.len();
                (taken.is_none_or(|t| index > t)).then_some((index, path, size))
            })
            .collect();
        files.sort();
        let mut progressed = false;
        for (k, (index, path, size)) in files.iter().enumerate() {
            let last = k + 1 == files.len();
            if last && newest_size != Some((*index, *size)) {
                // New or still growing: take it at the next poll if it stays so.
                newest_size = Some((*index, *size));
                progressed = true;
                break;
            }
            number += 1;
            taken = Some(*index);
            progressed = true;
            let event = match panoptic_frame(path, *index, &mut chosen, MIN_CONFIDENCE) {
                Ok(frame) => {
                    let start = *t0.get_or_insert(frame.time);
                    Event::Line(number, frame_line(frame.time - start, &frame.joints))
                }
                Err(e) => Event::Bad(format!("{e}")),
            };
            if tx.send(event).is_err() {
                return;
            }
        }
        if progressed {
            last_new = Instant::now();
        }
        if last_new.elapsed() >= idle {
            let _ = tx.send(Event::End);
            return;
        }
        std::thread::sleep(poll);
    }
}

/// The planner thread's end of the jobs channel. Dropping it stops the
/// thread after the plan in flight and waits for it, so the GPU device is
/// torn down before [`run`] returns, also on an error: a device left to a
/// detached thread at process exit crashed lavapipe's teardown (SIGSEGV
/// after every test had passed, about one run in ten).
struct PlannerThread {
    jobs: Option<mpsc::Sender<WindowJob>>,
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
}

impl PlannerThread {
    fn send(&self, job: WindowJob) -> Result<(), Error> {
        self.jobs
            .as_ref()
            .and_then(|jobs| jobs.send(job).ok())
            .ok_or_else(|| Error::Gpu("stream: the planner thread stopped".into()))
    }

    /// No more jobs: the thread plans those queued, sends them, and ends.
    fn close(&mut self) {
        self.jobs = None;
    }
}

impl Drop for PlannerThread {
    fn drop(&mut self) {
        self.jobs = None;
        self.stop.store(true, Ordering::Relaxed);
        if let Some(handle) = self.handle.take() {
            let _ = handle.join();
        }
    }
}

/// Starts the planner thread; it says `Ready` (or `Failed`) first.
fn spawn_planner(
    scene: &Scene,
    config: &crate::inference::BodyGenConfig,
    adapter: Option<String>,
    tx: mpsc::Sender<Event>,
) -> Result<PlannerThread, Error> {
    let (jobs_tx, jobs_rx) = mpsc::channel::<WindowJob>();
    let stop = Arc::new(AtomicBool::new(false));
    let stopped = Arc::clone(&stop);
    let scene = scene.clone();
    let config = config.clone();
    let handle = std::thread::spawn(move || {
        let setup = || -> Result<(GpuContext, Planner), Error> {
            let ctx = GpuContext::new(&AdapterRequest {
                name: adapter,
                backends: None,
            })?;
            crate::gpu::context::announce(&ctx.info);
            let planner = Planner::with_value_choice(&ctx, &scene, &config.plan, &config.value)?;
            Ok((ctx, planner))
        };
        let (ctx, planner) = match setup() {
            Ok(p) => {
                let _ = tx.send(Event::Ready);
                p
            }
            Err(e) => {
                let _ = tx.send(Event::Failed(format!("{e}")));
                return;
            }
        };
        let bodygen = BodyGen {
            config,
            ctx: &ctx,
            planner: &planner,
        };
        let observer = match Observer::of_scene(&scene, Vec::new(), Some(bodygen)) {
            Ok(o) => o,
            Err(e) => {
                let _ = tx.send(Event::Failed(format!("{e}")));
                return;
            }
        };
        let dt = match observer.control_dt() {
            Ok(dt) => dt,
            Err(e) => {
                let _ = tx.send(Event::Failed(format!("{e}")));
                return;
            }
        };
        let mut warm = WarmStarts::default();
        while let Ok(first) = jobs_rx.recv() {
            // Windows that queued while the last plan ran go in one call:
            // consecutive windows of one length draw consecutive noise
            // streams, so one call from the first's offset gives each its
            // own numbers, at a fraction of the calls' cost.
            let mut queued = vec![first];
            while let Ok(more) = jobs_rx.try_recv() {
                queued.push(more);
            }
            let mut i = 0;
            while i < queued.len() {
                if stopped.load(Ordering::Relaxed) {
                    return;
                }
                let head = &queued[i];
                let (planned, end) = if observer.warm_starts() {
                    // Each window starts from what the one before it left.
                    let rows = observer.plan_window(&head.window, head.index, &mut warm);
                    (rows.map(|r| vec![r]), i + 1)
                } else {
                    let executed = executed_for(head.window.span(), dt);
                    let mut end = i + 1;
                    while end < queued.len()
                        && queued[end].window.q == head.window.q
                        && queued[end].index == queued[end - 1].index + 1
                        && executed_for(queued[end].window.span(), dt) == executed
                    {
                        end += 1;
                    }
                    let windows: Vec<&Window> =
                        queued[i..end].iter().map(|job| &job.window).collect();
                    (observer.plan_windows(&windows, head.index), end)
                };
                match planned {
                    Ok(rows) => {
                        let done = Instant::now();
                        for r in rows {
                            if tx.send(Event::Evidence(r, done)).is_err() {
                                return;
                            }
                        }
                    }
                    Err(e) => {
                        let _ = tx.send(Event::Failed(format!(
                            "window at frame {}: {e}",
                            head.window.start
                        )));
                        return;
                    }
                }
                i = end;
            }
        }
    });
    Ok(PlannerThread {
        jobs: Some(jobs_tx),
        stop,
        handle: Some(handle),
    })
}
