//! A [`Model`] written back as MJCF: what `bodygen scene --mjcf` writes, so
//! that a composed scene (the actor placed in its environment, which exists
//! only as a `Model`) can be loaded by MuJoCo and by this crate's own loader.
//!
//! Every number is written in full (Rust's shortest round-trip form), angles
//! in radians, each body's mass properties as an explicit `<inertial>` (so
//! neither loader derives them again from the geoms), and the penalty
//! parameters of bodygen's contacts and limits as the `<custom>` numerics
//! the loader reads (MuJoCo ignores them). Loading the file again gives the
//! same model (`kernels-tests/mjcf_write.rs`).
//!
//! Contacts: MuJoCo collides every pair of geoms whose masks match; bodygen
//! collides only sphere or capsule against box. Where the two would differ,
//! the writer gives the geoms of other shapes `contype="0"
//! conaffinity="0"` when no sphere–box or capsule–box pair needs their masks,
//! and says in its notes which pairs MuJoCo would still collide.

use std::fmt::Write as _;

use glam::{DQuat, DVec3};

use crate::model::{GeomShape, JointKind, Model};

/// A number in full (shortest round-trip digits; tiny and huge ones with an exponent).
fn num(x: f64) -> String {
    if x != 0.0 && !(1e-4..1e15).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn vec3(v: DVec3) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

/// MuJoCo's `w x y z`.
fn quat(q: DQuat) -> String {
    format!("{} {} {} {}", num(q.w), num(q.x), num(q.y), num(q.z))
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// ` name="…"`, or nothing for an unnamed element.
fn name_attr(name: &str) -> String {
    if name.is_empty() {
        String::new()
    } else {
        format!(" name=\"{}\"", escape(name))
    }
}

fn enable(on: bool) -> &'static str {
    if on { "enable" } else { "disable" }
}

/// `model` as MJCF text, and notes on where MuJoCo will not do as bodygen does.
pub fn to_mjcf(model: &Model) -> (String, Vec<String>) {
    let o = &model.options;
    let mut x = String::new();
    let mut notes = Vec::new();
    let _ = writeln!(x, "<mujoco model=\"{}\">", escape(&model.name));
    x.push_str("  <!-- written by bodygen scene (mjcf::write): every number in full, angles in radians -->\n");
    x.push_str("  <compiler angle=\"radian\" autolimits=\"true\"/>\n");
    let _ = writeln!(
        x,
        "  <option timestep=\"{}\" gravity=\"{}\" integrator=\"Euler\">",
        num(o.timestep),
        vec3(o.gravity)
    );
    let _ = writeln!(
        x,
        "    <flag contact=\"{}\" limit=\"{}\" gravity=\"{}\" eulerdamp=\"{}\"/>",
        enable(o.contact),
        enable(o.limit),
        enable(o.gravity_enabled),
        enable(o.euler_damp)
    );
    x.push_str("  </option>\n  <custom>\n");
    for (name, value) in [
        ("bodygen_contact_stiffness", o.contact_stiffness),
        ("bodygen_contact_damping", o.contact_damping),
        ("bodygen_limit_stiffness", o.limit_stiffness),
        ("bodygen_limit_damping", o.limit_damping),
    ] {
        let _ = writeln!(x, "    <numeric name=\"{name}\" data=\"{}\"/>", num(value));
    }
    x.push_str("  </custom>\n  <worldbody>\n");
    let masks = masks_for_mujoco(model, &mut notes);
    write_contents(model, 0, 2, &masks, &mut x);
    for b in 1..model.bodies.len() {
        if model.bodies[b].parent == 0 {
            write_body(model, b, 2, &masks, &mut x);
        }
    }
    x.push_str("  </worldbody>\n");
    if !model.actuators.is_empty() {
        x.push_str("  <actuator>\n");
        for a in &model.actuators {
            let mut line = format!(
                "    <motor{} joint=\"{}\" gear=\"{}\"",
                name_attr(&a.name),
                escape(&model.joints[a.joint].name),
                num(a.gear)
            );
            if let Some((lo, hi)) = a.ctrlrange {
                let _ = write!(line, " ctrlrange=\"{} {}\"", num(lo), num(hi));
            }
            if let Some((lo, hi)) = a.forcerange {
                let _ = write!(line, " forcerange=\"{} {}\"", num(lo), num(hi));
            }
            line.push_str("/>\n");
            x.push_str(&line);
        }
        x.push_str("  </actuator>\n");
    }
    x.push_str("</mujoco>\n");
    (x, notes)
}

/// Each geom's (contype, conaffinity) for MuJoCo: as in the model, except
/// that a geom in none of bodygen's contact pairs has both set to 0 (so
/// MuJoCo does not collide it either); the pairs MuJoCo would still collide
/// and bodygen does not are noted.
fn masks_for_mujoco(model: &Model, notes: &mut Vec<String>) -> Vec<(u32, u32)> {
    let in_pair: Vec<bool> = (0..model.geoms.len())
        .map(|g| model.contact_pairs.iter().any(|&(a, b)| a == g || b == g))
        .collect();
    let masks: Vec<(u32, u32)> = model
        .geoms
        .iter()
        .zip(&in_pair)
        .map(|(g, &used)| {
            if used {
                (g.contype, g.conaffinity)
            } else {
                (0, 0)
            }
        })
        .collect();
    let geoms = &model.geoms;
    for i in 0..geoms.len() {
        for j in i + 1..geoms.len() {
            let ((ta, aa), (tb, ab)) = (masks[i], masks[j]);
            let (ba, bb) = (geoms[i].body, geoms[j].body);
            let related = ba == bb
                || (model.bodies[ba].parent == bb && bb != 0)
                || (model.bodies[bb].parent == ba && ba != 0);
            let collides = ((ta & ab) != 0 || (tb & aa) != 0) && !related && !(ba == 0 && bb == 0);
            let ours = model
                .contact_pairs
                .iter()
                .any(|&(p, q)| (p, q) == (i, j) || (p, q) == (j, i));
            if collides && !ours {
                notes.push(format!(
                    "MuJoCo also collides {}–{} ({}–{}), which bodygen does not",
                    geoms[i].name,
                    geoms[j].name,
                    geoms[i].shape.type_name(),
                    geoms[j].shape.type_name()
                ));
            }
        }
    }
    masks
}

/// The geoms and sites of body `b`, at `depth`.
fn write_contents(model: &Model, b: usize, depth: usize, masks: &[(u32, u32)], x: &mut String) {
    let pad = "  ".repeat(depth);
    for (g, geom) in model.geoms.iter().enumerate().filter(|(_, g)| g.body == b) {
        let (kind, size) = match geom.shape {
            GeomShape::Sphere { radius } => ("sphere", num(radius)),
            GeomShape::Capsule {
                radius,
                half_length,
            } => ("capsule", format!("{} {}", num(radius), num(half_length))),
            GeomShape::Cylinder {
                radius,
                half_length,
            } => ("cylinder", format!("{} {}", num(radius), num(half_length))),
            GeomShape::Box { half_size } => ("box", vec3(half_size)),
        };
        let r = geom.rgba;
        let _ = writeln!(
            x,
            "{pad}<geom{} type=\"{kind}\" size=\"{size}\" pos=\"{}\" quat=\"{}\" contype=\"{}\" conaffinity=\"{}\" rgba=\"{} {} {} {}\"/>",
            name_attr(&geom.name),
            vec3(geom.pos),
            quat(geom.quat),
            masks[g].0,
            masks[g].1,
            r[0],
            r[1],
            r[2],
            r[3]
        );
    }
    for site in model.sites.iter().filter(|s| s.body == b) {
        let _ = writeln!(
            x,
            "{pad}<site{} pos=\"{}\" quat=\"{}\"/>",
            name_attr(&site.name),
            vec3(site.pos),
            quat(site.quat)
        );
    }
}

/// Body `b` and its subtree, at `depth`.
fn write_body(model: &Model, b: usize, depth: usize, masks: &[(u32, u32)], x: &mut String) {
    let pad = "  ".repeat(depth);
    let body = &model.bodies[b];
    let _ = writeln!(
        x,
        "{pad}<body{} pos=\"{}\" quat=\"{}\">",
        name_attr(&body.name),
        vec3(body.pos),
        quat(body.quat)
    );
    let inner = "  ".repeat(depth + 1);
    let i = body.inertia;
    let _ = writeln!(
        x,
        "{inner}<inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{} {} {} {} {} {}\"/>",
        vec3(body.com),
        num(body.mass),
        num(i.x_axis.x),
        num(i.y_axis.y),
        num(i.z_axis.z),
        num(i.y_axis.x),
        num(i.z_axis.x),
        num(i.z_axis.y)
    );
    for j in body.joints.clone() {
        let joint = &model.joints[j];
        let kind = match joint.kind {
            JointKind::Hinge => "hinge",
            JointKind::Slide => "slide",
        };
        let mut line = format!(
            "{inner}<joint{} type=\"{kind}\" pos=\"{}\" axis=\"{}\"",
            name_attr(&joint.name),
            vec3(joint.pos),
            vec3(joint.axis)
        );
        if let Some((lo, hi)) = joint.range {
            let _ = write!(line, " range=\"{} {}\"", num(lo), num(hi));
        }
        let _ = writeln!(
            x,
            "{line} damping=\"{}\" stiffness=\"{}\" springref=\"{}\" armature=\"{}\" ref=\"{}\"/>",
            num(joint.damping),
            num(joint.stiffness),
            num(joint.springref),
            num(joint.armature),
            num(joint.qpos0)
        );
    }
    write_contents(model, b, depth + 1, masks, x);
    for child in b + 1..model.bodies.len() {
        if model.bodies[child].parent == b {
            write_body(model, child, depth + 1, masks, x);
        }
    }
    let _ = writeln!(x, "{pad}</body>");
}
