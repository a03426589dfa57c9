//! The models at their cross-validated temperatures
//! ([`crate::experiment::calibration`]): `calibrated.csv` (per condition ×
//! stop × model, the tempered mean P(true target) and mean ln P(true
//! target), beside the model's temperature fitted on every trial),
//! `calibrated-versus.csv` (BodyGen against each heuristic by both
//! measures, paired) and one line per condition: where BodyGen leads every
//! heuristic.

use std::fmt::Write as _;

use serde::Serialize;

use super::table::{fixed6, shortest, to_csv};
use crate::error::Error;
use crate::experiment::calibration::Calibration;

/// A row of `calibrated.csv`.
#[derive(Default, Serialize)]
struct ScoreLine<'a> {
    environment: &'a str,
    #[serde(serialize_with = "shortest")]
    stop: f64,
    model: &'a str,
    #[serde(serialize_with = "fixed6")]
    temperature: f64,
    trials: usize,
    #[serde(serialize_with = "fixed6")]
    mean_p_correct: f64,
    #[serde(serialize_with = "fixed6")]
    mean_log_p_correct: f64,
}

/// A row of `calibrated-versus.csv`.
#[derive(Default, Serialize)]
struct VersusLine<'a> {
    environment: &'a str,
    #[serde(serialize_with = "shortest")]
    stop: f64,
    model: &'a str,
    against: &'a str,
    trials: usize,
    #[serde(serialize_with = "fixed6")]
    mean_p_difference: f64,
    #[serde(serialize_with = "fixed6")]
    p_low: f64,
    #[serde(serialize_with = "fixed6")]
    p_high: f64,
    p_verdict: &'a str,
    #[serde(serialize_with = "fixed6")]
    mean_log_p_difference: f64,
    #[serde(serialize_with = "fixed6")]
    log_p_low: f64,
    #[serde(serialize_with = "fixed6")]
    log_p_high: f64,
    log_p_verdict: &'a str,
}

/// `calibrated.csv`.
pub fn scores_csv(c: &Calibration) -> Result<String, Error> {
    let temperature = |model: &str| {
        c.temperatures
            .iter()
            .find(|t| t.model == model)
            .map_or(f64::NAN, |t| t.all)
    };
    let lines: Vec<ScoreLine> = c
        .scores
        .iter()
        .map(|s| ScoreLine {
            environment: &s.environment,
            stop: s.stop,
            model: &s.model,
            temperature: temperature(&s.model),
            trials: s.trials,
            mean_p_correct: s.mean_p_correct,
            mean_log_p_correct: s.mean_log_p_correct,
        })
        .collect();
    to_csv(&lines)
}

/// `calibrated-versus.csv`.
pub fn versus_csv(c: &Calibration) -> Result<String, Error> {
    let lines: Vec<VersusLine> = c
        .margins
        .iter()
        .map(|c| (&c.margin, c))
        .map(|(m, c)| VersusLine {
            environment: &m.environment,
            stop: m.stop,
            model: &m.model,
            against: &m.against,
            trials: m.trials,
            mean_p_difference: m.p_correct.mean,
            p_low: m.p_correct.low,
            p_high: m.p_correct.high,
            p_verdict: m.verdict(),
            mean_log_p_difference: c.log_p_correct.mean,
            log_p_low: c.log_p_correct.low,
            log_p_high: c.log_p_correct.high,
            log_p_verdict: c.log_p_verdict(),
        })
        .collect();
    to_csv(&lines)
}

/// One line of temperatures, then per condition and BodyGen model the stops
/// where it leads every heuristic by P(true target) and by ln P(true target).
pub fn describe(c: &Calibration) -> String {
    let mut out = String::new();
    let temperatures: Vec<String> = c
        .temperatures
        .iter()
        .map(|t| format!("{} ×{:.3}", t.model, t.all))
        .collect();
    let _ = writeln!(out, "temperatures: {}", temperatures.join(", "));
    let mut keys: Vec<(&str, &str)> = Vec::new();
    for m in c.margins.iter().map(|m| &m.margin) {
        if !keys.contains(&(m.environment.as_str(), m.model.as_str())) {
            keys.push((&m.environment, &m.model));
        }
    }
    for (env, model) in keys {
        let here: Vec<_> = c
            .margins
            .iter()
            .filter(|m| m.margin.environment == env && m.margin.model == model)
            .collect();
        let mut stops: Vec<f64> = Vec::new();
        for m in &here {
            if !stops.contains(&m.margin.stop) {
                stops.push(m.margin.stop);
            }
        }
        let leads =
            |verdict: fn(&crate::experiment::calibration::CalibratedMargin) -> &'static str| {
                let list: Vec<String> = stops
                    .iter()
                    .filter(|&&s| {
                        here.iter()
                            .filter(|m| m.margin.stop == s)
                            .all(|m| verdict(m) == "ahead")
                    })
                    .map(|s| format!("{:.0}%", s * 100.0))
                    .collect();
                if list.is_empty() {
                    "none".to_string()
                } else {
                    list.join(", ")
                }
            };
        let _ = writeln!(
            out,
            "{env} {model} ahead of every heuristic at: {} by P(true), {} by ln P(true)",
            leads(|m| m.margin.verdict()),
            leads(|m| m.log_p_verdict()),
        );
    }
    out
}
