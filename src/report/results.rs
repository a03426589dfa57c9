//! The tables and figures of a results folder (`bodygen run`, `merge`):
//! `evidence.csv` and `posteriors.csv` over every finished trial, in the
//! experiment's trial order (so a merged set of shards writes what one
//! unsharded run writes), then the summaries ([`super::summary`]).

use std::fmt::Write as _;
use std::path::Path;

use crate::error::Error;
use crate::experiment::run::{RunSettings, read_trials};
use crate::experiment::scores::Step;
use crate::io::write_file;

/// Writes the tables and figures of every finished trial in `out`; returns
/// the steps between stops ([`crate::experiment::scores::steps`]).
pub fn write_tables(out: &Path, settings: &RunSettings) -> Result<Vec<Step>, Error> {
    let results = read_trials(out, settings)?;
    let mut ev =
        String::from("trial,environment,actor,target,q,window_start,goal,mean_dtw,sd_dtw\n");
    let mut post =
        String::from("trial,environment,actor,target,stop,frame,model,shown_target,probability\n");
    for r in &results {
        for e in &r.evidence {
            let _ = writeln!(
                ev,
                "{},{},{},{},{},{},{},{},{}",
                r.trial, r.environment, r.actor, r.target, e.q, e.start, e.goal, e.mean, e.sd
            );
        }
        for p in &r.posteriors {
            let frame = r
                .stops
                .iter()
                .find(|s| s.stop == p.stop)
                .map_or(0, |s| s.frame);
            for ((id, _), prob) in r.shown.iter().zip(&p.probabilities) {
                let _ = writeln!(
                    post,
                    "{},{},{},{},{},{frame},{},{id},{prob}",
                    r.trial, r.environment, r.actor, r.target, p.stop, p.model
                );
            }
        }
    }
    write_file(&out.join("evidence.csv"), ev.as_bytes())?;
    write_file(&out.join("posteriors.csv"), post.as_bytes())?;
    super::summary::write(out, &settings.experiment, &results)
}
