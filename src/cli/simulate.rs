//! `bodygen simulate`: an MJCF model stepped with given controls on the f64
//! CPU reference, its trajectory written as it goes, so that a divergence
//! leaves the rows before it to look at.

use std::path::PathBuf;

use clap::Args;

use crate::dynamics::{Data, step};
use crate::error::Error;
use crate::mjcf;
use crate::trajectory::{TrajectoryWriter, read_controls};

/// `bodygen simulate`'s flags.
#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// The MJCF model.
    #[arg(long)]
    model: PathBuf,
    /// Controls CSV: a header of actuator names, row k = controls during step k.
    #[arg(long)]
    ctrl: PathBuf,
    /// Trajectory CSV to write.
    #[arg(long)]
    out: PathBuf,
}

impl SimulateArgs {
    /// Steps `--model` with the rows of `--ctrl` and writes every state to `--out`.
    pub fn run(self) -> Result<(), Error> {
        let (model_path, ctrl, out) = (&self.model, &self.ctrl, &self.out);
        crate::io::refuse_inputs("--out", out, [model_path.as_path(), ctrl.as_path()])?;
        let model = mjcf::load(model_path)?;
        for w in &model.warnings {
            eprintln!("warning: {}: {w}", model_path.display());
        }
        let controls = read_controls(ctrl, &model)?;
        if !controls.missing.is_empty() {
            eprintln!(
                "note: {} has no column for {}; held at zero",
                ctrl.display(),
                controls.missing.join(", ")
            );
        }
        if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        }
        let file = std::fs::File::create(out).map_err(|e| Error::io(out, e))?;
        let csv_err = |e: csv::Error| Error::io(out, std::io::Error::other(e));
        let mut writer =
            TrajectoryWriter::new(std::io::BufWriter::new(file), &model).map_err(csv_err)?;
        let mut d = Data::new(&model);
        writer.row(&d).map_err(csv_err)?;
        for row in &controls.rows {
            d.ctrl.copy_from_slice(row);
            if let Err(e) = step(&model, &mut d) {
                writer.flush().map_err(|e| Error::io(out, e))?;
                return Err(Error::Model(format!(
                    "{e}; the {} rows before it are in {}",
                    d.steps + 1,
                    out.display()
                )));
            }
            writer.row(&d).map_err(csv_err)?;
        }
        writer.flush().map_err(|e| Error::io(out, e))?;
        eprintln!(
            "wrote {} ({} steps of {} s)",
            out.display(),
            controls.rows.len(),
            model.options.timestep
        );
        Ok(())
    }
}
