//! Penalty contacts in the built-in scenes: a wrist pressed onto the table by
//! the actor's strongest actuation stays at the surface, and an arm driven at
//! full torque toward the obstacle panel does not pass through it.

use bodygen::dynamics::{Data, forward, kinematics, step};
use bodygen::model::Model;
use bodygen::scene::Scene;
use glam::DVec3;

const TABLE_TOP: f64 = 0.75;

/// Sets named joints and recomputes the frames.
fn pose(model: &Model, d: &mut Data, joints: &[(&str, f64)]) {
    for (name, q) in joints {
        d.qpos[model
            .joint_id(name)
            .unwrap_or_else(|| panic!("no joint {name}"))] = *q;
    }
    kinematics(model, d);
}

/// Full actuation, each motor at the end of its range that moves `site`
/// along `direction` (the sign of the site Jacobian's projection, by finite
/// differences): the strongest push the actor can make that way.
fn full_push(model: &Model, d: &mut Data, site: usize, direction: DVec3) {
    let here = d.site_xpos[site];
    let mut probe = d.clone();
    for (a, act) in model.actuators.iter().enumerate() {
        let j = act.joint;
        probe.qpos.copy_from_slice(&d.qpos);
        probe.qpos[j] += 1e-6;
        kinematics(model, &mut probe);
        let gain = (probe.site_xpos[site] - here).dot(direction) * act.gear.signum();
        let (lo, hi) = act.ctrlrange.unwrap_or((-1.0, 1.0));
        d.ctrl[a] = if gain > 0.0 {
            hi
        } else if gain < 0.0 {
            lo
        } else {
            0.0
        };
    }
}

#[test]
fn wrist_pressed_onto_the_table_stays_within_a_centimetre_of_the_surface() {
    for actor in ["male", "female"] {
        let scene = Scene::load("standing", actor).expect("scene");
        let model = &scene.model;
        let wrist = model.site_id("wrist_r").expect("wrist");
        let mut d = Data::new(model);
        // Close to the table, leaning over it, the right hand above the near targets.
        // (Closer than platform_y = 0.28 and the legs would touch the table's edge.)
        pose(
            model,
            &mut d,
            &[
                ("platform_y", 0.28),
                ("torso_lean_forward", 0.45),
                ("shoulder_flex_r", 1.1),
            ],
        );
        forward(model, &mut d);
        assert!(
            d.contacts.is_empty(),
            "{actor}: nothing touches at the start"
        );
        let start = d.site_xpos[wrist];
        assert!(
            start.z > TABLE_TOP && start.y > -0.25,
            "{actor}: the wrist starts above the table: {start}"
        );
        let mut lowest = f64::INFINITY;
        let mut deepest: f64 = 0.0;
        let mut force_at_end = 0.0;
        for k in 0..1500 {
            // Down with everything, while holding the hand over its start
            // (the contact is frictionless: nothing else stops it sliding).
            let drift = d.site_xpos[wrist] - start;
            let toward = (-DVec3::Z - 10.0 * DVec3::new(drift.x, drift.y, 0.0)).normalize();
            full_push(model, &mut d, wrist, toward);
            step(model, &mut d).expect("step");
            lowest = lowest.min(d.site_xpos[wrist].z);
            deepest = d.contacts.iter().map(|c| c.depth).fold(deepest, f64::max);
            if k == 1499 {
                force_at_end = d.contact_force();
            }
        }
        eprintln!(
            "{actor}: wrist lowest at z = {lowest:.4} m, deepest overlap {deepest:.4} m, final force {force_at_end:.0} N"
        );
        assert!(
            force_at_end > 50.0,
            "{actor}: the hand ends pressed on the table ({force_at_end} N)"
        );
        assert!(
            lowest > TABLE_TOP - 0.01,
            "{actor}: the wrist sank to {lowest} m"
        );
        assert!(
            deepest < 0.01,
            "{actor}: a geom sank {deepest} m into the table"
        );
    }
}

#[test]
fn arm_driven_at_full_torque_toward_the_panel_does_not_pass_through_it() {
    const PANEL_Y: f64 = 0.1;
    const PANEL_TOP: f64 = 0.95;
    // Leaning so that the hand is in front of the panel, below its top, clear of the table.
    for (actor, lean) in [("male", 0.45), ("female", 0.35)] {
        let scene = Scene::load("obstacle", actor).expect("scene");
        let model = &scene.model;
        let wrist = model.site_id("wrist_r").expect("wrist");
        let hand = model
            .geoms
            .iter()
            .position(|g| g.name == "hand_r")
            .expect("hand");
        let mut d = Data::new(model);
        pose(
            model,
            &mut d,
            &[
                ("platform_y", 0.1),
                ("torso_lean_forward", lean),
                ("shoulder_flex_r", 1.0),
            ],
        );
        forward(model, &mut d);
        let touching: Vec<&str> = d
            .contacts
            .iter()
            .map(|c| model.geoms[c.geom].name.as_str())
            .collect();
        assert!(
            touching.is_empty(),
            "{actor}: nothing touches at the start, but {touching:?} do"
        );
        let start = d.site_xpos[wrist];
        assert!(
            start.y < PANEL_Y && start.z < PANEL_TOP,
            "{actor}: the wrist starts in front of the panel: {start}"
        );
        let mut peak: f64 = 0.0;
        let tracked = |d: &Data| [d.site_xpos[wrist], d.geom_xpos[hand]];
        let mut before = tracked(&d);
        let mut crossed_over = 0;
        for _ in 0..1500 {
            // Straight through the panel, towards a point behind it at the wrist's height.
            let goal = DVec3::new(start.x, 0.5, start.z);
            let toward = (goal - d.site_xpos[wrist]).normalize();
            full_push(model, &mut d, wrist, toward);
            step(model, &mut d).expect("step");
            peak = peak.max(d.contact_force());
            // Wherever the wrist or the hand's centre crosses the panel's plane,
            // it must be above the panel (it may go over, never through).
            let now = tracked(&d);
            for (a, b) in before.iter().zip(&now) {
                if (a.y - PANEL_Y) * (b.y - PANEL_Y) < 0.0 {
                    let z = a.z + (b.z - a.z) * (PANEL_Y - a.y) / (b.y - a.y);
                    assert!(
                        z > PANEL_TOP,
                        "{actor}: crossed the panel's plane at z = {z} m, below its top"
                    );
                    crossed_over += 1;
                }
            }
            before = now;
        }
        eprintln!("{actor}: went over the panel {crossed_over} time(s)");
        eprintln!(
            "{actor}: peak contact force {peak:.0} N, wrist ends at {}",
            d.site_xpos[wrist]
        );
        assert!(peak > 20.0, "{actor}: the arm reached the panel ({peak} N)");
    }
}
