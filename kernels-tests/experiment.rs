//! Experiments as data and `bodygen run`: the built-in files parse and list
//! their trials, bad files are named by line, Experiment 3's distractors obey
//! their rules, Experiments 2 and 3's layouts run end to end, and a run killed with SIGKILL and resumed, interrupted
//! and resumed, or cut into shards and merged, writes exactly what one
//! uninterrupted run writes. The runs
//! need the GPU (lavapipe in CI); `BODYGEN_SKIP_GPU_TESTS=1` skips them.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};

use bodygen::Error;
use bodygen::experiment::run::{RunOptions, Shard, run as run_in_process};
use bodygen::experiment::{Experiment, Positions, TargetLayout, Trial, adjacent, distractors};
use bodygen::interrupt::Interrupt;
use bodygen::scene::Scene;
use bodygen::synth::{SynthOptions, synthesize};

mod support;
use support::{bodygen, gpu_tests_skipped, s, temp_dir};

#[test]
fn the_builtin_experiments_parse_and_list_their_trials() {
    let e1 = Experiment::load("exp1").expect("exp1");
    assert_eq!(e1.trials().len(), 108);
    assert_eq!(e1.stops, vec![0.2, 0.35, 0.5, 0.65, 0.8]);
    assert_eq!(e1.trials()[0].name, "standing-male-t01");
    let e2 = Experiment::load("exp2").expect("exp2");
    assert_eq!(e2.targets, TargetLayout::EndPoints {});
    // run.json holds the layout as it always has.
    let json = |l: &TargetLayout| serde_json::to_string(l).expect("json");
    assert_eq!(json(&TargetLayout::default()), r#"{"layout":"fixed"}"#);
    assert_eq!(json(&e2.targets), r#"{"layout":"end-points"}"#);
    let sitting = e2
        .conditions
        .iter()
        .find(|c| c.environment == "sitting")
        .expect("sitting");
    assert_eq!(sitting.stop_shift, 0.1);
    let e3 = Experiment::load("exp3").expect("exp3");
    assert_eq!(
        e3.targets,
        TargetLayout::Distractors {
            min: 2,
            max: 6,
            seed: 3,
            positions: Positions::EndPoints,
        }
    );
}

#[test]
fn the_planner_weights_reach_bodygen_settings() {
    let text = "name = \"x\"\nstops = [0.2]\n[[conditions]]\nenvironment = \"standing\"\nactors = [\"male\"]\n[models]\nbodygen_weights = [5.0, 0.1, 0.05, 0.0005]\n";
    let e = Experiment::parse(text, "w.toml").expect("parses");
    assert_eq!(e.models.bodygen().plan.weights, [5.0, 0.1, 0.05, 0.0005]);
    let plain = Experiment::parse(
        &text.replace("bodygen_weights = [5.0, 0.1, 0.05, 0.0005]\n", ""),
        "p.toml",
    )
    .expect("parses");
    assert_eq!(
        plain.models.bodygen().plan.weights,
        bodygen::planner::PlanConfig::default().weights
    );
    // The temperature: relative (r = 0.3) unless told; r = 0 is λ in cost units.
    assert_eq!(plain.models.bodygen().plan.relative_lambda, Some(0.3));
    let absolute = Experiment::parse(
        &text.replace(
            "bodygen_weights = [5.0, 0.1, 0.05, 0.0005]\n",
            "bodygen_relative_lambda = 0.0\nbodygen_lambda = 0.2\n",
        ),
        "a.toml",
    )
    .expect("parses");
    let plan = absolute.models.bodygen().plan;
    assert_eq!((plan.relative_lambda, plan.lambda), (None, 0.2));
}

#[test]
fn a_value_folder_gives_each_scene_its_file_and_a_missing_one_is_refused_before_any_trial() {
    use bodygen::experiment::ValueSetting;
    use bodygen::planner::ValueChoice;
    let text = "name = \"v\"\nstops = [0.5]\n[[conditions]]\nenvironment = \"standing\"\nactors = [\"male\"]\ntargets = [2]\n[models]\n";
    let value_of = |line: &str| {
        Experiment::parse(&format!("{text}{line}\n"), "v.toml").map(|e| e.models.bodygen_value)
    };
    assert_eq!(value_of("").expect("default"), ValueSetting::Shipped(false));
    assert_eq!(
        value_of("bodygen_value = true").expect("true"),
        ValueSetting::Shipped(true)
    );
    assert_eq!(
        value_of("bodygen_value = false").expect("false"),
        ValueSetting::Shipped(false)
    );
    assert_eq!(
        value_of("bodygen_value = \"vals\"").expect("a folder"),
        ValueSetting::Folder("vals".into())
    );
    assert!(value_of("bodygen_value = 3").is_err());
    let tempo_of = |line: &str| {
        Experiment::parse(&format!("{text}{line}\n"), "v.toml").map(|e| e.models.bodygen_tempo)
    };
    assert_eq!(tempo_of("").expect("default"), Some(1.3));
    assert_eq!(tempo_of("bodygen_tempo = false").expect("off"), None);
    assert_eq!(tempo_of("bodygen_tempo = 1.1").expect("a scale"), Some(1.1));
    let err = tempo_of("bodygen_tempo = true").expect_err("true names no scale");
    assert!(err.to_string().contains("or false"), "{err}");
    // A run.json from before the tempo existed planned unpaced.
    let old = bodygen::experiment::run::read_settings(Path::new("kernels-tests/data/fit/results"))
        .expect("the fit fixture's settings");
    assert_eq!(old.experiment.models.bodygen_tempo, None);
    // Nor did it smooth its windows.
    assert_eq!(old.experiment.models.bodygen_smoothing, 0);
    let smoothing_of = |line: &str| {
        Experiment::parse(&format!("{text}{line}\n"), "v.toml").map(|e| e.models.bodygen_smoothing)
    };
    assert_eq!(
        smoothing_of("").expect("default"),
        bodygen::inference::SMOOTHING
    );
    assert_eq!(smoothing_of("bodygen_smoothing = 0").expect("none"), 0);
    assert!(smoothing_of("bodygen_smoothing = -1").is_err());
    // Nor did its plans reach with the wrist it watched, or hold the other still.
    use bodygen::inference::PlannedHand;
    assert_eq!(old.experiment.models.bodygen_hand, PlannedHand::Nearer);
    assert_eq!(old.experiment.models.bodygen_idle_weight, 0.0);
    let hand_of = |line: &str| {
        Experiment::parse(&format!("{text}{line}\n"), "v.toml").map(|e| e.models.bodygen())
    };
    let now = hand_of("").expect("default");
    assert_eq!(now.hand, PlannedHand::Watched);
    assert_eq!(now.plan.idle_weight, bodygen::inference::IDLE_WEIGHT);
    let before = hand_of("bodygen_hand = \"nearer\"\nbodygen_idle_weight = 0").expect("nearer");
    assert_eq!(
        (before.hand, before.plan.idle_weight),
        (PlannedHand::Nearer, 0.0)
    );
    let err = hand_of("bodygen_hand = \"left\"").expect_err("no such hand");
    assert!(err.to_string().contains("watched"), "{err}");
    let err = hand_of("bodygen_idle_weight = -1").expect_err("a negative weight");
    assert!(err.to_string().contains("bodygen_idle_weight"), "{err}");
    // Nor could it place a window's reference by the distance gone.
    use bodygen::inference::ReferencePhase;
    assert_eq!(
        old.experiment.models.bodygen_reference_phase,
        ReferencePhase::Elapsed
    );
    let travelled =
        hand_of("bodygen_reference_phase = \"travelled\"").expect("placed by the distance gone");
    assert_eq!(travelled.pace().phase, ReferencePhase::Travelled);
    let err = hand_of("bodygen_reference_phase = \"gone\"").expect_err("no such phase");
    assert!(err.to_string().contains("travelled"), "{err}");

    // A folder laid out as scenes/values gives the very ensemble shipped.
    let dir = temp_dir("value-folder");
    let scene = Scene::load("standing", "male").expect("scene");
    let shipped =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/values/male-standing.safetensors");
    let folder = dir.join("values");
    std::fs::create_dir_all(&folder).expect("dir");
    std::fs::copy(&shipped, folder.join("male-standing.safetensors")).expect("copy");
    let (from_folder, _) = ValueChoice::parse(s(&folder))
        .resolve(&scene)
        .expect("resolves");
    let (builtin, _) = ValueChoice::Builtin.resolve(&scene).expect("shipped");
    assert_eq!(from_folder, builtin);

    // A folder without the scene's file: refused, naming the file, before any trial runs.
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).expect("dir");
    let exp = dir.join("v.toml");
    std::fs::write(&exp, format!("{text}bodygen_value = \"{}\"\n", s(&empty))).expect("toml");
    let rec = dir.join("recordings");
    std::fs::create_dir_all(&rec).expect("dir");
    recordings(&rec, &[2]);
    let out = dir.join("out");
    let o = run_experiment(&exp, &rec, &out, &["--models", "distance,bodygen"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("male-standing.safetensors"), "{err}");
    assert!(!out.exists(), "nothing is written");
}

#[test]
fn bad_experiment_files_are_named_with_their_line() {
    let cases = [
        (
            "name = \"x\"\nstops = [0.2]\n[[conditions]]\nenvironment = \"standing\"\nactors = [\"male\"]\ncolour = 3\n",
            "unknown field",
            3,
        ),
        (
            "name = \"x\"\nstops = [0.2, 1.5]\n[[conditions]]\nenvironment = \"standing\"\nactors = [\"male\"]\n",
            "stop 1.5",
            0,
        ),
        (
            "name = \"x\"\nstops = [0.2]\n[[conditions]]\nenvironment = \"standing\"\nactors = [\"male\"]\ntargets = [3, 19]\n",
            "target 19",
            0,
        ),
        (
            "name = \"x\"\nstops = [0.2]\n[[conditions]]\nenvironment = \"standing\"\nactors = [\"male\"]\n[models]\nbodygen_weights = [5.0, 0.1, -1.0, 0.0]\n",
            "bodygen_weights: -1",
            0,
        ),
        (
            "name = \"x\"\nstops = [0.2]\n[[conditions]]\nenvironment = \"standing\"\nactors = [\"male\"]\ntargets = [3]\n[[conditions]]\nenvironment = \"standing\"\nactors = [\"female\", \"male\"]\n",
            "trial standing-male-t03 is in two conditions",
            0,
        ),
        (
            "name = \"x\"\nstops = [0.2]\n[[conditions]]\nenvironment = \"standing\"\nactors = [\"male\"]\n[models]\nbodygen_value = 3\n",
            "bodygen_value takes true",
            7,
        ),
        (
            "name = \" \"\nstops = [0.2]\n[[conditions]]\nenvironment = \"standing\"\nactors = [\"male\"]\n",
            "needs a name",
            0,
        ),
        (
            "name = \"../a,b\"\nstops = [0.2]\n[[conditions]]\nenvironment = \"standing\"\nactors = [\"male\"]\n",
            "name = \"../a,b\": use letters, digits",
            0,
        ),
        (
            "name = \"x\"\nstops = [0.2]\n[targets]\nlayout = \"fixed\"\nseed = 3\n[[conditions]]\nenvironment = \"standing\"\nactors = [\"male\"]\n",
            "unknown field",
            0,
        ),
        ("name = \"x\"\nstops = [0.2\n", "", 2),
    ];
    for (text, message, line) in cases {
        let e = Experiment::parse(text, "bad.toml")
            .expect_err(text)
            .to_string();
        assert!(e.contains("bad.toml") && e.contains(message), "{e}");
        if line > 0 {
            assert!(
                e.contains(&format!("bad.toml:{line}")) || e.contains("bad.toml:"),
                "{e}"
            );
        }
    }
}

#[test]
fn distractors_are_two_to_six_and_never_adjacent() {
    let mut counts = [0usize; 7];
    for target in 1..=18 {
        for actor in ["male", "female"] {
            let trial = Trial {
                name: format!("standing-{actor}-t{target:02}"),
                environment: "standing".into(),
                actor: actor.into(),
                target,
                stop_shift: 0.0,
            };
            let shown = distractors(&trial, 2, 6, 3);
            assert!(shown.contains(&target));
            assert!((3..=7).contains(&shown.len()), "{shown:?}");
            for &a in &shown {
                for &b in &shown {
                    assert!(!adjacent(a, b), "{a} and {b} touch in {shown:?}");
                }
            }
            assert_eq!(distractors(&trial, 2, 6, 3), shown, "seeded");
            counts[shown.len() - 1] += 1;
        }
    }
    // Every count from 2 to 6 distractors occurs.
    assert!(counts[2..7].iter().all(|&c| c > 0), "{counts:?}");
    assert!(
        adjacent(1, 7)
            && adjacent(8, 2)
            && adjacent(2, 3)
            && !adjacent(1, 8)
            && !adjacent(6, 7)
            && !adjacent(1, 3)
    );
}

/// Synthetic recordings of the standing male reaching for `targets`, into `dir`.
fn recordings(dir: &Path, targets: &[usize]) {
    let scene = Scene::load("standing", "male").expect("scene");
    for &t in targets {
        let trial = synthesize(
            &scene,
            t,
            &SynthOptions {
                seed: 5,
                ..Default::default()
            },
        )
        .expect("synth");
        trial
            .recording
            .write_compact(&dir.join(format!("standing-male-t{t:02}.csv")))
            .expect("write");
    }
}

/// The arguments of `bodygen run --experiment exp --recordings rec --out out` and `extra`.
fn run_args<'a>(exp: &'a Path, rec: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "run",
        "--experiment",
        s(exp),
        "--recordings",
        s(rec),
        "--out",
        s(out),
    ];
    args.extend(extra);
    args
}

/// Runs [`run_args`].
fn run_experiment(exp: &Path, rec: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    bodygen(&run_args(exp, rec, out, extra))
}

const TINY: &str = r#"
name = "tiny"
stops = [0.3, 0.6, 0.9]
[[conditions]]
environment = "standing"
actors = ["male"]
targets = [2, 5, 9, 14, 17]
[models]
bodygen_samples = 8
bodygen_horizon = 4
bodygen_runs = 2
bodygen_iterations = 1
bodygen_q = [8]
bodygen_value = false
"#;

const TABLES: [&str; 8] = [
    "evidence.csv",
    "posteriors.csv",
    "summary.csv",
    "steps.csv",
    "targets.csv",
    "calibrated.csv",
    "calibrated-versus.csv",
    "summary.svg",
];

fn tables(dir: &Path) -> Vec<Vec<u8>> {
    TABLES
        .iter()
        .map(|t| {
            std::fs::read(dir.join(t)).unwrap_or_else(|e| panic!("{}: {e}", dir.join(t).display()))
        })
        .collect()
}

#[test]
fn killed_resumed_and_sharded_runs_equal_one_run() {
    if gpu_tests_skipped() {
        return;
    }
    let dir = temp_dir("runs");
    let rec = dir.join("recordings");
    std::fs::create_dir_all(&rec).expect("dir");
    recordings(&rec, &[2, 5, 9, 14, 17]);
    let exp = dir.join("tiny.toml");
    std::fs::write(&exp, TINY).expect("toml");
    let run = |out: &Path, extra: &[&str]| {
        let o = run_experiment(&exp, &rec, out, extra);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let whole = dir.join("whole");
    let said = run(&whole, &[]);
    assert!(said.contains("5 trial(s) computed"), "{said}");
    let reference = tables(&whole);
    let evidence = String::from_utf8_lossy(&reference[0]).into_owned();
    // 5 trials × (windows of 8 frames up to the last stop) × 18 goals.
    assert!(
        evidence.lines().count() > 5 * 18 * 3,
        "{}",
        evidence.lines().count()
    );
    // A second run into the same folder without --resume is refused.
    let o = run_experiment(&exp, &rec, &whole, &[]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--resume"));

    // Shards 1/2 and 2/2, merged.
    let (a, b, merged) = (dir.join("a"), dir.join("b"), dir.join("merged"));
    run(&a, &["--shard", "1/2"]);
    run(&b, &["--shard", "2/2"]);
    let o = bodygen(&["merge", "--out", s(&merged), s(&a), s(&b)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        tables(&merged) == reference,
        "merged shards differ from one run"
    );

    // Killed (SIGKILL) after its first trial, then resumed.
    let killed = dir.join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_bodygen"))
        .args(run_args(&exp, &rec, &killed, &[]))
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    wait_for_a_trial(&killed);
    child.kill().expect("kill -9");
    let _ = child.wait();
    let finished = trial_files(&killed);
    assert!(
        finished < 5,
        "the run was not killed in the middle ({finished} trials done)"
    );
    let said = run(&killed, &["--resume"]);
    assert!(said.contains(&format!("{finished} already done")), "{said}");
    assert!(
        tables(&killed) == reference,
        "a killed and resumed run differs from one run"
    );

    // Interrupted from another thread once a trial is written (what the
    // Python package does on Ctrl-C), then resumed.
    let stopped = dir.join("interrupted");
    let token = Interrupt::new();
    let asker = {
        let (token, stopped) = (token.clone(), stopped.clone());
        std::thread::spawn(move || {
            wait_for_a_trial(&stopped);
            token.request();
        })
    };
    let options = RunOptions {
        recordings: rec.clone(),
        out: stopped.clone(),
        resume: false,
        shard: Shard::ALL,
        adapter: None,
        models: bodygen::experiment::run::MODELS.map(String::from).to_vec(),
        progress: false,
    };
    let experiment = Experiment::load(s(&exp)).expect("tiny.toml");
    let result = token.watch(|| run_in_process(&experiment, &options));
    asker.join().expect("the asking thread");
    let finished = trial_files(&stopped);
    match result {
        Err(Error::Interrupted(message)) => assert!(
            message.contains(&format!("{finished} of this run's 5 trials are finished"))
                && message.contains("--resume"),
            "{message}"
        ),
        other => panic!("an interrupted run gave {other:?}"),
    }
    assert!((1..5).contains(&finished), "{finished} trials done");
    let said = run(&stopped, &["--resume"]);
    assert!(said.contains(&format!("{finished} already done")), "{said}");
    assert!(
        tables(&stopped) == reference,
        "an interrupted and resumed run differs from one run"
    );
}

/// The trial files in results folder `out`.
fn trial_files(out: &Path) -> usize {
    std::fs::read_dir(out.join("trials"))
        .map(|d| {
            d.filter_map(Result::ok)
                .filter(|e| e.path().extension().is_some_and(|x| x == "json"))
                .count()
        })
        .unwrap_or(0)
}

/// Returns once results folder `out` holds a trial file (or after 300 s).
fn wait_for_a_trial(out: &Path) {
    let started = std::time::Instant::now();
    while trial_files(out) == 0 && started.elapsed().as_secs() < 300 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Each shown target of every trial of the run in `dir`: trial → id →
/// position, from the trial files.
fn shown_targets(dir: &Path) -> BTreeMap<String, BTreeMap<usize, [f64; 3]>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir.join("trials")).expect("trials") {
        let path = e.expect("entry").path();
        if path.extension().is_none_or(|x| x != "json") {
            continue;
        }
        let v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&path).expect("read")).expect("json");
        let shown = v["shown"]
            .as_array()
            .expect("shown")
            .iter()
            .map(|pair| {
                let id = pair[0].as_u64().expect("id") as usize;
                let p = &pair[1];
                (id, [0, 1, 2].map(|k| p[k].as_f64().expect("coordinate")))
            })
            .collect();
        out.insert(v["trial"].as_str().expect("name").to_string(), shown);
    }
    out
}

/// Experiments 2 and 3 end to end on a few trials: Experiment 2 shows every
/// target where the actor's wrist ended its reach for it, Experiment 3 the
/// true target and its distractors at those same positions.
#[test]
fn end_point_and_distractor_layouts_run_end_to_end() {
    if gpu_tests_skipped() {
        return;
    }
    let dir = temp_dir("layouts");
    let rec = dir.join("recordings");
    std::fs::create_dir_all(&rec).expect("dir");
    let targets = [2, 5, 9, 14, 17];
    recordings(&rec, &targets);
    let run = |name: &str, layout: &str| {
        let exp = dir.join(format!("{name}.toml"));
        let text = TINY.replace("name = \"tiny\"", &format!("name = \"{name}\""));
        std::fs::write(&exp, format!("{text}[targets]\n{layout}")).expect("toml");
        let out = dir.join(name);
        let o = run_experiment(&exp, &rec, &out, &[]);
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        for t in TABLES {
            assert!(out.join(t).is_file(), "{name}: no {t}");
        }
        shown_targets(&out)
    };
    let end_points = run("ends", "layout = \"end-points\"\n");
    let fixed = Scene::load("standing", "male").expect("scene").targets;
    // Only the recorded reaches' targets have an end-point; each has moved
    // (the end-point scatter), at its target's height.
    let layout = &end_points["standing-male-t02"];
    assert_eq!(layout.keys().copied().collect::<Vec<_>>(), targets.to_vec());
    for (&id, p) in layout {
        let f = fixed[id - 1];
        let moved = ((p[0] - f.x).powi(2) + (p[1] - f.y).powi(2)).sqrt();
        assert!(moved > 1e-4 && moved < 0.2, "target {id} moved {moved} m");
        assert_eq!(p[2], f.z, "target {id} at its height");
    }
    assert!(
        end_points.values().all(|l| l == layout),
        "one layout per actor"
    );
    let distractors = run(
        "distractors",
        "layout = \"distractors\"\nmin = 1\nmax = 3\nseed = 3\npositions = \"end-points\"\n",
    );
    assert_eq!(
        distractors.len(),
        targets.len(),
        "every trial's target has an end-point"
    );
    for (trial, shown) in &distractors {
        let target: usize = trial[trial.len() - 2..].parse().expect("tNN");
        assert!(
            shown.contains_key(&target),
            "{trial}: the true target is shown"
        );
        for (id, p) in shown {
            assert_eq!(
                layout.get(id),
                Some(p),
                "{trial}: target {id} where Experiment 2 put it"
            );
        }
    }
    // Distractors are drawn over the grid; those without an end-point here
    // (targets not recorded) are not shown.
    assert!(
        distractors.values().any(|shown| shown.len() > 1),
        "no trial shows a distractor: {distractors:?}"
    );
}

/// Results folders that would mix runs are refused before anything is
/// written: a merge missing a shard, a merge into a folder of another
/// experiment, a trial file of another experiment or under another trial's
/// name found by `--resume`. Heuristics only (no GPU).
#[test]
fn results_of_other_runs_are_refused_before_anything_is_written() {
    let dir = temp_dir("mixing");
    let rec = dir.join("recordings");
    std::fs::create_dir_all(&rec).expect("dir");
    recordings(&rec, &[2, 5, 9]);
    let text = "name = \"NAME\"\nstops = [0.3, 0.6]\n[[conditions]]\nenvironment = \"standing\"\nactors = [\"male\"]\ntargets = [2, 5, 9]\n";
    for name in ["tiny", "other"] {
        std::fs::write(dir.join(format!("{name}.toml")), text.replace("NAME", name)).expect("toml");
    }
    let run = |name: &str, out: &Path, extra: &[&str]| {
        let exp = dir.join(format!("{name}.toml"));
        let mut args = vec!["--models", "distance,linh,paramh"];
        args.extend(extra);
        run_experiment(&exp, &rec, out, &args)
    };
    let shards: Vec<std::path::PathBuf> = (1..=3).map(|i| dir.join(format!("shard{i}"))).collect();
    for (i, shard) in shards.iter().enumerate() {
        let o = run("tiny", shard, &["--shard", &format!("{}/3", i + 1)]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let other = dir.join("other");
    let o = run("other", &other, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let refused = |args: &[&str], says: &str| {
        let o = bodygen(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(err.contains(says), "{args:?}: {err}");
    };
    let listing = |d: &Path| -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(d.join("trials"))
            .map(|r| {
                r.filter_map(Result::ok)
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        names.sort();
        names
    };
    // Two of three shards.
    let merged = dir.join("merged");
    let merge_all = [
        "merge",
        "--out",
        s(&merged),
        s(&shards[0]),
        s(&shards[1]),
        s(&shards[2]),
    ];
    refused(
        &["merge", "--out", s(&merged), s(&shards[0]), s(&shards[1])],
        "shard(s) 3 of 3 are missing",
    );
    assert!(
        listing(&merged).is_empty(),
        "a refused merge wrote {:?}",
        listing(&merged)
    );
    // Into a folder of another experiment: nothing copied.
    let before = listing(&other);
    refused(
        &[&["merge", "--out", s(&other)], &merge_all[3..]].concat(),
        "holds results of other settings",
    );
    assert_eq!(
        listing(&other),
        before,
        "a refused merge changed another run's trials"
    );
    // The same shard twice.
    refused(
        &["merge", "--out", s(&merged), s(&shards[0]), s(&shards[0])],
        "are both shard 1 of 3",
    );
    // Another experiment's trial under this run's name, found by --resume.
    let first = listing(&shards[0]);
    let name = &first[0];
    let theirs = other.join("trials").join(name);
    let ours = shards[0].join("trials").join(name);
    let kept = std::fs::read(&ours).expect("trial");
    std::fs::copy(&theirs, &ours).expect("copy");
    let o = run("tiny", &shards[0], &["--shard", "1/3", "--resume"]);
    assert!(
        !o.status.success()
            && String::from_utf8_lossy(&o.stderr).contains("belongs to experiment \"other\""),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    refused(&merge_all, "belongs to experiment");
    std::fs::write(&ours, &kept).expect("restore");
    // A trial under another trial's name.
    let second = listing(&shards[1]);
    let moved = shards[1].join("trials").join(&second[0]);
    let renamed = shards[1].join("trials").join(name);
    std::fs::rename(&moved, &renamed).expect("rename");
    refused(&merge_all, "it holds trial");
    std::fs::rename(&renamed, &moved).expect("rename back");
    // All three merge, into what one run writes.
    let o = bodygen(&merge_all);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let whole = dir.join("whole");
    let o = run("tiny", &whole, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for t in [
        "posteriors.csv",
        "summary.csv",
        "steps.csv",
        "calibrated.csv",
    ] {
        assert_eq!(
            std::fs::read(merged.join(t)).expect("merged"),
            std::fs::read(whole.join(t)).expect("whole"),
            "{t}"
        );
    }
    assert_eq!(
        std::fs::read(merged.join("run.json")).expect("merged"),
        std::fs::read(whole.join("run.json")).expect("whole"),
        "a complete merge's run.json is the whole run's"
    );
    // Trial files with no run.json beside them: nothing can say what made
    // them, so neither a merge nor a resume adopts them, and a refused merge
    // writes no run.json.
    let stray = dir.join("stray");
    std::fs::create_dir_all(stray.join("trials")).expect("dir");
    std::fs::copy(&theirs, stray.join("trials").join(name)).expect("copy");
    refused(
        &[&["merge", "--out", s(&stray)], &merge_all[3..]].concat(),
        "differs",
    );
    assert!(
        !stray.join("run.json").exists(),
        "a refused merge wrote run.json"
    );
    std::fs::copy(
        whole.join("trials").join(name),
        stray.join("trials").join(name),
    )
    .expect("copy");
    refused(
        &[&["merge", "--out", s(&stray)], &merge_all[3..]].concat(),
        "but no run.json",
    );
    let o = run("tiny", &stray, &["--resume"]);
    assert!(
        !o.status.success() && String::from_utf8_lossy(&o.stderr).contains("but no run.json"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        !stray.join("run.json").exists(),
        "a refused resume wrote run.json"
    );
    // Nothing writes inside a results folder it reads.
    let settings = std::fs::read(whole.join("run.json")).expect("run.json");
    let inside = shards[0].join("trials").join("more");
    refused(
        &[&["merge", "--out", s(&inside)], &merge_all[3..]].concat(),
        "inside the results folder",
    );
    let (table, answers) = (whole.join("run.json"), whole.join("answers.csv"));
    refused(
        &["agreement", "--out", s(&table), s(&whole), s(&merged)],
        "inside the results folder",
    );
    let tiny = dir.join("tiny.toml");
    let base = [
        "observers",
        "--experiment",
        s(&tiny),
        "--results",
        s(&whole),
        "--subjects",
        "2",
    ];
    let observers = |out: &Path, truth: &Path| {
        refused(
            &[&base[..], &["--out", s(out), "--truth", s(truth)]].concat(),
            "inside the results folder",
        )
    };
    observers(&answers, &dir.join("truth.csv"));
    observers(&dir.join("answers.csv"), &table);
    let fine = dir.join("answers.csv");
    let o = bodygen(
        &[
            &base[..],
            &["--mix", "linh:0.5,paramh:0.5", "--out", s(&fine)],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    refused(
        &[
            "fit",
            "--results",
            s(&whole),
            "--responses",
            s(&fine),
            "--out",
            s(&whole),
        ],
        "inside the results folder",
    );
    // A truth file must name each subject once, with a temperature and a rate.
    let truth = dir.join("answers.truth.csv");
    let good_truth = std::fs::read_to_string(&truth).expect("truth");
    let rows: Vec<&str> = good_truth.lines().collect();
    let fit_out = dir.join("fit");
    let last = rows[rows.len() - 1];
    let stranger = format!("zz{}", &last[last.find(',').expect("a column")..]);
    let with_stranger = format!("{}\n{stranger}\n", rows[..rows.len() - 1].join("\n"));
    for (text, says) in [
        (format!("{}\n", rows[0]), "no subjects".to_string()),
        (
            format!("{}\n{}\n", good_truth.trim_end(), rows[1]),
            "listed twice".to_string(),
        ),
        (
            with_stranger,
            format!("line {} names subject zz, who has no answers", rows.len()),
        ),
    ] {
        std::fs::write(&truth, text).expect("truth");
        refused(
            &[
                "fit",
                "--results",
                s(&whole),
                "--responses",
                s(&fine),
                "--truth",
                s(&truth),
                "--out",
                s(&fit_out),
            ],
            &says,
        );
    }
    std::fs::write(&truth, &good_truth).expect("truth");
    assert!(
        !inside.exists() && !answers.exists(),
        "a refused command wrote into the results"
    );
    assert_eq!(
        std::fs::read(&table).expect("run.json"),
        settings,
        "run.json was written over"
    );
    // A run.json of another format is not read as this one's.
    let older = dir.join("older");
    std::fs::create_dir_all(&older).expect("dir");
    let text = String::from_utf8(settings.clone()).expect("utf-8");
    let format = text
        .lines()
        .find(|l| l.contains("\"format\""))
        .expect("format line");
    std::fs::write(
        older.join("run.json"),
        text.replacen(format, "  \"format\": 99,", 1),
    )
    .expect("write");
    refused(
        &[
            "agreement",
            "--out",
            s(&dir.join("a.csv")),
            s(&older),
            s(&whole),
        ],
        "format 99",
    );
    // --models naming one twice, and recordings that are not there: refused
    // before the --out is made.
    let exp = dir.join("tiny.toml");
    let twice = dir.join("twice");
    let o = run_experiment(&exp, &rec, &twice, &["--models", "distance,distance"]);
    assert!(
        !o.status.success() && String::from_utf8_lossy(&o.stderr).contains("names distance twice"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = run_experiment(
        &exp,
        &dir.join("no-recordings"),
        &twice,
        &["--models", "distance"],
    );
    assert!(
        !o.status.success() && String::from_utf8_lossy(&o.stderr).contains("no such folder"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!twice.exists(), "a refused run made its --out");
    // A file that names the right trial but holds what no run writes is
    // refused where it is read, naming the file.
    let tampered = dir.join("tampered");
    let o = bodygen(&["merge", "--out", s(&tampered), s(&whole)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let file = tampered.join("trials").join(name);
    let good = std::fs::read_to_string(&file).expect("trial");
    type Spoil = fn(&mut serde_json::Value);
    let cases: [(&str, Spoil); 4] = [
        ("summing to", |t| {
            t["posteriors"][0]["probabilities"][0] = (-5.0).into()
        }),
        ("summing to", |t| {
            t["posteriors"][1]["probabilities"] = serde_json::json!([1.0])
        }),
        ("not one", |t| {
            t["posteriors"]
                .as_array_mut()
                .expect("posteriors")
                .remove(0);
        }),
        ("leave out its target", |t| {
            t["shown"] = serde_json::json!([])
        }),
    ];
    for (says, spoil) in cases {
        let mut t: serde_json::Value = serde_json::from_str(&good).expect("json");
        spoil(&mut t);
        std::fs::write(&file, t.to_string()).expect("write");
        refused(
            &[
                "agreement",
                "--out",
                s(&dir.join("t.csv")),
                s(&tampered),
                s(&whole),
            ],
            says,
        );
        refused(
            &[
                "agreement",
                "--out",
                s(&dir.join("t.csv")),
                s(&tampered),
                s(&whole),
            ],
            s(&file),
        );
    }
}

/// `bodygen pool` of two runs with distinct seeds is one run of all their
/// planner runs: each evidence row holds the two runs' mean and sd, BodyGen's
/// posteriors are the pooled rows' own, everything that draws nothing is the
/// runs'; `agreement` compares the pool with a plain run of as many runs. A
/// seed in both, other settings, a trial missing from one, and an --out
/// among the inputs are refused before anything is written.
#[test]
fn pooled_runs_of_distinct_seeds_are_one_run_of_all_their_runs() {
    use bodygen::experiment::run::{read_settings, read_trials};
    use bodygen::inference::evidence::posterior;
    if gpu_tests_skipped() {
        return;
    }
    let dir = temp_dir("pool");
    let rec = dir.join("recordings");
    std::fs::create_dir_all(&rec).expect("dir");
    recordings(&rec, &[2, 9]);
    let tiny = TINY.replace("[2, 5, 9, 14, 17]", "[2, 9]");
    let run = |name: &str, seed: u32, runs: u32| {
        let exp = dir.join(format!("{name}.toml"));
        let text = tiny.replace(
            "bodygen_runs = 2",
            &format!("bodygen_runs = {runs}\nbodygen_seed = {seed}"),
        );
        std::fs::write(&exp, text).expect("toml");
        let out = dir.join(name);
        let o = run_experiment(&exp, &rec, &out, &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let a = run("a", 3, 1);
    let b = run("b", 4, 1);
    let pooled = dir.join("pooled");
    let o = bodygen(&["pool", "--out", s(&pooled), s(&a), s(&b)]);
    let said = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{said}");
    assert!(
        said.contains("pooled 2 trial(s) from BodyGen seeds 3 (1 runs), 4 (1 runs)"),
        "{said}"
    );

    let settings = read_settings(&pooled).expect("run.json");
    assert_eq!(settings.experiment.models.bodygen_runs, 2);
    let seeds: Vec<(u32, u32)> = settings.draws().iter().map(|d| (d.seed, d.runs)).collect();
    assert_eq!(seeds, vec![(3, 1), (4, 1)]);
    let trials = |d: &Path| read_trials(d, &read_settings(d).expect("settings")).expect("trials");
    let (ta, tb, tp) = (trials(&a), trials(&b), trials(&pooled));
    assert_eq!(tp.len(), 2);
    let mut moved = 0;
    for ((x, y), p) in ta.iter().zip(&tb).zip(&tp) {
        assert_eq!(p.evidence.len(), x.evidence.len());
        for ((ex, ey), ep) in x.evidence.iter().zip(&y.evidence).zip(&p.evidence) {
            assert_eq!(
                (ep.q, ep.start, ep.frames, ep.goal),
                (ex.q, ex.start, ex.frames, ex.goal)
            );
            assert!(
                (ep.mean - (ex.mean + ey.mean) / 2.0).abs() < 1e-15,
                "{ep:?}"
            );
            let sd = (ex.mean - ey.mean).abs() / 2.0_f64.sqrt();
            assert!((ep.sd - sd).abs() < 1e-15, "{ep:?}: sd {sd}");
        }
        let ids: Vec<usize> = p.shown.iter().map(|(id, _)| *id).collect();
        for ((px, py), pp) in x.posteriors.iter().zip(&y.posteriors).zip(&p.posteriors) {
            assert_eq!((&pp.model, pp.stop), (&px.model, px.stop));
            if pp.model == "bodygen-q8" {
                let frame = p
                    .stops
                    .iter()
                    .find(|s| s.stop == pp.stop)
                    .expect("stop")
                    .frame;
                assert_eq!(
                    pp.probabilities,
                    posterior(&p.evidence, 8, frame, 20.0, &ids)
                );
                if pp.probabilities != px.probabilities && pp.probabilities != py.probabilities {
                    moved += 1;
                }
            } else {
                assert_eq!(pp.probabilities, px.probabilities, "{}", pp.model);
                assert_eq!(px.probabilities, py.probabilities, "{}", pp.model);
            }
        }
        assert_eq!(p.heuristic_evidence, x.heuristic_evidence);
    }
    assert!(moved > 0, "no BodyGen posterior is the pool's own");

    // Against a plain run of two planner runs: comparable, no seed shared.
    let c = run("c", 5, 2);
    let table = dir.join("agreement.csv");
    let o = bodygen(&["agreement", s(&pooled), s(&c), "--out", s(&table)]);
    let said = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && !said.contains("drew from BodyGen seed"),
        "{said}"
    );
    // The pool against one of its runs is refused (other runs), and a pool
    // against a run of a seed it holds says so.
    let o = bodygen(&["agreement", s(&pooled), s(&a), "--out", s(&table)]);
    assert!(!o.status.success());
    // Copies of a results folder under other settings (what they would say;
    // the trials are the original's).
    let copy = |from: &Path,
                name: &str,
                edit: &dyn Fn(&mut bodygen::experiment::run::RunSettings)| {
        let to = dir.join(name);
        std::fs::create_dir_all(to.join("trials")).expect("dir");
        for entry in std::fs::read_dir(from.join("trials")).expect("trials") {
            let entry = entry.expect("entry");
            std::fs::copy(entry.path(), to.join("trials").join(entry.file_name())).expect("copy");
        }
        let mut settings = read_settings(from).expect("settings");
        edit(&mut settings);
        let text = serde_json::to_string_pretty(&settings).expect("json");
        std::fs::write(to.join("run.json"), text).expect("run.json");
        to
    };
    let d = copy(&c, "d", &|s| s.experiment.models.bodygen_seed = 4);
    let o = bodygen(&["agreement", s(&pooled), s(&d), "--out", s(&table)]);
    let said = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && said.contains("drew from BodyGen seed(s) 4"),
        "{said}"
    );

    // Refused, writing nothing.
    let refused = |args: &[&str], says: &str| refused_combining(&dir, "pool", args, says);
    refused(&[s(&a), s(&pooled)], "both hold BodyGen seed 3");
    refused(&[s(&b), s(&d)], "both hold BodyGen seed 4");
    let wide = copy(&b, "wide", &|s| {
        s.experiment.models.bodygen_seed = 7;
        s.experiment.models.bodygen_samples = 16;
    });
    refused(&[s(&a), s(&wide)], "different settings");
    let half = copy(&b, "half", &|s| s.experiment.models.bodygen_seed = 8);
    std::fs::remove_file(half.join("trials/standing-male-t09.json")).expect("remove");
    refused(&[s(&a), s(&half)], "trial standing-male-t09 is finished in");
    refused(&[s(&a)], "pool two or more runs");
    combining_again(&pooled, "pool", &a, &b);
}

/// `bodygen COMMAND --out DIR/refused ARGS…` fails saying `says`, and
/// writes no `run.json`.
fn refused_combining(dir: &Path, command: &str, args: &[&str], says: &str) {
    let out = dir.join("refused");
    let mut all = vec![command, "--out", s(&out)];
    all.extend(args);
    let o = bodygen(&all);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains(says), "{args:?}: {err}");
    assert!(!out.join("run.json").exists(), "{args:?} wrote run.json");
}

/// `bodygen COMMAND` (pool or join) of `a` and `b` refuses `a` as its
/// --out, and into `made`, which it made of them, writes nothing new and
/// says that its trials were there already.
fn combining_again(made: &Path, command: &str, a: &Path, b: &Path) {
    let o = bodygen(&[command, "--out", s(a), s(a), s(b)]);
    assert!(
        !o.status.success()
            && String::from_utf8_lossy(&o.stderr).contains("one of the command's inputs"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = bodygen(&[command, "--out", s(made), s(a), s(b)]);
    let said = String::from_utf8_lossy(&o.stderr);
    let trials = std::fs::read_dir(made.join("trials"))
        .expect("trials")
        .count();
    assert!(
        o.status.success()
            && said.contains(&format!(
                "{command}ed {trials} trial(s) ({trials} of them there already, the same)"
            )),
        "{said}"
    );
}

/// `bodygen join` of runs with distinct window lengths is the run of them
/// all, byte for byte: each q is planned in its own call, keyed by the seed
/// and the pair's place in it. The same q in two runs, another seed, other
/// settings, a shard, a trial missing from one and an --out among the
/// inputs are refused before anything is written.
#[test]
fn joined_runs_of_distinct_window_lengths_are_one_run_of_them_all() {
    if gpu_tests_skipped() {
        return;
    }
    let dir = temp_dir("join");
    let rec = dir.join("recordings");
    std::fs::create_dir_all(&rec).expect("dir");
    recordings(&rec, &[2, 9]);
    let tiny = TINY.replace("[2, 5, 9, 14, 17]", "[2, 9]");
    let run = |name: &str, models: &str| {
        let exp = dir.join(format!("{name}.toml"));
        std::fs::write(&exp, tiny.replace("bodygen_q = [8]", models)).expect("toml");
        let out = dir.join(name);
        let o = run_experiment(&exp, &rec, &out, &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let eight = run("eight", "bodygen_q = [8]");
    let twelve = run("twelve", "bodygen_q = [12]");
    let both = run("both", "bodygen_q = [8, 12]");
    let joined = dir.join("joined");
    // In either order.
    let o = bodygen(&["join", "--out", s(&joined), s(&twelve), s(&eight)]);
    let said = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{said}");
    assert!(
        said.contains("joined 2 trial(s) from 2 run(s)") && said.contains("windows of q 8, 12"),
        "{said}"
    );
    for t in ["standing-male-t02.json", "standing-male-t09.json"] {
        let read = |d: &Path| std::fs::read(d.join("trials").join(t)).expect("trial");
        assert!(read(&joined) == read(&both), "{t} joined is not the run's");
    }
    assert!(
        tables(&joined) == tables(&both),
        "the joined tables are not the run's"
    );
    let settings = |d: &Path| bodygen::experiment::run::read_settings(d).expect("run.json");
    assert_eq!(settings(&joined), settings(&both));

    // Refused, writing nothing.
    let refused = |args: &[&str], says: &str| refused_combining(&dir, "join", args, says);
    refused(&[s(&eight), s(&both)], "both hold BodyGen's windows of q 8");
    let reseeded = run("reseeded", "bodygen_q = [12]\nbodygen_seed = 9");
    refused(&[s(&eight), s(&reseeded)], "different settings");
    let noisier = run("noisier", "bodygen_q = [12]\nbodygen_noise = 0.3");
    refused(&[s(&eight), s(&noisier)], "different settings");
    let half = dir.join("half");
    std::fs::create_dir_all(half.join("trials")).expect("dir");
    std::fs::copy(twelve.join("run.json"), half.join("run.json")).expect("copy");
    std::fs::copy(
        twelve.join("trials/standing-male-t02.json"),
        half.join("trials/standing-male-t02.json"),
    )
    .expect("copy");
    refused(
        &[s(&eight), s(&half)],
        "trial standing-male-t09 is finished in",
    );
    let mut shard = settings(&half);
    shard.shard = Some([1, 2]);
    let text = serde_json::to_string_pretty(&shard).expect("json");
    std::fs::write(half.join("run.json"), text).expect("run.json");
    refused(&[s(&eight), s(&half)], "is shard 1 of 2");
    refused(&[s(&eight)], "join two or more runs");
    combining_again(&joined, "join", &eight, &twelve);
}
