//! The CPU reference dynamics against MuJoCo 4.0.1: the same MJCF and controls
//! must give MuJoCo's trajectory (contacts disabled, no limit reached) within
//! 1e-6 in qpos and qvel over one second at the model's timestep.
//!
//! The references were written by `kernels-tests/oracle/make_mujoco_reference.py`.

use std::path::Path;

use bodygen::dynamics::{Data, step};
use bodygen::mjcf;
use bodygen::trajectory::{TrajectoryWriter, read_controls};

mod support;
use support::root;

const TOLERANCE: f64 = 1e-6;

struct Reference {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

fn read_reference(path: &Path) -> Reference {
    let mut rdr =
        csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header = rdr
        .headers()
        .expect("header")
        .iter()
        .map(str::to_string)
        .collect();
    let rows = rdr
        .records()
        .map(|r| {
            r.expect("row")
                .iter()
                .map(|x| x.parse::<f64>().expect("number"))
                .collect()
        })
        .collect();
    Reference { header, rows }
}

fn check(name: &str, model_path: &str) {
    let model_path = root().join(model_path);
    let mut model = mjcf::load(&model_path).unwrap_or_else(|e| panic!("{e}"));
    model.options.contact = false;
    let oracle = root().join("kernels-tests/oracle");
    let controls =
        read_controls(&oracle.join(format!("{name}.ctrl.csv")), &model).expect("controls");
    assert!(
        controls.missing.is_empty(),
        "{name}: controls for every actuator"
    );
    let reference = read_reference(&oracle.join(format!("{name}.traj.csv")));

    // Same header: joints and sites in MuJoCo's order.
    let mut header = Vec::new();
    TrajectoryWriter::new(&mut header, &model)
        .expect("header")
        .flush()
        .expect("flush");
    let header = String::from_utf8(header).expect("utf8");
    assert_eq!(
        header.trim().split(',').collect::<Vec<_>>(),
        reference.header,
        "{name}: column order"
    );

    let nv = model.nv();
    let mut d = Data::new(&model);
    let mut worst = (0.0f64, 0usize, 0usize);
    for (k, row) in reference.rows.iter().enumerate() {
        if k > 0 {
            d.ctrl.copy_from_slice(&controls.rows[k - 1]);
            step(&model, &mut d).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
        let ours: Vec<f64> = d.qpos.iter().chain(&d.qvel).copied().collect();
        for (i, (a, b)) in ours.iter().zip(&row[2..2 + 2 * nv]).enumerate() {
            let err = (a - b).abs();
            if err > worst.0 {
                worst = (err, k, i);
            }
        }
        for (s, p) in d.site_xpos.iter().enumerate() {
            let r = &row[2 + 2 * nv + 3 * s..2 + 2 * nv + 3 * s + 3];
            let err = (p.x - r[0])
                .abs()
                .max((p.y - r[1]).abs())
                .max((p.z - r[2]).abs());
            assert!(
                err < TOLERANCE,
                "{name}: site {} off by {err:e} at step {k}",
                model.sites[s].name
            );
        }
    }
    let (err, k, i) = worst;
    let column = &reference.header[2 + i];
    eprintln!(
        "{name}: worst |Δ| = {err:.2e} ({column} at step {k} of {})",
        reference.rows.len() - 1
    );
    assert!(
        err < TOLERANCE,
        "{name}: {column} differs from MuJoCo by {err:e} at step {k}"
    );
    assert_eq!(reference.rows.len(), controls.rows.len() + 1);
}

#[test]
fn chain_with_damping_springs_armature_and_clamps_matches_mujoco() {
    check("chain", "kernels-tests/models/chain.xml");
}

#[test]
fn orientation_forms_and_offset_anchors_match_mujoco() {
    check("frames", "kernels-tests/models/frames.xml");
}

#[test]
fn male_actor_matches_mujoco() {
    check("male", "scenes/actors/male.xml");
}

#[test]
fn female_actor_matches_mujoco() {
    check("female", "scenes/actors/female.xml");
}

#[test]
fn option_flags_slide_ref_and_gear_forms_match_mujoco() {
    check("flags", "kernels-tests/models/flags.xml");
}
