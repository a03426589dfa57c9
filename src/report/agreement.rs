//! `bodygen agreement`'s table (`agreement.csv`: one row per condition ×
//! stop × model) and its summary, one line per condition and model: the
//! least agreement over the stops.

use std::fmt::Write as _;

use serde::Serialize;

use super::table::{fixed4, shortest, to_csv};
use crate::error::Error;
use crate::experiment::agreement::Agreement;

/// A row of `agreement.csv`.
#[derive(Default, Serialize)]
struct AgreementLine<'a> {
    environment: &'a str,
    #[serde(serialize_with = "shortest")]
    stop: f64,
    model: &'a str,
    trials: usize,
    #[serde(serialize_with = "fixed4")]
    same_argmax: f64,
    #[serde(serialize_with = "fixed4")]
    log_posterior_r: f64,
    #[serde(serialize_with = "fixed4")]
    mean_total_variation: f64,
}

/// `agreement.csv`.
pub fn csv(rows: &[Agreement]) -> Result<String, Error> {
    let lines: Vec<AgreementLine> = rows
        .iter()
        .map(|r| AgreementLine {
            environment: &r.environment,
            stop: r.stop,
            model: &r.model,
            trials: r.trials,
            same_argmax: r.same_argmax,
            log_posterior_r: r.log_posterior_r,
            mean_total_variation: r.mean_total_variation,
        })
        .collect();
    to_csv(&lines)
}

/// Per condition and model, one line: the same most probable target at each
/// stop (share of trials), and the least r of the log-posteriors.
pub fn describe(rows: &[Agreement]) -> String {
    let mut keys: Vec<(&str, &str)> = Vec::new();
    for r in rows {
        if !keys.contains(&(r.environment.as_str(), r.model.as_str())) {
            keys.push((&r.environment, &r.model));
        }
    }
    let mut out = String::new();
    for (env, model) in keys {
        let here: Vec<&Agreement> = rows
            .iter()
            .filter(|r| r.environment == env && r.model == model)
            .collect();
        let same: Vec<String> = here
            .iter()
            .map(|r| format!("{:.0}% {:.0}%", r.stop * 100.0, r.same_argmax * 100.0))
            .collect();
        let least_r = here
            .iter()
            .map(|r| r.log_posterior_r)
            .fold(f64::INFINITY, f64::min);
        let _ = writeln!(
            out,
            "{env} {model}: same top target at {}; r(log P) ≥ {least_r:.3} ({} trials)",
            same.join(", "),
            here.first().map_or(0, |r| r.trials)
        );
    }
    out
}
