//! `bodygen demo`: every built-in actor in every built-in environment, drawn
//! and simulated for one second with a scripted forward reach of the right
//! arm, reported as a table (and the pictures) in the output folder.

use std::fmt::Write as _;
use std::path::Path;

use crate::dynamics::{Data, step};
use crate::error::Error;
use crate::report::scene_view::scene_svg;
use crate::scene::{ACTORS, ENVIRONMENTS, Scene};

/// Controls of the scripted reach: raise the right arm forward, extend the elbow, lean a little.
const REACH: [(&str, f64); 4] = [
    ("shoulder_flex_r", 0.2),
    ("elbow_r", 0.1),
    ("torso_lean_forward", 0.3),
    ("shoulder_abduct_r", 0.05),
];

/// Runs the demo into `out`.
pub fn run(out: &Path) -> Result<(), Error> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let mut table = String::from(
        "| environment | actor | dof | mass kg | right wrist start (m) | after 1 s (m) | peak contact N |\n|---|---|---|---|---|---|---|\n",
    );
    for (env, _) in ENVIRONMENTS {
        for (actor, _) in ACTORS {
            let scene = Scene::load(env, actor)?;
            let model = &scene.model;
            let mut d = Data::new(model);
            let svg_path = out.join(format!("{env}-{actor}.svg"));
            super::write_file(&svg_path, scene_svg(&scene, &d).as_bytes())?;
            let wrist = model
                .site_id("wrist_r")
                .ok_or_else(|| Error::Model(format!("{actor} has no site wrist_r")))?;
            let start = d.site_xpos[wrist];
            for (name, u) in REACH {
                if let Some(a) = model.actuator_id(name) {
                    d.ctrl[a] = u;
                }
            }
            let steps = (1.0 / model.options.timestep).round() as usize;
            let mut peak: f64 = 0.0;
            for _ in 0..steps {
                step(model, &mut d)?;
                peak = peak.max(d.contact_force());
            }
            let end = d.site_xpos[wrist];
            super::write_file(
                &out.join(format!("{env}-{actor}-reach.svg")),
                scene_svg(&scene, &d).as_bytes(),
            )?;
            let _ = writeln!(
                table,
                "| {env} | {actor} | {} | {:.1} | ({:.2}, {:.2}, {:.2}) | ({:.2}, {:.2}, {:.2}) | {:.1} |",
                model.nv(),
                model.total_mass(),
                start.x,
                start.y,
                start.z,
                end.x,
                end.y,
                end.z,
                peak
            );
        }
    }
    super::write_file(&out.join("report.md"), table.as_bytes())?;
    print!("{table}");
    eprintln!(
        "wrote {}/report.md and the scene pictures beside it",
        out.display()
    );
    Ok(())
}
