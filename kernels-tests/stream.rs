//! Streaming gives the offline numbers: a synthetic reach fed frame by frame
//! yields, after every frame, the heuristics' posteriors `bodygen infer`
//! computes at that frame from the whole recording, bit for bit; and (on the
//! device, frames waiting for their windows) BodyGen's posteriors from the
//! offline evidence table, its windows warm-started or not. Bad lines are reported and skipped without losing
//! the stream.

use std::path::PathBuf;

use bodygen::gpu::context::GpuContext;
use bodygen::heuristics::{Heuristic, active_wrist, posterior};
use bodygen::ik::{IkOptions, fit};
use bodygen::inference::{BodyGenConfig, BodyPoint, Evidence, evidence, window_starts};
use bodygen::planner::{PlanConfig, Planner, Tempo, ValueChoice};
use bodygen::scene::Scene;
use bodygen::stream::live::{Source, run};
use bodygen::stream::{Stream, StreamOptions, frame_line, parse_frame};
use bodygen::synth::{SynthOptions, synthesize};
use glam::DVec3;

mod support;
use support::{bodygen_ok, device, temp_dir};

fn reach(target: usize) -> (Scene, bodygen::recording::Recording) {
    let scene = Scene::load("standing", "male").expect("scene");
    let trial = synthesize(
        &scene,
        target,
        &SynthOptions {
            seed: 3,
            ..Default::default()
        },
    )
    .expect("synth");
    (scene, trial.recording)
}

#[test]
fn every_frames_heuristic_posteriors_equal_the_offline_ones() {
    let (scene, rec) = reach(8);
    let heuristics: Vec<_> = ["distance", "linh", "paramh"]
        .iter()
        .map(|m| Heuristic::named(m).expect("model"))
        .collect();
    let offline = fit(&scene.model, &rec, &IkOptions::default()).expect("ik");
    let mut stream = Stream::new(
        &scene,
        StreamOptions {
            heuristics: heuristics.clone(),
            bodygen: None,
        },
    )
    .expect("stream");
    let targets = scene.targets.to_vec();
    let mut compared = 0;
    for (f, frame) in rec.frames.iter().enumerate() {
        let line = frame_line(frame.time, &frame.joints);
        let parsed = parse_frame(&line).expect("a recorded frame parses");
        assert!(stream.push(&parsed).expect("in order").is_empty());
        let wrist = active_wrist(&offline.wrists[..=f]);
        let path: Vec<DVec3> = offline.wrists.iter().map(|w| w[wrist]).collect();
        for (h, got) in heuristics.iter().zip(stream.posteriors()) {
            // Offline a stop before the first window says nothing (every
            // target alike); the stream says so with no posterior.
            let want = (f + 1 >= h.samples_per_fit()).then(|| {
                posterior(
                    &h.log_likelihoods(&path, &offline.times, f, &targets)
                        .expect("likelihoods"),
                )
            });
            assert_eq!(got.probabilities, want, "{} at frame {f}", h.name());
            compared += usize::from(want.is_some());
        }
    }
    assert!(
        compared > 2 * rec.frames.len(),
        "{compared} posteriors compared"
    );
    // The state is bounded: ParamH's 8 samples and 2 shifts.
    assert_eq!(stream.capacity(), 10);
}

#[test]
fn bodygen_posteriors_equal_the_offline_evidence_when_frames_wait_for_their_windows() {
    let Some(ctx) = device() else { return };
    let config = BodyGenConfig {
        q: vec![6],
        runs: 2,
        plan: PlanConfig {
            samples: 16,
            ..PlanConfig::default()
        },
        // The shipped value at the horizon's end, as the stream builds it.
        value: ValueChoice::Builtin,
        ..BodyGenConfig::default()
    };
    let cold = stream_equals_offline(&ctx, &config);
    // Warm-started, the stream plans each window from the one before, as
    // the offline chain does; the first window starts cold either way.
    let warm = stream_equals_offline(
        &ctx,
        &BodyGenConfig {
            warm_start: true,
            ..config.clone()
        },
    );
    let first = |rows: &[Evidence]| -> Vec<Evidence> {
        rows.iter().filter(|e| e.start == 1).cloned().collect()
    };
    assert_eq!(first(&warm), first(&cold));
    assert!(warm.len() > first(&warm).len(), "more than one window");
    assert_ne!(
        warm, cold,
        "the later windows start from the earlier ones' nominals"
    );
    // With body points beside the wrist the stream reads them off its IK
    // poses as the offline table does off the fit's, and they count.
    let body = stream_equals_offline(
        &ctx,
        &BodyGenConfig {
            body_points: vec![BodyPoint::Shoulder, BodyPoint::BodyCentre],
            ..config.clone()
        },
    );
    let keys = |rows: &[Evidence]| -> Vec<(usize, usize, usize)> {
        rows.iter().map(|e| (e.start, e.frames, e.goal)).collect()
    };
    assert_eq!(keys(&body), keys(&cold));
    assert!(
        body.iter()
            .zip(&cold)
            .all(|(b, c)| b.mean.is_finite() && b.mean != c.mean),
        "the body points change every row"
    );
    // Paced, the stream finds each wrist's reach onset frame by frame, as
    // the offline table does over the whole fit; the frames it needs are
    // long gone from the stream's recent ones by the later windows.
    let paced = stream_equals_offline(
        &ctx,
        &BodyGenConfig {
            plan: PlanConfig {
                tempo: Some(Tempo::default()),
                ..config.plan.clone()
            },
            ..config.clone()
        },
    );
    assert_eq!(keys(&paced), keys(&cold));
    assert_ne!(paced, cold, "the tempo changes the evidence");
    // Unsmoothed, the stream reads the frames as IK fitted them, as the
    // offline table does; smoothed (the defaults), it keeps the frames that
    // smooth each window's start state.
    let raw = stream_equals_offline(
        &ctx,
        &BodyGenConfig {
            smoothing: 0,
            ..config.clone()
        },
    );
    assert_eq!(keys(&raw), keys(&cold));
    assert_ne!(raw, cold, "smoothing changes the evidence");
    // BodyGen's defaults (paced, σ 0.1, no value) but for K and q.
    let defaults = BodyGenConfig::default();
    let at_defaults = stream_equals_offline(
        &ctx,
        &BodyGenConfig {
            q: vec![6],
            plan: PlanConfig {
                samples: 16,
                ..defaults.plan.clone()
            },
            ..defaults
        },
    );
    assert_eq!(keys(&at_defaults), keys(&cold));
}

/// Streams reach 5 with BodyGen's `config`, checks its posterior after every
/// frame against the offline evidence's, and returns that evidence.
fn stream_equals_offline(ctx: &GpuContext, config: &BodyGenConfig) -> Vec<Evidence> {
    let (scene, rec) = reach(5);
    let offline = fit(&scene.model, &rec, &IkOptions::default()).expect("ik");
    // The value the stream's planner adds, as `bodygen stream` builds it.
    let planner =
        Planner::with_value_choice(ctx, &scene, &config.plan, &config.value).expect("planner");
    let goals: Vec<(usize, DVec3)> = (1..=18).map(|id| (id, scene.reach_point_of(id))).collect();
    // The stream counts the windows it has completed, so the offline table
    // is asked for at the last frame a window ends on (none left open).
    let last = rec.frames.len() - 1;
    let last = window_starts(6, last).last().expect("a window") + 5;
    let rows =
        evidence(ctx, &planner, &offline, &goals, &[last], config).expect("offline evidence");
    let ids: Vec<usize> = (1..=18).collect();

    let dir = temp_dir("stream-bodygen");
    let path: PathBuf = dir.join("reach.csv");
    rec.write_compact(&path).expect("write");
    let mut out = Vec::new();
    let summary = run(
        &scene,
        StreamOptions {
            heuristics: Vec::new(),
            bodygen: Some(config.clone()),
        },
        Source::Replay {
            path,
            realtime: false,
        },
        true,
        None,
        &mut out,
    )
    .expect("stream");
    assert_eq!(summary.frames, rec.frames.len());
    let lines: Vec<serde_json::Value> = String::from_utf8(out)
        .expect("utf-8")
        .lines()
        .map(|l| serde_json::from_str(l).expect("json line"))
        .collect();
    assert_eq!(
        lines.len(),
        rec.frames.len(),
        "one line per frame (nothing pending at the end)"
    );
    for line in &lines {
        let f = line["frame"].as_u64().expect("frame") as usize;
        let want = bodygen::inference::posterior(&rows, 6, f, config.beta3, &ids);
        let got: Vec<f64> = line["models"]["bodygen-q6"]["posterior"]
            .as_array()
            .expect("posterior")
            .iter()
            .map(|x| x.as_f64().expect("number"))
            .collect();
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-12, "frame {f}: {g} vs {w}");
        }
        assert_eq!(line["bodygen"]["pending"], 0);
    }
    assert_eq!(summary.window_seconds.len(), rows.len() / 18);
    rows
}

#[test]
fn bad_lines_are_skipped_and_the_stream_goes_on() {
    let (scene, rec) = reach(3);
    let mut stream = Stream::new(
        &scene,
        StreamOptions {
            heuristics: vec![Heuristic::named("distance").expect("model")],
            bodygen: None,
        },
    )
    .expect("stream");
    let good = |i: usize| frame_line(rec.frames[i].time, &rec.frames[i].joints);
    let nan = good(1).replacen("[", "[1e999,", 1);
    for (line, why) in [
        (
            "{\"time\": 0.1, \"joints\": {\"r_wrist\": [0, 0, 1]}}".to_string(),
            "missing joints",
        ),
        ("{\"time\": 0.1}".to_string(), "malformed"),
        (
            "{\"time\": 0.1, \"joints\": {\"r_wrist\": [0, 0]}}".to_string(),
            "2 values",
        ),
        (
            "{\"time\": 0.1, \"joints\": {\"tail\": [0, 0, 1]}}".to_string(),
            "unknown joint",
        ),
        (nan, "malformed"),
    ] {
        let err = parse_frame(&line).expect_err("bad line");
        assert!(err.contains(why), "{line}: {err}");
    }
    stream
        .push(&parse_frame(&good(2)).expect("good"))
        .expect("first");
    let before = stream.posteriors();
    let err = stream
        .push(&parse_frame(&good(1)).expect("good"))
        .expect_err("out of order");
    assert!(err.contains("not after"), "{err}");
    assert_eq!(
        stream.posteriors(),
        before,
        "a refused frame changes nothing"
    );
    stream
        .push(&parse_frame(&good(3)).expect("good"))
        .expect("next");
    assert_eq!(stream.frames(), 2);
}

fn run_heuristics(scene: &Scene, source: Source) -> String {
    let mut out = Vec::new();
    run(
        scene,
        StreamOptions {
            heuristics: ["distance", "linh", "paramh"]
                .iter()
                .map(|m| Heuristic::named(m).expect("model"))
                .collect(),
            bodygen: None,
        },
        source,
        false,
        None,
        &mut out,
    )
    .expect("stream");
    String::from_utf8(out).expect("utf-8")
}

#[test]
fn following_a_panoptic_folder_as_its_files_appear_gives_the_replays_lines() {
    let (scene, rec) = reach(11);
    let dir = temp_dir("stream-follow");
    let full = dir.join("full");
    rec.write_panoptic(&full).expect("write");
    let replayed = run_heuristics(
        &scene,
        Source::Replay {
            path: full.clone(),
            realtime: false,
        },
    );
    let live = dir.join("live");
    std::fs::create_dir_all(&live).expect("dir");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&full)
        .expect("read")
        .map(|e| e.expect("entry").path())
        .collect();
    files.sort();
    let writer = {
        let live = live.clone();
        std::thread::spawn(move || {
            for f in files {
                std::fs::copy(&f, live.join(f.file_name().expect("name"))).expect("copy");
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
        })
    };
    let followed = run_heuristics(
        &scene,
        Source::Follow {
            dir: live,
            body: None,
            idle: std::time::Duration::from_millis(500),
        },
    );
    writer.join().expect("writer");
    assert_eq!(followed.lines().count(), rec.frames.len());
    assert_eq!(followed, replayed);
}

#[test]
fn the_command_reads_stdin_reports_bad_lines_and_keeps_going() {
    use std::io::Write as _;
    let (_, rec) = reach(2);
    let mut input = String::new();
    for (i, f) in rec.frames.iter().take(12).enumerate() {
        if i == 4 {
            input.push_str("{\"time\": 0.1, \"joints\": {\"r_wrist\": [NaN, 0, 0]}}\n");
        }
        if i == 7 {
            // A repeat of an earlier frame: out of order.
            input.push_str(&frame_line(rec.frames[2].time, &rec.frames[2].joints));
            input.push('\n');
        }
        input.push_str(&frame_line(f.time, &f.joints));
        input.push('\n');
    }
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_bodygen"))
        .args(["stream", "--models", "distance,linh"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("bodygen stream");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(input.as_bytes())
        .expect("write");
    let out = child.wait_with_output().expect("wait");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("line 5: malformed"), "{stderr}");
    assert!(
        stderr.contains("line 9: time") && stderr.contains("not after"),
        "{stderr}"
    );
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("json"))
        .collect();
    assert_eq!(lines.len(), 12, "one line per good frame");
    assert_eq!(lines[11]["frame"], 11);
    assert!(lines[0]["models"]["linh"].is_null(), "LinH needs 5 frames");
    let best = lines[11]["models"]["distance"]["best"]
        .as_u64()
        .expect("best");
    assert!((1..=18).contains(&best));
}

#[test]
fn a_replayed_recording_streams_what_bodygen_infer_writes_at_its_stops() {
    let (_, rec) = reach(14);
    let dir = temp_dir("stream-infer");
    let recording = dir.join("reach.csv");
    rec.write_compact(&recording).expect("write");
    let post = dir.join("post.csv");
    let r = recording.to_str().expect("utf-8");
    bodygen_ok(&[
        "infer",
        "--recording",
        r,
        "--out",
        post.to_str().expect("utf-8"),
    ]);
    let lines: Vec<serde_json::Value> = bodygen_ok(&["stream", "--replay", r])
        .lines()
        .map(|l| serde_json::from_str(l).expect("json"))
        .collect();
    let table = std::fs::read_to_string(&post).expect("post.csv");
    let mut compared = 0;
    // stop,frame,time,model,target,probability (6 decimals)
    for row in table.lines().skip(1) {
        let v: Vec<&str> = row.split(',').collect();
        let frame: usize = v[1].parse().expect("frame");
        let target: usize = v[4].parse().expect("target");
        let want: f64 = v[5].parse().expect("probability");
        let got = lines[frame]["models"][v[3]]["posterior"][target - 1]
            .as_f64()
            .expect("streamed probability");
        assert!(
            (got - want).abs() <= 5e-7,
            "{} at frame {frame}, target {target}: {got} vs {want}",
            v[3]
        );
        compared += 1;
    }
    assert_eq!(compared, 5 * 3 * 18, "5 stops × 3 heuristics × 18 targets");
}
