//! `bodygen agreement`: how two runs of one experiment that differ only in
//! BodyGen's planner seed agree, per condition × stop × model.

use std::path::PathBuf;

use clap::Args;

use crate::error::Error;
use crate::experiment::agreement::{agreement, shared_seeds};
use crate::io::write_file;
use crate::report::agreement::{csv, describe};

/// `bodygen agreement`'s flags.
#[derive(Args, Debug)]
pub struct AgreementArgs {
    /// The first run's results folder.
    first: PathBuf,
    /// The second run's results folder (the same experiment and models, another `bodygen_seed`).
    second: PathBuf,
    /// The table to write (one row per condition × stop × model).
    #[arg(long)]
    out: PathBuf,
}

impl AgreementArgs {
    /// Compares the runs, writes the table, and says one line per condition and model.
    pub fn run(self) -> Result<(), Error> {
        crate::io::refuse_inside(
            "--out",
            &self.out,
            [self.first.as_path(), self.second.as_path()],
        )?;
        let (rows, unmatched) = agreement(&self.first, &self.second)?;
        let shared = shared_seeds(&self.first, &self.second)?;
        if !shared.is_empty() {
            let list: Vec<String> = shared.iter().map(u32::to_string).collect();
            eprintln!(
                "note: both runs drew from BodyGen seed(s) {}: BodyGen's agreement is partly a draw's with itself",
                list.join(", ")
            );
        }
        write_file(&self.out, csv(&rows)?.as_bytes())?;
        if unmatched > 0 {
            eprintln!("note: {unmatched} trial(s) finished in only one of the runs are left out");
        }
        eprint!("{}", describe(&rows));
        eprintln!("wrote {} ({} rows)", self.out.display(), rows.len());
        Ok(())
    }
}
