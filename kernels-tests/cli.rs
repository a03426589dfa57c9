//! The `bodygen` binary as a user runs it: simulate (formats, errors, partial
//! output), scene pictures, bench JSON, the demo, plan and train-value, synth
//! and infer, and observers, fit and report.

use std::path::Path;
use std::process::Output;

mod support;
use support::{bodygen, bodygen_ok, fit_data, gpu_tests_skipped, one_condition, root, s, temp_dir};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn simulate_writes_mujocos_trajectory() {
    let dir = temp_dir("simulate");
    let out = dir.join("t.csv");
    let model = root().join("kernels-tests/models/flags.xml");
    let ctrl = root().join("kernels-tests/oracle/flags.ctrl.csv");
    let o = bodygen(&[
        "simulate",
        "--model",
        s(&model),
        "--ctrl",
        s(&ctrl),
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let ours = std::fs::read_to_string(&out).expect("output");
    let theirs = std::fs::read_to_string(root().join("kernels-tests/oracle/flags.traj.csv"))
        .expect("reference");
    let (ours, theirs): (Vec<&str>, Vec<&str>) = (ours.lines().collect(), theirs.lines().collect());
    assert_eq!(ours[0], theirs[0], "header");
    assert_eq!(
        ours[0],
        "step,time,rail,hinge,rail.v,hinge.v,top.x,top.y,top.z"
    );
    assert_eq!(ours.len(), theirs.len());
    for (a, b) in ours.iter().zip(&theirs).skip(1) {
        let a: Vec<f64> = a.split(',').map(|x| x.parse().expect("number")).collect();
        let b: Vec<f64> = b.split(',').map(|x| x.parse().expect("number")).collect();
        assert!(
            a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-9),
            "{a:?} vs {b:?}"
        );
    }
}

#[test]
fn simulate_names_the_bad_line_of_a_controls_file() {
    let dir = temp_dir("badctrl");
    let model = root().join("kernels-tests/models/flags.xml");
    let cases = [
        (
            "push,twist\n1,2\n1,oops\n",
            "bad.csv:3",
            "\"oops\" is not a number",
        ),
        (
            "push,shove\n1,2\n",
            "bad.csv:1",
            "\"shove\" is not an actuator",
        ),
        ("push,twist\n1,NaN\n", "bad.csv:2", "must be finite"),
        ("push,twist\n1\n", "bad.csv:2", ""),
    ];
    for (text, place, needle) in cases {
        let ctrl = dir.join("bad.csv");
        std::fs::write(&ctrl, text).expect("write");
        let o = bodygen(&[
            "simulate",
            "--model",
            s(&model),
            "--ctrl",
            s(&ctrl),
            "--out",
            s(&dir.join("t.csv")),
        ]);
        assert!(!o.status.success());
        let e = stderr(&o);
        assert!(e.contains(place) && e.contains(needle), "{text:?}: {e}");
    }
    let o = bodygen(&[
        "simulate",
        "--model",
        "no/such.xml",
        "--ctrl",
        "c.csv",
        "--out",
        "t.csv",
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("no/such.xml"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn simulate_keeps_the_rows_before_a_divergence() {
    let dir = temp_dir("diverge");
    let model = dir.join("m.xml");
    std::fs::write(
        &model,
        r#"<mujoco><option timestep="0.01"/><worldbody><body><joint name="j" stiffness="1e12"/>
           <geom size="0.1" pos="0.2 0 0"/></body></worldbody>
           <actuator><motor name="m" joint="j"/></actuator></mujoco>"#,
    )
    .expect("write");
    let ctrl = dir.join("c.csv");
    std::fs::write(&ctrl, format!("m\n{}", "1\n".repeat(2000))).expect("write");
    let out = dir.join("t.csv");
    let o = bodygen(&[
        "simulate",
        "--model",
        s(&model),
        "--ctrl",
        s(&ctrl),
        "--out",
        s(&out),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("diverged"), "{}", stderr(&o));
    let rows = std::fs::read_to_string(&out)
        .expect("partial output")
        .lines()
        .count();
    assert!(rows > 2 && rows < 2002, "{rows} rows kept");
}

#[test]
fn scene_draws_every_target_and_both_views() {
    let dir = temp_dir("scene");
    for env in ["standing", "sitting", "obstacle"] {
        let out = dir.join(format!("{env}.svg"));
        let o = bodygen(&[
            "scene",
            "--scene",
            env,
            "--actor",
            "female",
            "--out",
            s(&out),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let svg = std::fs::read_to_string(&out).expect("svg");
        assert!(svg.starts_with("<svg") && svg.contains("top view") && svg.contains("side view"));
        // Each target is numbered once (in the top view).
        for id in 1..=18 {
            assert!(
                svg.contains(&format!(">\n{id}\n</text>")),
                "{env}: target {id}"
            );
        }
    }
    let o = bodygen(&["scene", "--scene", "moon", "--out", s(&dir.join("x.svg"))]);
    assert!(
        !o.status.success() && stderr(&o).contains("standing, sitting, obstacle"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn bench_prints_one_json_line() {
    let o = bodygen(&[
        "bench",
        "--backend",
        "cpu",
        "--rollouts",
        "8",
        "--horizon",
        "20",
        "--no-contacts",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let line = String::from_utf8_lossy(&o.stdout);
    let v: serde_json::Value = serde_json::from_str(line.trim()).expect("json");
    for key in [
        "adapter",
        "backend",
        "rollouts",
        "horizon",
        "contacts",
        "steps_per_second",
    ] {
        assert!(v.get(key).is_some(), "missing {key} in {line}");
    }
    assert_eq!(v["rollouts"], 8);
    assert_eq!(v["contacts"], false);
    assert!(v["steps_per_second"].as_f64().unwrap_or(0.0) > 0.0);
}

#[test]
fn demo_writes_a_report() {
    if gpu_tests_skipped() {
        return;
    }
    let dir = temp_dir("demo");
    let o = bodygen(&["demo", "--out", s(&dir)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report = std::fs::read_to_string(dir.join("report.md")).expect("report");
    // A row per condition and model (BodyGen and the three heuristics).
    let rows: Vec<&str> = report
        .lines()
        .filter(|l| {
            l.starts_with("| standing") || l.starts_with("| sitting") || l.starts_with("| obstacle")
        })
        .collect();
    assert_eq!(rows.len(), 12, "{report}");
    assert_eq!(
        rows.iter().filter(|l| l.contains("bodygen-q10")).count(),
        3,
        "{report}"
    );
    for file in [
        "results/summary.csv",
        "results/summary.svg",
        "results/evidence.csv",
        "obstacle-male-t16-scene.svg",
    ] {
        assert!(dir.join(file).exists(), "{file}");
    }
    assert!(dir.join("recordings/sitting-female-t02").is_dir());
    // Run again into the same folder: the finished trials stand.
    let o = bodygen(&["demo", "--out", s(&dir)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(dir.join("report.md"))
            .expect("report")
            .lines()
            .filter(|l| l.contains("bodygen-q10"))
            .count(),
        3
    );
}

#[test]
fn adapters_lists_the_chosen_adapter_first() {
    if gpu_tests_skipped() {
        return;
    }
    let o = bodygen(&["adapters"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.lines().next().is_some_and(|l| l.starts_with("* ")),
        "{out}"
    );
}

#[test]
fn gpu_bench_prints_one_json_line_and_sweeps() {
    if gpu_tests_skipped() {
        return;
    }
    let o = bodygen(&[
        "bench",
        "--backend",
        "gpu",
        "--rollouts",
        "100",
        "--horizon",
        "12",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let line = String::from_utf8_lossy(&o.stdout);
    let v: serde_json::Value = serde_json::from_str(line.trim()).expect("json");
    assert_eq!(v["backend"], "gpu");
    assert_eq!(v["contacts"], true);
    assert!(v["adapter"].as_str().is_some_and(|a| !a.is_empty()));
    assert!(v["steps_per_second"].as_f64().unwrap_or(0.0) > 0.0);
    let dir = temp_dir("sweep");
    let svg = dir.join("sweep.svg");
    let o = bodygen(&[
        "bench",
        "--backend",
        "gpu",
        "--no-contacts",
        "--sweep",
        "--max-rollouts",
        "1024",
        "--horizon",
        "10",
        "--svg",
        s(&svg),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(
        table.lines().count() >= 3 && table.contains("steps/s"),
        "{table}"
    );
    assert!(
        std::fs::read_to_string(&svg)
            .expect("svg")
            .contains("rollouts per batch")
    );
    let o = bodygen(&[
        "bench",
        "--backend",
        "gpu",
        "--adapter",
        "no-such-adapter-name",
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("mesa-vulkan-drivers"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn plan_writes_wrist_paths_and_a_picture() {
    if gpu_tests_skipped() {
        return;
    }
    let dir = temp_dir("plan");
    let out = dir.join("plan.csv");
    let svg = dir.join("plan.svg");
    let o = bodygen(&[
        "plan",
        "--scene",
        "standing",
        "--actor",
        "female",
        "--target",
        "3",
        "--executed",
        "5",
        "--samples",
        "16",
        "--horizon",
        "5",
        "--out",
        s(&out),
        "--svg",
        s(&svg),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Five runs of two iterations by default; one path per target comes
    // out, the cheapest's.
    let said = stderr(&o);
    assert!(said.contains("5 times each, the cheapest kept"), "{said}");
    assert!(said.contains(" of 5; at "), "{said}");
    assert!(said.contains("(2 MPPI iteration(s) each)"), "{said}");
    assert!(
        said.contains("no wrist path passes through a fixed box of the scene"),
        "{said}"
    );
    let csv = std::fs::read_to_string(&out).expect("csv");
    assert_eq!(csv.lines().count(), 1 + 5, "{csv}");
    assert!(csv.starts_with("target,step,time,wrist_r.x"));
    assert!(
        std::fs::read_to_string(&svg)
            .expect("svg")
            .contains("planned path")
    );
    let o = bodygen(&["plan", "--target", "19", "--out", s(&out)]);
    assert!(!o.status.success() && stderr(&o).contains("targets are 1 to 18"));
    let o = bodygen(&["plan", "--restarts", "0", "--out", s(&out)]);
    assert!(!o.status.success() && stderr(&o).contains("--restarts must be at least 1"));
}

#[test]
fn plan_starts_from_a_state_file_and_names_a_bad_column() {
    if gpu_tests_skipped() {
        return;
    }
    let dir = temp_dir("plan-from");
    let state = dir.join("state.csv");
    let out = dir.join("plan.csv");
    // Leaning forward 20°, the right arm raised and moving: a hand-written state.
    std::fs::write(
        &state,
        "platform_x,platform_y,platform_yaw,torso_lean_forward,torso_lean_side,shoulder_flex_r,shoulder_abduct_r,shoulder_rotate_r,elbow_r,shoulder_flex_l,shoulder_abduct_l,shoulder_rotate_l,elbow_l,shoulder_flex_r.v\n\
         0,0,0,0.35,0,0.8,0,0,0.4,0,0,0,0,1.5\n",
    )
    .expect("state");
    let args = |from: &Path| {
        vec![
            "plan".to_string(),
            "--target".into(),
            "9".into(),
            "--executed".into(),
            "3".into(),
            "--samples".into(),
            "16".into(),
            "--horizon".into(),
            "4".into(),
            "--value".into(),
            "none".into(),
            "--from".into(),
            s(from).into(),
            "--out".into(),
            s(&out).into(),
        ]
    };
    let run = |from: &Path| {
        let a = args(from);
        bodygen(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let o = run(&state);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(&out).expect("csv");
    let first: Vec<f64> = csv
        .lines()
        .nth(1)
        .expect("row")
        .split(',')
        .skip(3)
        .map(|x| x.parse().expect("number"))
        .collect();
    // 20 ms after the raised arm's state, the right wrist is above the table
    // and far forward of where it hangs at rest (y ≈ −0.75).
    assert!(first[2] > 0.9 && first[1] > -0.4, "{first:?}");
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "platform_x,knee_r\n0,0\n").expect("bad");
    let o = run(&bad);
    let e = stderr(&o);
    assert!(
        !o.status.success() && e.contains("bad.csv:1:") && e.contains("knee_r"),
        "{e}"
    );
}

#[test]
fn train_value_writes_an_ensemble_that_plan_reads() {
    if gpu_tests_skipped() {
        return;
    }
    let dir = temp_dir("train-value");
    let value = dir.join("v.safetensors");
    let o = bodygen(&[
        "train-value",
        "--scene",
        "standing",
        "--actor",
        "female",
        "--samples",
        "24",
        "--heldout",
        "8",
        "--rounds",
        "1",
        "--epochs",
        "2",
        "--out",
        s(&value),
    ]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(e.contains("round 1/1") && e.contains("held out"), "{e}");
    let out = dir.join("plan.csv");
    let o = bodygen(&[
        "plan",
        "--actor",
        "female",
        "--target",
        "4",
        "--executed",
        "2",
        "--samples",
        "8",
        "--horizon",
        "3",
        "--value",
        s(&value),
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("with the value ensemble"));
    std::fs::write(&value, b"not safetensors").expect("write");
    let o = bodygen(&["plan", "--value", s(&value), "--out", s(&out)]);
    assert!(
        !o.status.success() && stderr(&o).contains("v.safetensors"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn cli_synth_and_infer() {
    let dir = temp_dir("cli");
    let o = bodygen(&[
        "synth",
        "--scene",
        "obstacle",
        "--actor",
        "female",
        "--target",
        "15",
        "--seed",
        "3",
        "--out",
        s(&dir),
        "--svg",
        s(&dir.join("paths.svg")),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        dir.join("obstacle-female-t15").is_dir() && dir.join("obstacle-female-t15.csv").is_file()
    );
    let out = dir.join("post.csv");
    let rec = dir.join("obstacle-female-t15");
    let o = bodygen(&[
        "infer",
        "--scene",
        "obstacle",
        "--actor",
        "female",
        "--recording",
        s(&rec),
        "--models",
        "distance,linh,paramh",
        "--out",
        s(&out),
        "--svg",
        s(&dir.join("post.svg")),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = std::fs::read_to_string(&out).expect("posterior");
    assert_eq!(table.lines().count(), 1 + 3 * 5 * 18);
    for stop in ["0.2", "0.8"] {
        for model in ["distance", "linh", "paramh"] {
            let total: f64 = table
                .lines()
                .filter(|l| l.starts_with(&format!("{stop},")) && l.contains(&format!(",{model},")))
                .map(|l| {
                    l.rsplit(',')
                        .next()
                        .and_then(|p| p.parse::<f64>().ok())
                        .unwrap_or(0.0)
                })
                .sum();
            assert!(
                (total - 1.0).abs() < 1e-4,
                "{model} at {stop}: probabilities sum to {total}"
            );
        }
    }
    assert!(
        std::fs::read_to_string(dir.join("post.svg"))
            .expect("svg")
            .contains("paramh")
    );
    let o = bodygen(&[
        "infer",
        "--recording",
        s(&rec),
        "--models",
        "bogus",
        "--out",
        s(&out),
    ]);
    assert!(
        !o.status.success() && String::from_utf8_lossy(&o.stderr).contains("no model \"bogus\"")
    );
    let o = bodygen(&["infer", "--recording", "no/such/dir", "--out", s(&out)]);
    assert!(!o.status.success());
}

#[test]
fn observers_fit_and_report_from_the_command_line() {
    let dir = temp_dir("fit-cli");
    let results = fit_data("results");
    let experiment = fit_data("experiment.toml");
    let answers = dir.join("responses.csv");
    let fit = dir.join("fit");
    let report = dir.join("report");
    bodygen_ok(&[
        "observers",
        "--experiment",
        experiment.to_str().expect("utf-8"),
        "--results",
        results.to_str().expect("utf-8"),
        "--subjects",
        "8",
        "--out",
        answers.to_str().expect("utf-8"),
    ]);
    bodygen_ok(&[
        "fit",
        "--results",
        results.to_str().expect("utf-8"),
        "--responses",
        answers.to_str().expect("utf-8"),
        "--truth",
        dir.join("responses.truth.csv").to_str().expect("utf-8"),
        "--bootstrap",
        "100",
        "--out",
        fit.to_str().expect("utf-8"),
    ]);
    for f in [
        "group.csv",
        "crossval.csv",
        "subjects.csv",
        "targets.csv",
        "recovery.csv",
        "recovery-rates.csv",
        "parameters.csv",
        "crossval.svg",
        "subjects.svg",
        "targets.svg",
    ] {
        assert!(fit.join(f).exists(), "fit/{f} missing");
    }
    bodygen_ok(&[
        "report",
        "--fit",
        fit.to_str().expect("utf-8"),
        "--out",
        report.to_str().expect("utf-8"),
    ]);
    let page = std::fs::read_to_string(report.join("index.html")).expect("index.html");
    assert!(page.contains("<svg") && page.contains("Cross-validated") && page.contains("<table>"));
    // The same run made a condition at a time: the same answers, the same fit.
    let settings = bodygen::experiment::run::read_settings(&results).expect("run.json");
    let parts: Vec<String> = ["standing", "obstacle"]
        .map(|e| s(&one_condition(&results, &settings, e, &dir.join(e))).to_string())
        .into();
    let apart = dir.join("apart.csv");
    let mut args = vec!["observers", "--experiment", s(&experiment), "--results"];
    args.extend(parts.iter().map(String::as_str));
    args.extend(["--subjects", "8", "--out", s(&apart)]);
    bodygen_ok(&args);
    let read = |p: &Path| std::fs::read_to_string(p).expect("answers");
    assert_eq!(read(&apart), read(&answers));
    let mut args = vec!["fit", "--results"];
    args.extend(parts.iter().map(String::as_str));
    let fit_apart = dir.join("fit-apart");
    let truth = dir.join("apart.truth.csv");
    args.extend(["--responses", s(&apart), "--truth", s(&truth)]);
    args.extend(["--bootstrap", "100", "--out", s(&fit_apart)]);
    bodygen_ok(&args);
    for table in ["subjects.csv", "recovery.csv"] {
        assert_eq!(
            read(&fit_apart.join(table)),
            read(&fit.join(table)),
            "{table}"
        );
    }
    // Another experiment's name is refused.
    let out = bodygen(&[
        "observers",
        "--experiment",
        "exp1",
        "--results",
        results.to_str().expect("utf-8"),
        "--out",
        dir.join("x.csv").to_str().expect("utf-8"),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("fit-fixture"));
}

/// `bodygen agreement` on two heuristics-only runs of one trial with other
/// BodyGen seeds: the heuristics draw nothing, so they agree perfectly; and
/// runs of another experiment are refused.
#[test]
fn agreement_of_two_seeds_and_a_refusal() {
    let dir = temp_dir("agreement");
    let stimuli = dir.join("stimuli");
    bodygen_ok(&[
        "synth",
        "--scene",
        "standing",
        "--actor",
        "male",
        "--target",
        "4",
        "--out",
        s(&stimuli),
    ]);
    let toml = |seed: u32, stops: &str| {
        let path = dir.join(format!("e{seed}-{}.toml", stops.len()));
        let text = format!(
            "name = \"e\"\nstops = [{stops}]\n[[conditions]]\nenvironment = \"standing\"\nactors = [\"male\"]\ntargets = [4]\n[models]\nbodygen_seed = {seed}\n"
        );
        std::fs::write(&path, text).expect("toml");
        path
    };
    let run = |experiment: &Path, out: &Path| {
        bodygen_ok(&[
            "run",
            "--experiment",
            s(experiment),
            "--recordings",
            s(&stimuli),
            "--out",
            s(out),
            "--models",
            "distance,linh",
        ]);
    };
    let (a, b, c) = (dir.join("a"), dir.join("b"), dir.join("c"));
    run(&toml(1, "0.5, 0.8"), &a);
    run(&toml(2, "0.5, 0.8"), &b);
    let table = dir.join("agreement.csv");
    bodygen_ok(&["agreement", s(&a), s(&b), "--out", s(&table)]);
    let text = std::fs::read_to_string(&table).expect("table");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("environment,stop,model,trials,same_argmax,log_posterior_r,mean_total_variation")
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 2 * 2, "{text}");
    for row in rows {
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!((f[3], f[4], f[6]), ("1", "1.0000", "0.0000"), "{row}");
    }
    // Another experiment (other stops) is not a second seed of this one.
    run(&toml(2, "0.5"), &c);
    let out = bodygen(&["agreement", s(&a), s(&c), "--out", s(&table)]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("different settings"),
        "{}",
        stderr(&out)
    );
}
