//! Hostile input, format by format: each case is a file, a line or a setting
//! a careless or malicious user could give, and each must be refused with an
//! error that names where and what, never a panic, a hang or an answer
//! computed from nothing. The cases are grouped by the kind of defect they
//! guard against (the classes of issue 23): lax fields, answers from
//! nothing, settings that mean nothing, unbounded counts, non-finite or
//! overflowing numbers. None of them needs the GPU.

use std::path::Path;
use std::time::{Duration, Instant};

use proptest::prelude::*;

use bodygen::experiment::Experiment;
use bodygen::recording::Recording;
use bodygen::scene::Scene;
use bodygen::stream::parse_frame;
use bodygen::trajectory::read_state;

mod support;
use support::{bodygen, bodygen_ok, fit_data, noise_free, s, temp_dir};

/// A compact recording of a real (synthetic) reach, rows as fields.
fn compact_rows(dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let scene = Scene::load("standing", "male").expect("scene");
    let path = dir.join("reach.csv");
    noise_free(&scene, 5)
        .recording
        .write_compact(&path)
        .expect("write");
    let text = std::fs::read_to_string(&path).expect("read");
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("header")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

fn write_rows(path: &Path, header: &[String], rows: &[Vec<String>]) {
    let mut text = header.join(",") + "\n";
    for r in rows {
        text += &(r.join(",") + "\n");
    }
    std::fs::write(path, text).expect("write");
}

#[track_caller]
fn refused<T: std::fmt::Debug>(
    what: &str,
    result: Result<T, impl std::fmt::Display>,
    says: &[&str],
) {
    let message = match result {
        Ok(v) => panic!("{what}: accepted ({v:?})"),
        Err(e) => e.to_string(),
    };
    for s in says {
        assert!(
            message.contains(s),
            "{what}: error {message:?} does not say {s:?}"
        );
    }
}

/// Lax fields of the compact CSV: the frame column, confidences,
/// coordinates and times out of any sensible range are refused on the line
/// they are on; a recording with no usable wrist is refused as a whole.
#[test]
fn compact_recordings_refuse_what_no_body_gives() {
    let dir = temp_dir("hostile-compact");
    let (header, rows) = compact_rows(&dir);
    let col = |name: &str| header.iter().position(|h| h == name).expect(name);
    let [rw, nose, elbow, neck_z, neck_x] =
        ["r_wrist.c", "nose.c", "l_elbow.y", "neck.z", "neck.x"].map(col);
    type Edit = Box<dyn Fn(usize, &mut Vec<String>)>;
    let every_frame_dropped = format!("{} dropped", rows.len());
    let cases: Vec<(&str, Edit, Vec<&str>)> = vec![
        (
            "fractional frame",
            Box::new(|i, r| r[0] = format!("{}.5", i)),
            vec![":2:", "0.5", "whole number"],
        ),
        (
            "negative frame",
            Box::new(|i, r| r[0] = format!("-{i}")),
            vec![":3:", "-1"],
        ),
        (
            "duplicate frame",
            Box::new(|_, r| r[0] = "3".into()),
            vec![":3:", "frame 3 does not come after frame 3"],
        ),
        (
            "negative confidence",
            Box::new(move |_, r| r[rw] = "-3".into()),
            vec![":2:", "r_wrist", "confidence -3"],
        ),
        (
            "confidence above one",
            Box::new(move |_, r| r[nose] = "7".into()),
            vec!["nose", "confidence 7"],
        ),
        (
            "huge coordinate",
            Box::new(move |_, r| r[elbow] = "1e308".into()),
            vec![":2:", "l_elbow", "100 m"],
        ),
        (
            "coordinate out of the room",
            Box::new(move |_, r| r[neck_z] = "-250".into()),
            vec!["neck", "100 m"],
        ),
        (
            "infinite coordinate",
            Box::new(move |_, r| r[neck_x] = "inf".into()),
            vec![":2:", "not finite"],
        ),
        (
            "time standing still",
            Box::new(|_, r| r[1] = "0.5".into()),
            vec![":3:", "does not come after"],
        ),
        (
            "times of 1e155",
            Box::new(|i, r| r[1] = format!("{}", 1e155 * (1.0 + i as f64 * 1e-3))),
            vec!["lasts", "3600 s"],
        ),
        (
            "times too close for f64",
            Box::new(|i, r| r[1] = format!("{}", 1e17 + i as f64)),
            vec![":3:", "does not come after"],
        ),
        (
            "every cell empty",
            Box::new(|_, r| r.iter_mut().skip(2).for_each(|c| c.clear())),
            vec!["0 of", "show a wrist", &every_frame_dropped],
        ),
        (
            "every confidence below the threshold",
            Box::new(|_, r| {
                for (k, c) in r.iter_mut().enumerate().skip(2) {
                    if (k - 2) % 4 == 3 {
                        *c = "0.05".into();
                    }
                }
            }),
            vec!["0 of", "confidence ≥ 0.1"],
        ),
    ];
    for (n, (what, edit, says)) in cases.iter().enumerate() {
        let mut edited = rows.clone();
        for (i, r) in edited.iter_mut().enumerate() {
            edit(i, r);
        }
        let path = dir.join(format!("case{n}.csv"));
        write_rows(&path, &header, &edited);
        refused(what, Recording::load(&path, None), says);
    }
    // The recording as written still reads, with its times from zero.
    let path = dir.join("good.csv");
    write_rows(&path, &header, &rows);
    let rec = Recording::load(&path, None).expect("the untouched recording reads");
    assert_eq!(rec.frames[0].time, 0.0);
    assert_eq!(rec.usable_frames(), rec.frames.len());
}

/// Panoptic folders: no body in any frame, a body id that is in none, a
/// duplicated body id, a confidence or a coordinate out of range.
#[test]
fn panoptic_folders_refuse_what_no_body_gives() {
    let dir = temp_dir("hostile-panoptic");
    let scene = Scene::load("standing", "male").expect("scene");
    let good = dir.join("good");
    noise_free(&scene, 5)
        .recording
        .write_panoptic(&good)
        .expect("write");
    Recording::load(&good, None).expect("the folder as written reads");
    let edit = |name: &str, f: &dyn Fn(&mut serde_json::Value)| -> std::path::PathBuf {
        let out = dir.join(name);
        std::fs::create_dir_all(&out).expect("dir");
        for entry in std::fs::read_dir(&good).expect("read") {
            let path = entry.expect("entry").path();
            let mut doc: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&path).expect("read")).expect("json");
            f(&mut doc);
            std::fs::write(out.join(path.file_name().expect("name")), doc.to_string())
                .expect("write");
        }
        out
    };
    let empty = edit("empty", &|d| d["bodies"] = serde_json::json!([]));
    refused(
        "no bodies",
        Recording::load(&empty, None),
        &["0 of", "show a wrist"],
    );
    refused(
        "--body 9",
        Recording::load(&good, Some(9)),
        &["body 9 is in none", "{0}"],
    );
    let twice = edit("twice", &|d| {
        let b = d["bodies"][0].clone();
        d["bodies"].as_array_mut().expect("bodies").push(b);
    });
    refused(
        "a body twice",
        Recording::load(&twice, Some(0)),
        &["body3DScene_", "body id 0 is given twice"],
    );
    let confident = edit("confident", &|d| {
        d["bodies"][0]["joints19"][3] = serde_json::json!(40.0)
    });
    refused(
        "confidence 40",
        Recording::load(&confident, None),
        &["neck", "confidence 40"],
    );
    let far = edit("far", &|d| {
        d["bodies"][0]["joints19"][0] = serde_json::json!(1e300)
    });
    refused("1e300 cm", Recording::load(&far, None), &["neck", "100 m"]);
    // Panoptic's −1 for a joint it did not reconstruct is a missing joint, not an error.
    let unseen = edit("unseen", &|d| {
        d["bodies"][0]["joints19"][4 * 15 + 3] = serde_json::json!(-1.0)
    });
    let rec = Recording::load(&unseen, None).expect("−1 confidences read");
    assert!(rec.frames.iter().all(|f| f.joints[15].is_none()));
}

/// Stream lines: a joint given twice, a confidence or coordinate out of
/// range, on top of the malformed lines `stream.rs` checks.
#[test]
fn stream_lines_refuse_duplicate_joints_and_values_out_of_range() {
    let joints = r#""l_wrist": [0.1, 0.2, 0.9], "r_wrist": [0.3, 0.2, 0.9], "neck": [0.2, 0, 1.5], "l_shoulder": [0.4, 0, 1.4], "r_shoulder": [0, 0, 1.4]"#;
    parse_frame(&format!(r#"{{"time": 0.1, "joints": {{{joints}}}}}"#))
        .expect("a good line parses");
    for (line, says) in [
        (
            format!(r#"{{"time": 0.1, "joints": {{{joints}, "neck": [0, 0, 1.5]}}}}"#),
            "neck is given twice",
        ),
        (
            format!(r#"{{"time": 0.1, "joints": {{{joints}, "nose": [0, 0, 1.6, -3]}}}}"#),
            "confidence -3",
        ),
        (
            format!(r#"{{"time": 0.1, "joints": {{{joints}, "nose": [0, 0, 1.6, 1.5]}}}}"#),
            "confidence 1.5",
        ),
        (
            format!(r#"{{"time": 0.1, "joints": {{{joints}, "nose": [1e308, 0, 1.6]}}}}"#),
            "100 m",
        ),
    ] {
        refused(&line, parse_frame(&line), &[says]);
    }
}

/// Experiment files: settings outside the range where they mean something.
#[test]
fn experiments_refuse_settings_that_mean_nothing() {
    let base = |stops: &str, condition: &str, models: &str| {
        format!(
            "name = \"t\"\nstops = [{stops}]\n[[conditions]]\nenvironment = \"standing\"\n{condition}\n[models]\n{models}\n"
        )
    };
    let good = base("0.2, 0.5", "actors = [\"male\"]", "");
    Experiment::parse(&good, "good.toml").expect("a sound experiment parses");
    let actors = "actors = [\"male\"]";
    for (text, says) in [
        (base("0.5, 0.2", actors, ""), "stops must increase"),
        (base("0.2, 0.2", actors, ""), "stops must increase"),
        (
            base("0.2, 0.5", "actors = [\"male\", \"male\"]", ""),
            "actor male is listed twice",
        ),
        (
            base("0.2, 0.5", "actors = [\"male\"]\ntargets = []", ""),
            "targets = [] leaves no trials",
        ),
        (
            base("0.2, 0.5", "actors = [\"male\"]\ntargets = [3, 3]", ""),
            "target 3 is listed twice",
        ),
        (
            base("0.2, 0.5", "actors = [\"male\"]\nstop_shift = 5", ""),
            "stop_shift 5",
        ),
        (
            base("0.2, 0.5", actors, "distance_theta = -10"),
            "distance_theta = -10",
        ),
        (
            base("0.2, 0.5", actors, "distance_theta = 1e308"),
            "distance_theta",
        ),
        (
            base("0.2, 0.5", actors, "bodygen_beta3 = -20"),
            "bodygen_beta3 = -20",
        ),
        (
            base("0.2, 0.5", actors, "linh_shifts = 1000000000"),
            "linh_shifts = 1000000000",
        ),
        (
            base("0.2, 0.5", actors, "paramh_history = 2"),
            "paramh_history = 2",
        ),
        (
            base("0.2, 0.5", actors, "bodygen_q = [100000]"),
            "bodygen_q = 100000",
        ),
        (base("0.2, 0.5", actors, "bodygen_q = []"), "bodygen_q = []"),
        (
            base("0.2, 0.5", actors, "bodygen_q = [10, 10]"),
            "10 is listed twice",
        ),
        (
            base("0.2, 0.5", actors, "bodygen_runs = 0"),
            "bodygen_runs = 0",
        ),
        (
            base("0.2, 0.5", actors, "bodygen_noise = 0"),
            "bodygen_noise = 0",
        ),
        (
            base("0.2, 0.5", actors, "bodygen_relative_lambda = -1"),
            "bodygen_relative_lambda = -1",
        ),
        (
            base("0.2, 0.5", actors, "bodygen_speed_weight = -1"),
            "bodygen_speed_weight = -1",
        ),
        (
            base("0.2, 0.5", actors, "bodygen_idle_weight = nan"),
            "bodygen_idle_weight = NaN",
        ),
        (
            base("0.2, 0.5", actors, "bodygen_hand = \"both\""),
            "unknown variant `both`",
        ),
        (
            base("0.2, 0.5", actors, "bodygen_clock_scale = 0"),
            "bodygen_clock_scale = 0",
        ),
        (
            base("0.2, 0.5", actors, "bodygen_tempo = nan"),
            "bodygen_tempo = NaN",
        ),
        (
            base("0.2, 0.5", actors, "bodygen_tempo_lead = -0.1"),
            "bodygen_tempo_lead = -0.1",
        ),
        (
            base("0.2, 0.5", actors, "bodygen_weights = [5, 0.1, nan, 0]"),
            "NaN is not a weight",
        ),
        (
            base("0.2, 0.5", actors, "bodygen_body_points = [\"knee\"]"),
            "unknown variant `knee`",
        ),
        (
            base(
                "0.2, 0.5",
                actors,
                "bodygen_body_points = [\"nose\", \"nose\"]",
            ),
            "bodygen_body_points: \"nose\" is listed twice",
        ),
    ] {
        refused(
            &text,
            Experiment::parse(&text, "bad.toml"),
            &["bad.toml", says],
        );
    }
}

/// Start states: a joint far outside its range, an unlimited one kilometres
/// away, a speed no body has: refused on the row they are on.
#[test]
fn start_states_refuse_what_no_body_is_in() {
    let dir = temp_dir("hostile-state");
    let scene = Scene::load("standing", "male").expect("scene");
    let model = &scene.model;
    let names: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
    let row = |set: &[(&str, f64)]| -> String {
        names
            .iter()
            .map(|n| {
                set.iter()
                    .find(|(k, _)| k == n)
                    .map_or(0.0, |(_, v)| *v)
                    .to_string()
            })
            .collect::<Vec<_>>()
            .join(",")
    };
    let free = model
        .joints
        .iter()
        .find(|j| j.range.is_none())
        .map(|j| j.name.as_str());
    let write = |name: &str, second: &str| {
        let path = dir.join(name);
        std::fs::write(
            &path,
            format!("{}\n{}\n{second}\n", names.join(","), row(&[])),
        )
        .expect("write");
        path
    };
    read_state(&write("good.csv", &row(&[])), model).expect("the rest pose reads");
    refused(
        "elbow at 100 rad",
        read_state(&write("elbow.csv", &row(&[("elbow_r", 100.0)])), model),
        &[
            "good.csv".replace("good", "elbow").as_str(),
            ":3:",
            "elbow_r",
            "outside",
        ],
    );
    if let Some(free) = free {
        refused(
            "a free joint at 1e6",
            read_state(&write("free.csv", &row(&[(free, 1e6)])), model),
            &[":3:", free, "outside"],
        );
    }
    let mut header = names.join(",");
    header += ",elbow_r.v";
    let path = dir.join("fast.csv");
    std::fs::write(&path, format!("{header}\n{},1e9\n", row(&[]))).expect("write");
    refused(
        "1e9 rad/s",
        read_state(&path, model),
        &[":2:", "elbow_r", "faster"],
    );
}

/// Flags whose counts or durations would allocate or wait without bound.
#[test]
fn command_line_counts_and_waits_are_bounded() {
    let dir = temp_dir("hostile-flags");
    let results = s(&fit_data("results")).to_string();
    let experiment = s(&fit_data("experiment.toml")).to_string();
    let answers = s(&dir.join("answers.csv")).to_string();
    let fit = s(&dir.join("fit")).to_string();
    std::fs::create_dir_all(&fit).expect("dir");
    bodygen_ok(&[
        "observers",
        "--experiment",
        &experiment,
        "--results",
        &results,
        "--subjects",
        "2",
        "--out",
        &answers,
    ]);
    let responses = answers.clone();
    for (args, says) in [
        (
            vec!["stream", "--follow", s(&dir), "--idle", "1e308"],
            "--idle 1e308:",
        ),
        (
            vec!["stream", "--follow", s(&dir), "--idle", "nan"],
            "--idle NaN:",
        ),
        (
            vec![
                "observers",
                "--experiment",
                &experiment,
                "--results",
                &results,
                "--subjects",
                "1000000000",
                "--out",
                &answers,
            ],
            "1000000000 subjects: needs 1 to 100000",
        ),
        (
            vec![
                "fit",
                "--results",
                &results,
                "--responses",
                &responses,
                "--bootstrap",
                "1000000000",
                "--out",
                &fit,
            ],
            "bootstrap 1000000000: needs 1 to 100000",
        ),
        (
            vec!["plan", "--horizon", "4000000000", "--out", &answers],
            "horizon 4000000000 (1 to 1000",
        ),
        (
            vec!["plan", "--executed", "4000000000", "--out", &answers],
            "executed 4000000000",
        ),
        (
            vec!["plan", "--control-skip", "4000000000", "--out", &answers],
            "control skip 4000000000",
        ),
        (
            vec!["plan", "--noise", "nan", "--out", &answers],
            "noise NaN",
        ),
        (
            vec!["plan", "--weights", "nan,0,0,0", "--out", &answers],
            "weights [NaN",
        ),
        (
            vec!["plan", "--speed-weight=-1", "--out", &answers],
            "speed weight -1",
        ),
        (
            vec!["plan", "--tempo", "nan", "--out", &answers],
            "tempo scale NaN",
        ),
        (
            vec![
                "plan",
                "--tempo",
                "1.3",
                "--tempo-lead=-1",
                "--out",
                &answers,
            ],
            "lead -1 s",
        ),
        (
            vec![
                "train-value",
                "--samples",
                "1000000000000",
                "--out",
                &answers,
            ],
            "at most 100000",
        ),
        (
            vec!["train-value", "--rounds", "0", "--out", &answers],
            "0 rounds",
        ),
        (
            vec![
                "synth",
                "--experiment",
                "exp1",
                "--noise",
                "1e300",
                "--out",
                &fit,
            ],
            "keypoint noise 1e300 m",
        ),
        (
            vec!["bench", "--rollouts", "4000000000"],
            "--rollouts and --max-rollouts take 1 to",
        ),
        (
            vec![
                "run",
                "--experiment",
                "exp1",
                "--recordings",
                &fit,
                "--out",
                &fit,
                "--models",
                "distance",
            ],
            "is one of the command's inputs",
        ),
        (
            vec![
                "observers",
                "--experiment",
                &experiment,
                "--results",
                &results,
                "--out",
                &answers,
                "--truth",
                &answers,
            ],
            "need a file each",
        ),
    ] {
        let o = bodygen(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

/// Replaces bytes of `base` at positions and with values drawn by proptest
/// (digits, signs, separators and letters that numbers and CSV are made of).
fn mutate(base: &str, ops: &[(u8, usize)]) -> String {
    const ALPHABET: &[u8] = b"0123456789-+.eE,\n \"naifNI";
    let mut s = base.as_bytes().to_vec();
    for &(b, at) in ops {
        let i = at % s.len().max(1);
        s[i] = ALPHABET[b as usize % ALPHABET.len()];
    }
    String::from_utf8_lossy(&s).into_owned()
}

fn compact_text() -> &'static str {
    static TEXT: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    TEXT.get_or_init(|| {
        let dir = temp_dir("hostile-fuzz");
        let (header, rows) = compact_rows(&dir);
        let mut text = header.join(",") + "\n";
        for r in rows.iter().take(12) {
            text += &(r.join(",") + "\n");
        }
        text
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    /// A compact recording with bytes changed loads or is refused, quickly,
    /// and what loads is what bodygen reads: finite, in range, in order.
    #[test]
    fn mutated_compact_recordings_never_panic(ops in prop::collection::vec((any::<u8>(), any::<usize>()), 1..8)) {
        let text = mutate(compact_text(), &ops);
        let dir = temp_dir("hostile-fuzz");
        let path = dir.join(format!("{:x}.csv", ops.iter().fold(0u64, |h, &(b, at)| h.wrapping_mul(31).wrapping_add(u64::from(b) ^ at as u64))));
        std::fs::write(&path, &text).expect("write");
        let started = Instant::now();
        let result = std::panic::catch_unwind(|| Recording::load(&path, None));
        prop_assert!(started.elapsed() < Duration::from_secs(2), "took {:?}", started.elapsed());
        match result {
            Err(_) => prop_assert!(false, "the loader panicked on:\n{text}"),
            Ok(Err(e)) => prop_assert!(e.to_string().contains(".csv"), "an error that names no file: {e}"),
            Ok(Ok(rec)) => {
                prop_assert!(rec.frames.windows(2).all(|w| w[1].time > w[0].time && w[1].index > w[0].index));
                for k in rec.frames.iter().flat_map(|f| f.joints.iter().flatten()) {
                    prop_assert!(k.position.is_finite() && k.position.abs().max_element() <= 100.0);
                    prop_assert!((0.1..=1.0).contains(&k.confidence));
                }
            }
        }
    }

    /// A stream line with bytes changed parses or is refused, never panics.
    #[test]
    fn mutated_stream_lines_never_panic(ops in prop::collection::vec((any::<u8>(), any::<usize>()), 1..8)) {
        let line = r#"{"time": 0.1, "joints": {"l_wrist": [0.1, 0.2, 0.9, 0.8], "r_wrist": [0.3, 0.2, 0.9], "neck": [0.2, 0, 1.5], "l_shoulder": [0.4, 0, 1.4], "r_shoulder": [0, 0, 1.4]}}"#;
        let text = mutate(line, &ops);
        match std::panic::catch_unwind(|| parse_frame(&text)) {
            Err(_) => prop_assert!(false, "parse_frame panicked on {text}"),
            Ok(Ok(frame)) => prop_assert!(frame.time.is_finite()),
            Ok(Err(_)) => {}
        }
    }
}
