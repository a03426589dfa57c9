//! `mjcf::write`: every composed scene written as MJCF and read back by the
//! loader is the same model (frames, mass properties, joints, geoms, sites,
//! motors, options, contact pairs) and steps the same trajectory. MuJoCo's
//! side (it loads the file and follows the same trajectory while nothing
//! touches) is `benches/compare_mujoco.py --scene`.

use bodygen::dynamics::{Data, step};
use bodygen::mjcf;
use bodygen::model::Model;
use bodygen::scene::Scene;

fn close(what: &str, a: f64, b: f64) {
    assert!(
        (a - b).abs() <= 1e-12 * (1.0 + a.abs()),
        "{what}: {a} vs {b}"
    );
}

fn same_model(a: &Model, b: &Model) {
    assert_eq!(a.bodies.len(), b.bodies.len());
    for (x, y) in a.bodies.iter().zip(&b.bodies) {
        assert_eq!(
            (&x.name, x.parent, &x.joints),
            (&y.name, y.parent, &y.joints)
        );
        assert!(x.pos.abs_diff_eq(y.pos, 1e-12), "{}: pos", x.name);
        assert!(
            x.quat.abs_diff_eq(y.quat, 1e-12) || x.quat.abs_diff_eq(-y.quat, 1e-12),
            "{}: quat",
            x.name
        );
        close(&format!("{}: mass", x.name), x.mass, y.mass);
        assert!(x.com.abs_diff_eq(y.com, 1e-12), "{}: com", x.name);
        assert!(
            x.inertia.abs_diff_eq(y.inertia, 1e-12),
            "{}: inertia {} vs {}",
            x.name,
            x.inertia,
            y.inertia
        );
    }
    assert_eq!(a.joints, b.joints);
    assert_eq!(a.actuators, b.actuators);
    assert_eq!(a.options, b.options);
    assert_eq!(a.contact_pairs, b.contact_pairs);
    assert_eq!(a.sites.len(), b.sites.len());
    for (x, y) in a.sites.iter().zip(&b.sites) {
        assert_eq!((&x.name, x.body), (&y.name, y.body));
        assert!(x.pos.abs_diff_eq(y.pos, 1e-12), "site {}", x.name);
    }
    assert_eq!(a.geoms.len(), b.geoms.len());
    for (x, y) in a.geoms.iter().zip(&b.geoms) {
        assert_eq!(
            (&x.name, x.body, x.shape, x.rgba),
            (&y.name, y.body, y.shape, y.rgba)
        );
        assert!(x.pos.abs_diff_eq(y.pos, 1e-12), "geom {}", x.name);
        assert!(
            x.quat.abs_diff_eq(y.quat, 1e-12) || x.quat.abs_diff_eq(-y.quat, 1e-12),
            "geom {}",
            x.name
        );
    }
}

#[test]
fn every_scene_reads_back_as_the_same_model_and_trajectory() {
    for env in ["standing", "sitting", "obstacle"] {
        for actor in ["male", "female"] {
            let scene = Scene::load(env, actor).expect("scene");
            let (text, notes) = mjcf::write::to_mjcf(&scene.model);
            let back = mjcf::load_str(&text, std::path::Path::new("written.xml"))
                .unwrap_or_else(|e| panic!("{env}/{actor}: {e}\n{text}"));
            eprintln!("{env}/{actor}: {} notes: {notes:?}", notes.len());
            same_model(&scene.model, &back);
            let (mut d, mut e) = (Data::new(&scene.model), Data::new(&back));
            for t in 0..300 {
                for (a, ctrl) in d.ctrl.iter_mut().enumerate() {
                    *ctrl = 0.8 * ((t * 7 + a * 13) as f64 * 0.05).sin();
                }
                e.ctrl.clone_from(&d.ctrl);
                step(&scene.model, &mut d).expect("step");
                step(&back, &mut e).expect("step");
            }
            for (j, (x, y)) in d.qpos.iter().zip(&e.qpos).enumerate() {
                assert!(
                    (x - y).abs() <= 1e-9,
                    "{env}/{actor}: qpos[{j}] {x} vs {y} after 300 steps"
                );
            }
        }
    }
}

#[test]
fn names_and_numbers_are_written_safely() {
    let mut scene = Scene::load("standing", "male").expect("scene").model;
    scene.name = "a \"quoted\" <model> & more".into();
    scene.bodies[1].mass *= 1.0 + 1e-15;
    scene.joints[0].damping = 1.5e-17;
    let (text, _) = mjcf::write::to_mjcf(&scene);
    assert!(text.contains("model=\"a &quot;quoted&quot; &lt;model&gt; &amp; more\""));
    assert!(
        text.contains("damping=\"1.5e-17\""),
        "tiny numbers with an exponent"
    );
    let back = mjcf::load_str(&text, std::path::Path::new("written.xml")).expect("reads back");
    assert_eq!(back.name, scene.name);
    assert_eq!(
        back.bodies[1].mass, scene.bodies[1].mass,
        "every digit kept"
    );
    assert_eq!(back.joints[0].damping, 1.5e-17);
}
