//! `bodygen scene`: a scene's top and side views, to check its layout before
//! planning in it, and the composed scene as MJCF, for MuJoCo.

use std::path::PathBuf;

use clap::Args;

use crate::dynamics::Data;
use crate::error::Error;
use crate::io::write_file;
use crate::report::scene_view::scene_svg;
use crate::scene::Scene;

/// `bodygen scene`'s flags.
#[derive(Args, Debug)]
#[command(group(clap::ArgGroup::new("output").required(true).multiple(true).args(["out", "mjcf"])))]
pub struct SceneArgs {
    /// Environment: standing, sitting, obstacle, or an MJCF path.
    #[arg(long, default_value = "standing")]
    scene: String,
    /// Actor: male, female, or an MJCF path.
    #[arg(long, default_value = "male")]
    actor: String,
    /// Where to write the SVG.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Where to write the composed scene (the actor placed in the environment) as MJCF.
    #[arg(long)]
    mjcf: Option<PathBuf>,
}

impl SceneArgs {
    /// Draws the scene in its start pose to `--out`, and writes it to `--mjcf`.
    pub fn run(self) -> Result<(), Error> {
        let scene = Scene::load(&self.scene, &self.actor)?;
        if let Some(out) = &self.out {
            let data = Data::new(&scene.model);
            write_file(out, scene_svg(&scene, &data).as_bytes())?;
            eprintln!(
                "wrote {} ({} in {})",
                out.display(),
                scene.actor,
                scene.environment
            );
        }
        if let Some(path) = &self.mjcf {
            let (text, notes) = crate::mjcf::write::to_mjcf(&scene.model);
            write_file(path, text.as_bytes())?;
            eprintln!(
                "wrote {} ({} in {}: {} bodies, {} joints, {} contact pairs)",
                path.display(),
                scene.actor,
                scene.environment,
                scene.model.bodies.len() - 1,
                scene.model.nv(),
                scene.model.contact_pairs.len()
            );
            for note in notes {
                eprintln!("note: {note}");
            }
        }
        Ok(())
    }
}
