//! Model fitting: the optimisers against scipy and a numpy Adam (references by
//! `kernels-tests/oracle/make_fit_reference.py`), the fitting's costs against
//! the posteriors `bodygen run` wrote, the answers reader's errors, and model
//! and parameter recovery on synthetic observers (small scale: the 36
//! stimuli of `kernels-tests/data/fit/results`, made by `make-results.sh`).

use bodygen::adam::Adam;
use bodygen::experiment::run::{read_settings, read_trials};
use bodygen::fit::analysis::{FitOptions, analyse};
use bodygen::fit::mle::{fit_continuous, nelder_mead, softmax};
use bodygen::fit::observers::{Mix, simulate};
use bodygen::fit::pointwise::{draws, pointwise};
use bodygen::fit::responses;
use bodygen::fit::stimuli::{Family, Stimuli};

mod support;
use support::{fit_data, one_condition, temp_dir};

fn rows(name: &str) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(fit_data(name)).expect("reference file");
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

fn num(s: &str) -> f64 {
    s.parse().expect("number")
}

#[test]
fn nelder_mead_finds_scipys_minima() {
    let rosenbrock = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
    let quadratic = |x: &[f64]| {
        let (c, w) = ([0.5, -1.0, 2.0], [1.0, 3.0, 0.5]);
        (0..3).map(|i| w[i] * (x[i] - c[i]).powi(2)).sum::<f64>() + 0.5 * x[0] * x[1]
    };
    let beale = |x: &[f64]| {
        let (a, b) = (x[0], x[1]);
        (1.5 - a + a * b).powi(2)
            + (2.25 - a + a * b * b).powi(2)
            + (2.625 - a + a * b.powi(3)).powi(2)
    };
    for row in rows("nelder_mead.csv") {
        let (x, f) = match row[0].as_str() {
            "rosenbrock" => nelder_mead(
                rosenbrock,
                vec![vec![-1.2, 1.0], vec![-1.0, 1.0], vec![-1.2, 1.2]],
                1e-14,
                5000,
            ),
            "quadratic" => nelder_mead(
                quadratic,
                vec![
                    vec![0.0; 3],
                    vec![1.0, 0.0, 0.0],
                    vec![0.0, 1.0, 0.0],
                    vec![0.0, 0.0, 1.0],
                ],
                1e-14,
                5000,
            ),
            "beale" => nelder_mead(
                beale,
                vec![vec![1.0, 1.0], vec![1.5, 1.0], vec![1.0, 1.5]],
                1e-14,
                5000,
            ),
            other => panic!("unknown problem {other}"),
        }
        .expect("Nelder–Mead");
        for (i, xi) in x.iter().enumerate() {
            let want = num(&row[1 + i]);
            assert!(
                (xi - want).abs() < 1e-5,
                "{}: x{i} = {xi}, scipy {want}",
                row[0]
            );
        }
        let want = num(&row[4]);
        assert!((f - want).abs() < 1e-9, "{}: f = {f}, scipy {want}", row[0]);
    }
}

#[test]
fn adam_follows_the_reference_iterates() {
    let grad = |x: &[f64]| {
        [
            -2.0 * (1.0 - x[0]) - 400.0 * x[0] * (x[1] - x[0] * x[0]),
            200.0 * (x[1] - x[0] * x[0]),
        ]
    };
    let reference = rows("adam.csv");
    let mut x = [-1.2, 1.0];
    let mut adam = Adam::new(2, 0.01);
    for t in 1..=2000 {
        let g = grad(&x);
        adam.step(&mut x, &g, 0.0);
        if let Some(row) = reference.iter().find(|r| r[0] == t.to_string()) {
            for i in 0..2 {
                let want = num(&row[1 + i]);
                assert!(
                    (x[i] - want).abs() < 1e-9 * (1.0 + want.abs()),
                    "step {t}: x{i} = {}, reference {want}",
                    x[i]
                );
            }
        }
    }
}

#[test]
fn the_response_models_fit_matches_scipy() {
    let data_rows = rows("choice_data.csv");
    let costs: Vec<Vec<f64>> = data_rows
        .iter()
        .map(|r| r[..r.len() - 1].iter().map(|s| num(s)).collect())
        .collect();
    let answers: Vec<(&[f64], usize)> = costs
        .iter()
        .zip(&data_rows)
        .map(|(c, r)| (c.as_slice(), r[r.len() - 1].parse().expect("choice")))
        .collect();
    let (beta, lapse, ll) = fit_continuous(&answers);
    let want = &rows("choice_fit.csv")[0];
    let (b, e, l) = (num(&want[0]), num(&want[1]), num(&want[2]));
    assert!((beta - b).abs() < 0.01 * b, "β {beta}, scipy {b}");
    assert!((lapse - e).abs() < 0.005, "ε {lapse}, scipy {e}");
    assert!(
        (ll - l).abs() < 1e-4 * l.abs(),
        "log-likelihood {ll}, scipy {l}"
    );
}

fn fixture() -> Stimuli {
    Stimuli::load(&fit_data("results")).expect("the fitting fixture (make-results.sh)")
}

#[test]
fn the_costs_reproduce_the_posteriors_the_run_wrote() {
    let dir = fit_data("results");
    let settings = read_settings(&dir).expect("run.json");
    let trials = read_trials(&dir, &settings).expect("trials");
    let stimuli = Stimuli::new(&settings, &trials).expect("stimuli");
    let m = &settings.experiment.models;
    let mut checked = 0;
    for (r, s) in trials.iter().zip(&stimuli.stimuli) {
        for p in &r.posteriors {
            let k = stimuli.stop_index(p.stop).expect("stop");
            let (family, grid, beta) = match p.model.as_str() {
                "distance" => (Family::Distance, 0, m.distance_theta),
                "linh" => (Family::LinH, m.linh_shifts, m.linh_beta),
                "paramh" => (Family::ParamH, m.paramh_shifts, m.paramh_beta),
                other => {
                    let q: usize = other.trim_start_matches("bodygen-q").parse().expect("q");
                    let g = stimuli
                        .grid(Family::BodyGen)
                        .iter()
                        .position(|&x| x == q)
                        .expect("q on the grid");
                    (Family::BodyGen, g, m.bodygen_beta3)
                }
            };
            let ours = softmax(s.costs(family, grid, k), beta);
            for (a, b) in ours.iter().zip(&p.probabilities) {
                assert!(
                    (a - b).abs() < 1e-9,
                    "{} {} at {}: {a} vs {b}",
                    r.trial,
                    p.model,
                    p.stop
                );
            }
            checked += 1;
        }
    }
    // 36 trials × 5 stops × (3 heuristics + BodyGen at 2 window lengths).
    assert_eq!(checked, 36 * 5 * 5);
}

#[test]
fn bad_answers_are_reported_by_line_all_at_once() {
    let stimuli = fixture();
    let dir = temp_dir("fit-answers");
    let path = dir.join("responses.csv");
    let text = "subject,experiment,condition,actor,target,stop,response
s1,fit-fixture,standing,male,3,0.5,3
s1,fit-fixture,sitting,male,3,0.5,3
s1,fit-fixture,standing,male,19,0.5,3
s1,fit-fixture,standing,male,4,0.45,3
s1,fit-fixture,standing,male,5,0.5,22
s1,exp9,standing,male,6,0.5,3
s1,fit-fixture,standing,male,3,0.8,3
s2,fit-fixture,standing,male,x,0.5,3
s2,fit-fixture,standing,male,3,0.5
";
    std::fs::write(&path, text).expect("write");
    let err = responses::read(&path, &stimuli)
        .expect_err("bad rows")
        .to_string();
    for (line, what) in [
        (3, "no condition/actor sitting/male"),
        (4, "target 19"),
        (5, "stop 0.45"),
        (6, "response 22 was not shown"),
        (7, "experiment \"exp9\""),
        (8, "already answered standing-male-t03 on line 2"),
        (9, "target \"x\""),
        (10, "6 values for 7 columns"),
    ] {
        assert!(
            err.lines()
                .any(|l| l.contains(&format!("{line}")) && l.contains(what)),
            "line {line} ({what}) not reported in:\n{err}"
        );
    }
    assert!(err.contains("8 bad row(s)"), "{err}");
    std::fs::write(&path, "subject,experiment,condition\n").expect("write");
    let err = responses::read(&path, &stimuli)
        .expect_err("bad header")
        .to_string();
    assert!(err.contains(":1:") && err.contains("header"), "{err}");
}

/// The fixture's run split in two, a condition a folder as runs made apart
/// would be, reads as the one run: the same stimuli in the same order, so
/// the same fit. A trial given twice, or a folder of other settings, is
/// refused and named.
#[test]
fn runs_of_one_experiment_made_apart_read_as_one() {
    let whole = fit_data("results");
    let settings = read_settings(&whole).expect("run.json");
    let dir = temp_dir("fit-apart");
    let part =
        |environment: &str| one_condition(&whole, &settings, environment, &dir.join(environment));
    let (standing, obstacle) = (part("standing"), part("obstacle"));
    let apart = Stimuli::load_all(&[&standing, &obstacle]).expect("two folders");
    assert_eq!(apart.stimuli.len(), 36);
    assert_eq!(format!("{:?}", apart), format!("{:?}", fixture()));

    let twice = Stimuli::load_all(&[&standing, &standing]).expect_err("one folder twice");
    assert!(
        twice
            .to_string()
            .contains("trial standing-male-t01 is in both"),
        "{twice}"
    );
    let mut reseeded = settings.clone();
    reseeded.experiment.models.bodygen_seed += 1;
    let other = one_condition(&whole, &reseeded, "obstacle", &dir.join("other"));
    let err = Stimuli::load_all(&[&standing, &other])
        .expect_err("another seed")
        .to_string();
    assert!(
        err.contains("other settings") && err.contains("bodygen_seed"),
        "{err}"
    );
}

/// Small-scale model recovery: 80 subjects of all four models answering the
/// 36 stimuli once each. The bench (`benches/fit.sh`) runs the full scale.
#[test]
fn synthetic_observers_are_recovered() {
    let stimuli = fixture();
    let mix = Mix::parse("bodygen:0.25,paramh:0.25,linh:0.25,distance:0.25").expect("mix");
    let (truth, answers) = simulate(&stimuli, 80, &mix, 11).expect("observers");
    let dir = temp_dir("fit-recovery");
    let path = dir.join("responses.csv");
    responses::write(&path, &answers).expect("write");
    let observed = responses::read(&path, &stimuli).expect("read back");
    assert_eq!(observed.observations.len(), 80 * 36);
    let report = analyse(
        &stimuli,
        &observed,
        Some(&truth),
        &FitOptions {
            bootstrap: 200,
            seed: 3,
        },
    )
    .expect("fit");
    let rec = report.recovery.as_ref().expect("recovery");
    let (by_test, by_aic) = rec.rates();
    eprintln!("recovery: {by_test:.3} by test log-likelihood, {by_aic:.3} by AIC");
    for p in &rec.parameters {
        eprintln!(
            "{}: {} subjects, r(β) {:.3}, r(ln β) {:.3}, r(ln β(α+1)) {:.3}, grid exact {:.2}",
            p.family.name(),
            p.subjects,
            p.beta_r,
            p.log_beta_r,
            p.log_scale_r,
            p.grid_exact
        );
    }
    assert!(
        by_aic >= 0.9,
        "best model by AIC is the generating one for {by_aic}"
    );
    assert!(
        by_test >= 0.85,
        "best model by test log-likelihood is the generating one for {by_test}"
    );
    for p in &rec.parameters {
        if p.family == Family::LinH {
            // LinH's windows overlap: their distances are nearly proportional,
            // so β1 trades off against α1 and only their product is well
            // identified from 36 answers (the full-scale bench does better).
            // Over the observers' seeds 11, 12, 16: r(β1) 0.87–0.97,
            // r(ln β1(α1+1)) 0.81–0.93.
            assert!(p.beta_r >= 0.75, "linh: r(β1) = {}", p.beta_r);
            assert!(
                p.log_scale_r >= 0.8,
                "linh: r(ln β1(α1+1)) = {}",
                p.log_scale_r
            );
        } else {
            // 20 subjects per model (with 10, r over the observers' seeds
            // 11–16 ranged 0.82–0.96 for BodyGen and 0.28–0.94 for Distance).
            // With 20, over seeds 11, 12, 16: BodyGen 0.85–0.96, ParamH
            // 0.88–0.91, Distance 0.83–0.90.
            assert!(p.beta_r >= 0.8, "{}: r(β) = {}", p.family.name(), p.beta_r);
        }
    }
    // The intervals hold their means, and every cell of the comparison is there.
    assert_eq!(report.cells.len(), 2 * 5 * 4);
    for c in &report.cells {
        assert!(c.low <= c.mean && c.mean <= c.high, "{c:?}");
    }
}

/// Every answer's log-likelihood sums to the fits' totals: per subject and
/// model, the held-out answers to its test log-likelihood and the others
/// to its training fit's; the bootstrap draws are reproducible from their
/// seed, finite, and each a probability's log.
#[test]
fn pointwise_log_likelihoods_sum_to_the_fits() {
    let stimuli = fixture();
    let mix = Mix::parse("bodygen:0.5,distance:0.5").expect("mix");
    let (_, answers) = simulate(&stimuli, 6, &mix, 5).expect("observers");
    let dir = temp_dir("fit-pointwise");
    let path = dir.join("responses.csv");
    responses::write(&path, &answers).expect("write");
    let observed = responses::read(&path, &stimuli).expect("read back");
    let options = FitOptions {
        bootstrap: 20,
        seed: 1,
    };
    let report = analyse(&stimuli, &observed, None, &options).expect("fit");
    let rows = pointwise(&stimuli, &observed, &report).expect("pointwise");
    assert_eq!(
        rows.len(),
        observed.observations.len() * report.families.len()
    );
    for s in &report.subjects {
        let subject = observed
            .subjects
            .iter()
            .position(|x| *x == s.subject)
            .expect("a fitted subject answered");
        let sum = |held_out: bool| -> f64 {
            rows.iter()
                .filter(|r| {
                    r.family == s.all.family
                        && r.held_out == held_out
                        && observed.observations[r.answer].subject == subject
                })
                .map(|r| r.log_likelihood)
                .sum()
        };
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
        assert!(
            close(sum(true), s.test_log_likelihood),
            "{}: {} vs {}",
            s.subject,
            sum(true),
            s.test_log_likelihood
        );
        assert!(
            close(sum(false), s.train.log_likelihood),
            "{}: {} vs {}",
            s.subject,
            sum(false),
            s.train.log_likelihood
        );
    }
    let a = draws(&stimuli, &observed, &report, 4, 9).expect("draws");
    assert_eq!(a, draws(&stimuli, &observed, &report, 4, 9).expect("again"));
    assert_ne!(
        a,
        draws(&stimuli, &observed, &report, 4, 10).expect("another seed")
    );
    for d in &a {
        assert_eq!(d.log_likelihood.len(), 4);
        assert_eq!(d.beta[0].len(), observed.subjects.len());
        for ll in &d.log_likelihood {
            assert_eq!(ll.len(), observed.observations.len());
            assert!(ll.iter().all(|x| x.is_finite() && *x <= 0.0));
        }
    }
    assert!(
        draws(&stimuli, &observed, &report, 1, 9).is_err(),
        "one draw is no posterior"
    );
}
