//! Top and side views of a scene (SVG), so that a person can check the layout:
//! table, obstacle, chair, the 18 numbered targets and the actor's geoms in a
//! given state.

use glam::{DMat3, DVec2, DVec3};
use svg::Document;
use svg::node::element::{Circle, Group, Line, Polygon, Polyline, Rectangle, Text};

use crate::dynamics::Data;
use crate::model::{GeomShape, Model};
use crate::scene::Scene;

/// Pixels per metre.
const SCALE: f64 = 300.0;
const MARGIN: f64 = 40.0;

/// A view: which world axes map to the picture's right and up.
#[derive(Clone, Copy)]
struct View {
    right: DVec3,
    up: DVec3,
    title: &'static str,
    axes: &'static str,
}

const TOP: View = View {
    right: DVec3::X,
    up: DVec3::Y,
    title: "top view",
    axes: "x → right, y → up",
};
const SIDE: View = View {
    right: DVec3::Y,
    up: DVec3::Z,
    title: "side view (from +x)",
    axes: "y → right, z → up",
};

/// The picture's extent in a view, metres: (min, max) corners.
fn bounds(view: View) -> (DVec2, DVec2) {
    if view.up == DVec3::Z {
        (DVec2::new(-1.3, 0.0), DVec2::new(1.3, 2.0))
    } else {
        (DVec2::new(-1.3, -1.3), DVec2::new(1.5, 0.9))
    }
}

fn project(view: View, p: DVec3) -> DVec2 {
    DVec2::new(p.dot(view.right), p.dot(view.up))
}

fn colour(rgba: [f32; 4]) -> (String, f32) {
    let c = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    (
        format!("#{:02x}{:02x}{:02x}", c(rgba[0]), c(rgba[1]), c(rgba[2])),
        rgba[3].clamp(0.0, 1.0),
    )
}

/// Draws one view into a group placed at `origin` (pixels).
fn draw_view(scene: &Scene, data: &Data, view: View, origin: DVec2, paths: &[Vec<DVec3>]) -> Group {
    let (lo, hi) = bounds(view);
    let size = (hi - lo) * SCALE;
    // World metres to pixels in this panel (SVG's y grows downwards).
    let px = |p: DVec2| {
        DVec2::new(
            origin.x + (p.x - lo.x) * SCALE,
            origin.y + (hi.y - p.y) * SCALE,
        )
    };
    let mut g = Group::new().add(
        Rectangle::new()
            .set("x", origin.x)
            .set("y", origin.y)
            .set("width", size.x)
            .set("height", size.y)
            .set("fill", "#fbfbf8")
            .set("stroke", "#999"),
    );
    g = g.add(
        Text::new(format!("{} — {}", view.title, view.axes))
            .set("x", origin.x)
            .set("y", origin.y - 8.0)
            .set("font-size", 14)
            .set("font-family", "sans-serif"),
    );
    if view.up == DVec3::Z {
        let a = px(DVec2::new(lo.x, 0.0));
        let b = px(DVec2::new(hi.x, 0.0));
        g = g.add(
            Line::new()
                .set("x1", a.x)
                .set("y1", a.y)
                .set("x2", b.x)
                .set("y2", b.y)
                .set("stroke", "#444"),
        );
    }
    let model = &scene.model;
    // World boxes first, then the actor above them.
    let mut order: Vec<usize> = (0..model.geoms.len()).collect();
    order.sort_by_key(|&i| model.geoms[i].body != 0);
    for i in order {
        g = g.add(draw_geom(model, data, i, view, &px));
    }
    for (i, t) in scene.targets.iter().enumerate() {
        let c = px(project(view, *t));
        g = g.add(
            Circle::new()
                .set("cx", c.x)
                .set("cy", c.y)
                .set("r", 7)
                .set("fill", "#d33")
                .set("fill-opacity", 0.85),
        );
        if view.up != DVec3::Z {
            g = g.add(
                Text::new(format!("{}", i + 1))
                    .set("x", c.x)
                    .set("y", c.y + 4.0)
                    .set("font-size", 10)
                    .set("text-anchor", "middle")
                    .set("fill", "white")
                    .set("font-family", "sans-serif"),
            );
        }
    }
    for (s, site) in model.sites.iter().enumerate() {
        if site.name.starts_with("wrist") || site.name == "head" {
            let c = px(project(view, data.site_xpos[s]));
            g = g.add(
                Circle::new()
                    .set("cx", c.x)
                    .set("cy", c.y)
                    .set("r", 4)
                    .set("fill", "#124")
                    .set("stroke", "white"),
            );
        }
    }
    for (k, path) in paths.iter().enumerate() {
        let points: Vec<String> = path
            .iter()
            .map(|p| {
                let c = px(project(view, *p));
                format!("{:.1},{:.1}", c.x, c.y)
            })
            .collect();
        let hue = (k * 47) % 360;
        g = g.add(
            Polyline::new()
                .set("points", points.join(" "))
                .set("fill", "none")
                .set("stroke", format!("hsl({hue}, 70%, 40%)"))
                .set("stroke-width", 1.5)
                .set("stroke-opacity", 0.8),
        );
    }
    // A 0.5 m scale bar.
    let a = px(lo + DVec2::new(0.1, 0.08));
    let b = px(lo + DVec2::new(0.6, 0.08));
    g.add(
        Line::new()
            .set("x1", a.x)
            .set("y1", a.y)
            .set("x2", b.x)
            .set("y2", b.y)
            .set("stroke", "black")
            .set("stroke-width", 3),
    )
    .add(
        Text::new("0.5 m")
            .set("x", a.x)
            .set("y", a.y - 6.0)
            .set("font-size", 12)
            .set("font-family", "sans-serif"),
    )
}

fn draw_geom(
    model: &Model,
    data: &Data,
    i: usize,
    view: View,
    px: &dyn Fn(DVec2) -> DVec2,
) -> Group {
    let geom = &model.geoms[i];
    let (fill, opacity) = colour(geom.rgba);
    let (c, rot) = (data.geom_xpos[i], data.geom_xmat[i]);
    let g = Group::new();
    match geom.shape {
        GeomShape::Box { half_size } => {
            let hull = convex_hull(
                box_corners(c, rot, half_size)
                    .into_iter()
                    .map(|p| px(project(view, p)))
                    .collect(),
            );
            let points: Vec<String> = hull
                .iter()
                .map(|p| format!("{:.1},{:.1}", p.x, p.y))
                .collect();
            g.add(
                Polygon::new()
                    .set("points", points.join(" "))
                    .set("fill", fill)
                    .set("fill-opacity", opacity)
                    .set("stroke", "#333")
                    .set("stroke-width", 0.5),
            )
        }
        GeomShape::Sphere { radius } => {
            let p = px(project(view, c));
            g.add(
                Circle::new()
                    .set("cx", p.x)
                    .set("cy", p.y)
                    .set("r", radius * SCALE)
                    .set("fill", fill)
                    .set("fill-opacity", opacity),
            )
        }
        GeomShape::Capsule {
            radius,
            half_length,
        }
        | GeomShape::Cylinder {
            radius,
            half_length,
        } => {
            let a = px(project(view, c - rot.z_axis * half_length));
            let b = px(project(view, c + rot.z_axis * half_length));
            let cap = if matches!(geom.shape, GeomShape::Capsule { .. }) {
                "round"
            } else {
                "butt"
            };
            g.add(
                Line::new()
                    .set("x1", a.x)
                    .set("y1", a.y)
                    .set("x2", b.x)
                    .set("y2", b.y)
                    .set("stroke", fill)
                    .set("stroke-opacity", opacity)
                    .set("stroke-width", 2.0 * radius * SCALE)
                    .set("stroke-linecap", cap),
            )
        }
    }
}

fn box_corners(c: DVec3, rot: DMat3, h: DVec3) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(8);
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                out.push(c + rot * DVec3::new(sx * h.x, sy * h.y, sz * h.z));
            }
        }
    }
    out
}

/// Andrew's monotone chain.
fn convex_hull(mut pts: Vec<DVec2>) -> Vec<DVec2> {
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<DVec2> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// The whole picture: top and side views side by side, with a caption.
pub fn scene_svg(scene: &Scene, data: &Data) -> String {
    scene_svg_with_paths(scene, data, &[], "")
}

/// [`scene_svg`] with `paths` (e.g. wrist paths, m) drawn over it and a note in the caption.
pub fn scene_svg_with_paths(
    scene: &Scene,
    data: &Data,
    paths: &[Vec<DVec3>],
    note: &str,
) -> String {
    let (tlo, thi) = bounds(TOP);
    let (slo, shi) = bounds(SIDE);
    let top_size = (thi - tlo) * SCALE;
    let side_size = (shi - slo) * SCALE;
    let width = MARGIN * 3.0 + top_size.x + side_size.x;
    let height = MARGIN * 2.0 + top_size.y.max(side_size.y) + 40.0;
    let caption = format!(
        "{} in {} — {} dof, {:.1} kg; targets numbered 6·row + column + 1 (row 0 nearest the standing actor, column 0 at −x); dark dots: wrists and head",
        scene.actor,
        scene.environment,
        scene.model.nv(),
        scene.model.total_mass()
    ) + note;
    Document::new()
        .set("viewBox", (0, 0, width, height))
        .set("width", width)
        .set("height", height)
        .add(
            Rectangle::new()
                .set("width", "100%")
                .set("height", "100%")
                .set("fill", "white"),
        )
        .add(draw_view(
            scene,
            data,
            TOP,
            DVec2::new(MARGIN, MARGIN),
            paths,
        ))
        .add(draw_view(
            scene,
            data,
            SIDE,
            DVec2::new(MARGIN * 2.0 + top_size.x, MARGIN),
            paths,
        ))
        .add(
            Text::new(caption)
                .set("x", MARGIN)
                .set("y", height - 16.0)
                .set("font-size", 13)
                .set("font-family", "sans-serif"),
        )
        .to_string()
}
