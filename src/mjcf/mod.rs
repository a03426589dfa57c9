//! MJCF loader: reads the documented subset of MuJoCo's XML and compiles it to a
//! [`Model`] with MuJoCo's semantics (body order, frames, derived inertias,
//! default classes, degree conversion, `autolimits`).
//!
//! Data flow: `scenes/*.xml` → **this module** → [`Model`] → dynamics / GPU.
//!
//! # The subset
//! - `<mujoco model>`
//! - `<compiler angle="degree|radian" eulerseq autolimits>`
//! - `<option timestep gravity integrator="Euler">` with `<flag contact limit
//!   gravity eulerdamp="enable|disable">`
//! - `<custom><numeric name="bodygen_contact_stiffness|bodygen_contact_damping|
//!   bodygen_limit_stiffness|bodygen_limit_damping" data>`: the penalty
//!   parameters of bodygen's contacts and limits (MuJoCo ignores these)
//! - `<default>` classes (nested, `class` / `childclass`) for `joint`, `geom`,
//!   `site`, `motor`
//! - `<worldbody>` with nested `<body name childclass pos quat|euler|axisangle|xyaxes|zaxis>`
//! - `<inertial pos (orientation) mass diaginertia|fullinertia>`; without it,
//!   mass and inertia come from the body's geoms (`mass` or `density`), as
//!   MuJoCo derives them
//! - `<joint type="hinge|slide" pos axis range limited damping stiffness springref armature ref>`
//!   (several in one body compose in order)
//! - `<geom type="sphere|capsule|box|cylinder" size fromto pos (orientation) mass
//!   density contype conaffinity rgba group>`
//! - `<site type size pos (orientation) rgba group>`
//! - `<actuator><motor joint gear ctrlrange ctrllimited forcerange forcelimited>`
//!
//! Anything else — another element, an attribute outside this list, a value
//! that is not a finite number, a motor naming an unknown joint — is an
//! [`Error::Mjcf`] naming the file, line and column, never silently ignored.

mod attrs;
pub mod frames;
pub mod write;

use std::collections::HashMap;
use std::path::Path;
use std::rc::Rc;

use glam::{DMat3, DQuat, DVec3};
use roxmltree::{Document, Node, ParsingOptions};

use crate::error::Error;
use crate::model::{Actuator, Body, Geom, GeomShape, Joint, JointKind, Model, Options, Site};
use attrs::{
    Attr, ClassAttrs, Element, Source, bits, fixed, keyword, limited, numbers, scalar, vec3,
};
use frames::MassProperties;

/// Deepest accepted body nesting: keeps recursion bounded on hostile input.
const MAX_BODY_DEPTH: usize = 64;
/// Largest accepted file: keeps memory bounded on hostile input (16 MiB).
const MAX_FILE_BYTES: usize = 16 << 20;
/// Most XML nodes accepted in one document.
const MAX_NODES: u32 = 200_000;

const ORIENTATION: [&str; 5] = ["quat", "euler", "axisangle", "xyaxes", "zaxis"];
const BODY_ATTRS: &[&str] = &[
    "name",
    "childclass",
    "pos",
    "quat",
    "euler",
    "axisangle",
    "xyaxes",
    "zaxis",
];
const INERTIAL_ATTRS: &[&str] = &[
    "pos",
    "quat",
    "euler",
    "axisangle",
    "xyaxes",
    "zaxis",
    "mass",
    "diaginertia",
    "fullinertia",
];
const JOINT_ATTRS: &[&str] = &[
    "name",
    "class",
    "type",
    "pos",
    "axis",
    "range",
    "limited",
    "damping",
    "stiffness",
    "springref",
    "armature",
    "ref",
];
const GEOM_ATTRS: &[&str] = &[
    "name",
    "class",
    "type",
    "size",
    "fromto",
    "pos",
    "quat",
    "euler",
    "axisangle",
    "xyaxes",
    "zaxis",
    "mass",
    "density",
    "contype",
    "conaffinity",
    "rgba",
    "group",
];
const SITE_ATTRS: &[&str] = &[
    "name",
    "class",
    "type",
    "size",
    "pos",
    "quat",
    "euler",
    "axisangle",
    "xyaxes",
    "zaxis",
    "rgba",
    "group",
];
const MOTOR_ATTRS: &[&str] = &[
    "name",
    "class",
    "joint",
    "gear",
    "ctrlrange",
    "ctrllimited",
    "forcerange",
    "forcelimited",
];

/// Loads and compiles an MJCF file.
pub fn load(path: &Path) -> Result<Model, Error> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let text = String::from_utf8(bytes).map_err(|e| Error::Mjcf {
        file: path.to_path_buf(),
        line: 1,
        column: 1,
        message: format!(
            "the file is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ),
    })?;
    load_str(&text, path)
}

/// Compiles MJCF text; `file` is only used to name the source in errors.
pub fn load_str(text: &str, file: &Path) -> Result<Model, Error> {
    let fail = |message: String| Error::Mjcf {
        file: file.to_path_buf(),
        line: 1,
        column: 1,
        message,
    };
    if text.len() > MAX_FILE_BYTES {
        return Err(fail(format!(
            "the file is {} bytes; bodygen reads MJCF of at most {MAX_FILE_BYTES}",
            text.len()
        )));
    }
    let options = ParsingOptions {
        allow_dtd: false,
        nodes_limit: MAX_NODES,
        ..ParsingOptions::default()
    };
    let doc = Document::parse_with_options(text, options).map_err(|e| {
        let p = e.pos();
        Error::Mjcf {
            file: file.to_path_buf(),
            line: p.row,
            column: p.col,
            message: format!("malformed XML: {e}"),
        }
    })?;
    let src = Source { file, doc: &doc };
    Compiler::new(&src)?.compile()
}

/// The `<default>` classes, each flattened over its parents.
#[derive(Default)]
struct Defaults<'a> {
    classes: HashMap<&'a str, ClassDefaults<'a>>,
}

#[derive(Default, Clone)]
struct ClassDefaults<'a> {
    joint: ClassAttrs<'a>,
    geom: ClassAttrs<'a>,
    site: ClassAttrs<'a>,
    motor: ClassAttrs<'a>,
}

struct Compiler<'s, 'a> {
    src: &'s Source<'a>,
    root: Node<'a, 'a>,
    angle_scale: f64,
    eulerseq: [u8; 3],
    autolimits: bool,
    defaults: Rc<Defaults<'a>>,
    model: Model,
    /// Per body: the explicit `<inertial>` (if any) and its geoms' mass properties.
    explicit_inertia: Vec<Option<MassProperties>>,
    geom_mass: Vec<MassProperties>,
}

impl<'s, 'a> Compiler<'s, 'a> {
    fn new(src: &'s Source<'a>) -> Result<Self, Error> {
        let root = src.doc.root_element();
        if root.tag_name().name() != "mujoco" {
            return Err(src.error(
                root,
                format!(
                    "the root element is <{}>; an MJCF file starts with <mujoco>",
                    root.tag_name().name()
                ),
            ));
        }
        Ok(Compiler {
            src,
            root,
            angle_scale: std::f64::consts::PI / 180.0,
            eulerseq: *b"xyz",
            autolimits: true,
            defaults: Rc::default(),
            model: Model {
                name: String::new(),
                options: Options::default(),
                bodies: Vec::new(),
                joints: Vec::new(),
                geoms: Vec::new(),
                sites: Vec::new(),
                actuators: Vec::new(),
                dof_parent: Vec::new(),
                body_last_dof: Vec::new(),
                contact_pairs: Vec::new(),
                warnings: Vec::new(),
            },
            explicit_inertia: Vec::new(),
            geom_mass: Vec::new(),
        })
    }

    fn compile(mut self) -> Result<Model, Error> {
        let src = self.src;
        let root = Element::new(src, self.root, &["model"], None)?;
        self.model.name = root
            .get("model")
            .map(|a| a.value.to_string())
            .unwrap_or_default();
        let children: Vec<Node> = self.root.children().filter(|n| n.is_element()).collect();
        // The compiler settings apply to the whole file wherever they appear.
        for n in children
            .iter()
            .filter(|n| n.tag_name().name() == "compiler")
        {
            self.compiler(*n)?;
        }
        let mut worldbodies = Vec::new();
        let mut actuators = Vec::new();
        // Like MuJoCo, default classes apply wherever in the file they are written.
        for n in children.iter().filter(|n| n.tag_name().name() == "default") {
            self.default_class(*n, None)?;
        }
        for n in &children {
            match n.tag_name().name() {
                "option" => self.option(*n)?,
                "custom" => self.custom(*n)?,
                "compiler" | "default" => {}
                "worldbody" => worldbodies.push(*n),
                "actuator" => actuators.push(*n),
                other => {
                    return Err(src.error(
                        *n,
                        format!(
                            "<{other}> is outside bodygen's MJCF subset (supported at top level: compiler, option, \
                             custom, default, worldbody, actuator); remove it"
                        ),
                    ));
                }
            }
        }
        self.push_world();
        for w in worldbodies {
            self.body_children(w, 0, None, 0)?;
        }
        for a in actuators {
            self.actuators(a)?;
        }
        self.finish()
    }

    fn compiler(&mut self, n: Node<'a, 'a>) -> Result<(), Error> {
        let src = self.src;
        no_children(src, n)?;
        let e = Element::new(src, n, &["angle", "eulerseq", "autolimits"], None)?;
        if let Some(a) = e.get("angle") {
            self.angle_scale = if keyword(src, a, &["degree", "radian"])? == "degree" {
                std::f64::consts::PI / 180.0
            } else {
                1.0
            };
        }
        if let Some(a) = e.get("eulerseq") {
            let s = a.value.trim().as_bytes();
            let ok = s.len() == 3 && s.iter().all(|c| b"xyzXYZ".contains(c));
            if !ok {
                return Err(src.error_at(
                    a.pos,
                    "eulerseq needs three letters from x, y, z, X, Y, Z, e.g. \"xyz\"",
                ));
            }
            self.eulerseq = [s[0], s[1], s[2]];
        }
        if let Some(a) = e.get("autolimits") {
            self.autolimits = keyword(src, a, &["true", "false"])? == "true";
        }
        Ok(())
    }

    fn option(&mut self, n: Node<'a, 'a>) -> Result<(), Error> {
        let src = self.src;
        let e = Element::new(src, n, &["timestep", "gravity", "integrator"], None)?;
        let o = &mut self.model.options;
        if let Some(a) = e.get("timestep") {
            o.timestep = scalar(src, a)?;
            if o.timestep <= 0.0 {
                return Err(src.error_at(a.pos, "timestep must be positive (seconds)"));
            }
        }
        if let Some(a) = e.get("gravity") {
            o.gravity = vec3(src, a)?;
        }
        if let Some(a) = e.get("integrator") {
            if a.value.trim() != "Euler" {
                return Err(src.error_at(
                    a.pos,
                    format!(
                        "integrator \"{}\" is not supported; bodygen steps with MuJoCo's Euler",
                        a.value
                    ),
                ));
            }
        }
        for c in n.children().filter(|c| c.is_element()) {
            if c.tag_name().name() != "flag" {
                return Err(src.error(
                    c,
                    format!(
                        "<{}> inside <option> is outside the subset; only <flag>",
                        c.tag_name().name()
                    ),
                ));
            }
            no_children(src, c)?;
            let f = Element::new(src, c, &["contact", "limit", "gravity", "eulerdamp"], None)?;
            for (name, slot) in [
                ("contact", &mut o.contact),
                ("limit", &mut o.limit),
                ("gravity", &mut o.gravity_enabled),
                ("eulerdamp", &mut o.euler_damp),
            ] {
                if let Some(a) = f.get(name) {
                    *slot = keyword(src, a, &["enable", "disable"])? == "enable";
                }
            }
        }
        Ok(())
    }

    fn custom(&mut self, n: Node<'a, 'a>) -> Result<(), Error> {
        let src = self.src;
        Element::new(src, n, &[], None)?;
        for c in n.children().filter(|c| c.is_element()) {
            if c.tag_name().name() != "numeric" {
                return Err(src.error(
                    c,
                    format!(
                        "<{}> inside <custom> is outside the subset; only <numeric>",
                        c.tag_name().name()
                    ),
                ));
            }
            no_children(src, c)?;
            let e = Element::new(src, c, &["name", "data"], None)?;
            let name = e
                .get("name")
                .ok_or_else(|| src.error(c, "<numeric> needs a name"))?;
            let data = e
                .get("data")
                .ok_or_else(|| src.error(c, "<numeric> needs data"))?;
            let value = scalar(src, data)?;
            let o = &mut self.model.options;
            let slot = match name.value {
                "bodygen_contact_stiffness" => &mut o.contact_stiffness,
                "bodygen_contact_damping" => &mut o.contact_damping,
                "bodygen_limit_stiffness" => &mut o.limit_stiffness,
                "bodygen_limit_damping" => &mut o.limit_damping,
                other => {
                    return Err(src.error_at(
                        name.pos,
                        format!(
                            "custom numeric \"{other}\" means nothing to bodygen (known: bodygen_contact_stiffness, \
                             bodygen_contact_damping, bodygen_limit_stiffness, bodygen_limit_damping)"
                        ),
                    ));
                }
            };
            if value < 0.0 {
                return Err(src.error_at(data.pos, format!("{} must not be negative", name.value)));
            }
            *slot = value;
        }
        Ok(())
    }

    fn default_class(&mut self, n: Node<'a, 'a>, parent: Option<&str>) -> Result<(), Error> {
        let src = self.src;
        let e = Element::new(src, n, &["class"], None)?;
        let name = match (e.get("class"), parent) {
            (Some(a), _) => a.value,
            (None, None) => "main",
            (None, Some(_)) => return Err(src.error(n, "a nested <default> needs a class name")),
        };
        if self.defaults.classes.contains_key(name) {
            return Err(src.error(n, format!("default class \"{name}\" is defined twice")));
        }
        let mut class = parent
            .and_then(|p| self.defaults.classes.get(p))
            .cloned()
            .unwrap_or_default();
        let mut nested = Vec::new();
        for c in n.children().filter(|c| c.is_element()) {
            let tag = c.tag_name().name();
            let (allowed, slot) = match tag {
                "joint" => (JOINT_ATTRS, &mut class.joint),
                "geom" => (GEOM_ATTRS, &mut class.geom),
                "site" => (SITE_ATTRS, &mut class.site),
                "motor" => (MOTOR_ATTRS, &mut class.motor),
                "default" => {
                    nested.push(c);
                    continue;
                }
                other => {
                    return Err(src.error(
                        c,
                        format!("<{other}> inside <default> is outside the subset (joint, geom, site, motor, default)"),
                    ));
                }
            };
            no_children(src, c)?;
            let allowed: Vec<&str> = allowed
                .iter()
                .copied()
                .filter(|a| *a != "name" && *a != "class")
                .collect();
            let d = Element::new(src, c, &allowed, None)?;
            for a in allowed {
                if let Some(v) = d.own(a) {
                    slot.insert(v.name, v);
                }
            }
        }
        Rc::get_mut(&mut self.defaults)
            .ok_or_else(|| src.error(n, "internal: default classes are read before bodies"))?
            .classes
            .insert(name, class);
        for c in nested {
            self.default_class(c, Some(name))?;
        }
        Ok(())
    }

    /// The default class an element uses: its own `class`, else the enclosing
    /// `childclass`, else "main".
    fn class_of<'d>(
        &self,
        defaults: &'d Defaults<'a>,
        n: Node<'a, 'a>,
        childclass: Option<&'a str>,
    ) -> Result<Option<&'d ClassDefaults<'a>>, Error> {
        let name = match n.attribute_node("class") {
            Some(a) => a.value(),
            None => childclass.unwrap_or("main"),
        };
        match defaults.classes.get(name) {
            Some(c) => Ok(Some(c)),
            None if name == "main" => Ok(None),
            None => Err(self
                .src
                .error(n, format!("default class \"{name}\" is not defined"))),
        }
    }

    fn push_world(&mut self) {
        self.model.bodies.push(Body {
            name: "world".into(),
            parent: 0,
            pos: DVec3::ZERO,
            quat: DQuat::IDENTITY,
            mass: 0.0,
            com: DVec3::ZERO,
            inertia: DMat3::ZERO,
            joints: 0..0,
        });
        self.explicit_inertia.push(None);
        self.geom_mass.push(MassProperties::default());
    }

    /// The elements inside a body (or the world body `body == 0`): its own
    /// inertial, joints, geoms and sites first, then its child bodies, so that
    /// numbering follows MuJoCo's (depth-first pre-order, per body).
    fn body_children(
        &mut self,
        n: Node<'a, 'a>,
        body: usize,
        childclass: Option<&'a str>,
        depth: usize,
    ) -> Result<(), Error> {
        let src = self.src;
        if body == 0 {
            Element::new(src, n, &[], None)?;
        }
        let first_joint = self.model.joints.len();
        let mut child_bodies = Vec::new();
        let mut inertial_seen = false;
        for c in n.children().filter(|c| c.is_element()) {
            match c.tag_name().name() {
                "body" => child_bodies.push(c),
                "joint" if body != 0 => self.joint(c, body, childclass)?,
                "geom" => self.geom(c, body, childclass)?,
                "site" => self.site(c, body, childclass)?,
                "inertial" if body != 0 => {
                    if inertial_seen {
                        return Err(src.error(c, "a body has at most one <inertial>"));
                    }
                    inertial_seen = true;
                    self.inertial(c, body)?;
                }
                "joint" | "inertial" => {
                    return Err(src.error(
                        c,
                        format!(
                            "<{}> cannot be in <worldbody>; put it in a <body>",
                            c.tag_name().name()
                        ),
                    ));
                }
                "freejoint" => {
                    return Err(src.error(c, "<freejoint> is outside the subset: bodygen models are trees of hinge and slide joints"));
                }
                other => {
                    return Err(src.error(
                        c,
                        format!("<{other}> inside a body is outside bodygen's MJCF subset (body, inertial, joint, geom, site)"),
                    ));
                }
            }
        }
        if body != 0 {
            self.model.bodies[body].joints = first_joint..self.model.joints.len();
        }
        for c in child_bodies {
            self.body(c, body, childclass, depth + 1)?;
        }
        Ok(())
    }

    fn body(
        &mut self,
        n: Node<'a, 'a>,
        parent: usize,
        childclass: Option<&'a str>,
        depth: usize,
    ) -> Result<(), Error> {
        let src = self.src;
        if depth > MAX_BODY_DEPTH {
            return Err(src.error(
                n,
                format!("bodies are nested more than {MAX_BODY_DEPTH} deep"),
            ));
        }
        let e = Element::new(src, n, BODY_ATTRS, None)?;
        let id = self.model.bodies.len();
        let name = self.unique_name(
            &e,
            "body",
            id,
            self.model.bodies.iter().map(|b| b.name.as_str()),
        )?;
        let childclass = match e.get("childclass") {
            Some(a) => {
                if !self.defaults.classes.contains_key(a.value) {
                    return Err(src.error_at(
                        a.pos,
                        format!("childclass \"{}\" is not a defined default class", a.value),
                    ));
                }
                Some(a.value)
            }
            None => childclass,
        };
        let pos = e
            .get("pos")
            .map(|a| vec3(src, a))
            .transpose()?
            .unwrap_or(DVec3::ZERO);
        let quat = self.orientation(&e)?;
        self.model.bodies.push(Body {
            name,
            parent,
            pos,
            quat,
            mass: 0.0,
            com: DVec3::ZERO,
            inertia: DMat3::ZERO,
            joints: 0..0,
        });
        self.explicit_inertia.push(None);
        self.geom_mass.push(MassProperties::default());
        self.body_children(n, id, childclass, depth)
    }

    fn unique_name<'n>(
        &self,
        e: &Element<'_, 'a>,
        kind: &str,
        index: usize,
        existing: impl Iterator<Item = &'n str>,
    ) -> Result<String, Error> {
        let Some(a) = e.own("name") else {
            return Ok(format!("{kind}{index}"));
        };
        let name = a.value.trim();
        if name.is_empty() {
            return Err(self
                .src
                .error_at(a.pos, format!("the {kind} name is empty")));
        }
        if existing.into_iter().any(|n| n == name) {
            return Err(self.src.error_at(
                a.pos,
                format!("there are two {kind}s called \"{name}\"; names must be unique"),
            ));
        }
        Ok(name.to_string())
    }

    /// The element's orientation from whichever one of the five forms it uses.
    fn orientation(&self, e: &Element<'_, 'a>) -> Result<DQuat, Error> {
        let src = self.src;
        let given: Vec<Attr> = ORIENTATION.iter().filter_map(|k| e.get(k)).collect();
        if given.len() > 1 {
            return Err(src.error_at(
                given[1].pos,
                format!(
                    "both '{}' and '{}' give the orientation; keep one",
                    given[0].name, given[1].name
                ),
            ));
        }
        let Some(a) = given.first().copied() else {
            return Ok(DQuat::IDENTITY);
        };
        let degenerate = || {
            src.error_at(
                a.pos,
                format!(
                    "'{}' does not describe a rotation (zero-length vector)",
                    a.name
                ),
            )
        };
        match a.name {
            "quat" => frames::quat_wxyz(fixed::<4>(src, a)?).ok_or_else(degenerate),
            "axisangle" => {
                let [x, y, z, angle] = fixed::<4>(src, a)?;
                frames::axis_angle(DVec3::new(x, y, z), angle * self.angle_scale)
                    .ok_or_else(degenerate)
            }
            "euler" => {
                let v = fixed::<3>(src, a)?;
                Ok(frames::euler(
                    v.map(|x| x * self.angle_scale),
                    self.eulerseq,
                ))
            }
            "zaxis" => frames::z_axis(vec3(src, a)?).ok_or_else(degenerate),
            _ => {
                let v = fixed::<6>(src, a)?;
                frames::xy_axes(DVec3::new(v[0], v[1], v[2]), DVec3::new(v[3], v[4], v[5]))
                    .ok_or_else(degenerate)
            }
        }
    }

    fn inertial(&mut self, n: Node<'a, 'a>, body: usize) -> Result<(), Error> {
        let src = self.src;
        no_children(src, n)?;
        let e = Element::new(src, n, INERTIAL_ATTRS, None)?;
        let pos = e
            .get("pos")
            .map(|a| vec3(src, a))
            .transpose()?
            .unwrap_or(DVec3::ZERO);
        let mass_attr = e
            .get("mass")
            .ok_or_else(|| src.error(n, "<inertial> needs a mass (kg)"))?;
        let mass = scalar(src, mass_attr)?;
        if mass < 0.0 {
            return Err(src.error_at(mass_attr.pos, "mass must not be negative"));
        }
        let frame = self.orientation(&e)?;
        let inertia = match (e.get("diaginertia"), e.get("fullinertia")) {
            (Some(a), None) => {
                let d = vec3(src, a)?;
                if d.min_element() < 0.0 {
                    return Err(src.error_at(a.pos, "diaginertia must not be negative"));
                }
                if d.x + d.y < d.z || d.y + d.z < d.x || d.x + d.z < d.y {
                    return Err(src.error_at(
                        a.pos,
                        "diaginertia violates the triangle inequality (A + B >= C)",
                    ));
                }
                let r = DMat3::from_quat(frame);
                r * DMat3::from_diagonal(d) * r.transpose()
            }
            (None, Some(a)) => {
                if ORIENTATION.iter().any(|k| e.get(k).is_some()) {
                    return Err(src.error_at(
                        a.pos,
                        "fullinertia is given in the body frame; remove the inertial's orientation",
                    ));
                }
                let [xx, yy, zz, xy, xz, yz] = fixed::<6>(src, a)?;
                let m = DMat3::from_cols_array(&[xx, xy, xz, xy, yy, yz, xz, yz, zz]);
                if !positive_definite(m) {
                    return Err(src.error_at(a.pos, "fullinertia is not positive definite"));
                }
                m
            }
            (Some(a), Some(_)) => {
                return Err(src.error_at(a.pos, "give diaginertia or fullinertia, not both"));
            }
            (None, None) => {
                return Err(src.error(n, "<inertial> needs diaginertia or fullinertia (kg·m²)"));
            }
        };
        self.explicit_inertia[body] = Some(MassProperties {
            mass,
            com: pos,
            inertia,
        });
        Ok(())
    }

    fn joint(
        &mut self,
        n: Node<'a, 'a>,
        body: usize,
        childclass: Option<&'a str>,
    ) -> Result<(), Error> {
        let src = self.src;
        no_children(src, n)?;
        let defaults = Rc::clone(&self.defaults);
        let class = self.class_of(&defaults, n, childclass)?.map(|c| &c.joint);
        let e = Element::new(src, n, JOINT_ATTRS, class)?;
        let id = self.model.joints.len();
        let name = self.unique_name(
            &e,
            "joint",
            id,
            self.model.joints.iter().map(|j| j.name.as_str()),
        )?;
        let kind = match e.get("type").map(|a| (a, a.value.trim())) {
            None | Some((_, "hinge")) => JointKind::Hinge,
            Some((_, "slide")) => JointKind::Slide,
            Some((a, other)) => {
                return Err(src.error_at(
                    a.pos,
                    format!("joint type \"{other}\" is not supported; bodygen has hinge and slide joints"),
                ));
            }
        };
        // Hinge angles are in the compiler's unit; slide positions in metres.
        let scale = if kind == JointKind::Hinge {
            self.angle_scale
        } else {
            1.0
        };
        let num = |k: &str, default: f64| -> Result<f64, Error> {
            e.get(k)
                .map(|a| scalar(src, a))
                .transpose()
                .map(|v| v.unwrap_or(default))
        };
        let nonneg = |k: &str| -> Result<f64, Error> {
            let v = num(k, 0.0)?;
            match e.get(k) {
                Some(a) if v < 0.0 => Err(src.error_at(a.pos, format!("{k} must not be negative"))),
                _ => Ok(v),
            }
        };
        let pos = e
            .get("pos")
            .map(|a| vec3(src, a))
            .transpose()?
            .unwrap_or(DVec3::ZERO);
        let axis = match e.get("axis") {
            Some(a) => {
                let v = vec3(src, a)?;
                if v.length() < 1e-12 {
                    return Err(src.error_at(a.pos, "the joint axis has zero length"));
                }
                v.normalize()
            }
            None => DVec3::Z,
        };
        let range_attr = e.get("range");
        let range = range_attr.map(|a| fixed::<2>(src, a)).transpose()?;
        let range = if limited(src, e.get("limited"), range.is_some(), self.autolimits)? {
            let [lo, hi] =
                range.ok_or_else(|| src.error(n, "the joint is limited but has no range"))?;
            if lo >= hi {
                let pos = range_attr.map(|a| a.pos).unwrap_or(n.range().start);
                return Err(src.error_at(
                    pos,
                    format!("the joint range [{lo}, {hi}] is empty; give lower < upper"),
                ));
            }
            Some((lo * scale, hi * scale))
        } else {
            None
        };
        self.model.joints.push(Joint {
            name,
            kind,
            body,
            pos,
            axis,
            range,
            damping: nonneg("damping")?,
            stiffness: nonneg("stiffness")?,
            springref: num("springref", 0.0)? * scale,
            armature: nonneg("armature")?,
            qpos0: num("ref", 0.0)? * scale,
        });
        Ok(())
    }

    fn geom(
        &mut self,
        n: Node<'a, 'a>,
        body: usize,
        childclass: Option<&'a str>,
    ) -> Result<(), Error> {
        let src = self.src;
        no_children(src, n)?;
        let defaults = Rc::clone(&self.defaults);
        let class = self.class_of(&defaults, n, childclass)?.map(|c| &c.geom);
        let e = Element::new(src, n, GEOM_ATTRS, class)?;
        let id = self.model.geoms.len();
        let name = self.unique_name(
            &e,
            "geom",
            id,
            self.model.geoms.iter().map(|g| g.name.as_str()),
        )?;
        let type_attr = e.get("type");
        let kind = match type_attr {
            Some(a) => keyword(src, a, &["sphere", "capsule", "box", "cylinder"]).map_err(|_| {
                src.error_at(
                    a.pos,
                    format!("geom type \"{}\" is outside the subset (sphere, capsule, box, cylinder)", a.value),
                )
            })?,
            None => "sphere",
        };
        let size_attr = e.get("size");
        let size = size_attr
            .map(|a| numbers(src, a, 1, 3))
            .transpose()?
            .unwrap_or_default();
        let fromto = e
            .get("fromto")
            .map(|a| fixed::<6>(src, a).map(|v| (a, v)))
            .transpose()?;
        let mut pos = e
            .get("pos")
            .map(|a| vec3(src, a))
            .transpose()?
            .unwrap_or(DVec3::ZERO);
        let mut quat = self.orientation(&e)?;
        let need = |k: usize, what: &str| -> Result<f64, Error> {
            let v = size.get(k).copied().ok_or_else(|| {
                let at = size_attr.map(|a| a.pos).unwrap_or(n.range().start);
                src.error_at(at, format!("a {kind} geom needs size: {what}"))
            })?;
            if v <= 0.0 {
                let at = size_attr.map(|a| a.pos).unwrap_or(n.range().start);
                return Err(src.error_at(
                    at,
                    format!("a {kind} geom's size ({what}) must be positive"),
                ));
            }
            Ok(v)
        };
        let mut half_length_from_fromto = None;
        if let Some((a, v)) = fromto {
            if kind != "capsule" && kind != "cylinder" {
                return Err(src.error_at(
                    a.pos,
                    "fromto is only supported for capsule and cylinder geoms",
                ));
            }
            let from = DVec3::new(v[0], v[1], v[2]);
            let to = DVec3::new(v[3], v[4], v[5]);
            let d = to - from;
            if d.length() < 1e-9 {
                return Err(src.error_at(a.pos, "fromto has the same start and end point"));
            }
            pos = (from + to) / 2.0;
            quat = frames::z_axis(d).unwrap_or(DQuat::IDENTITY);
            half_length_from_fromto = Some(d.length() / 2.0);
        }
        let shape = match kind {
            "sphere" => GeomShape::Sphere {
                radius: need(0, "radius")?,
            },
            "box" => GeomShape::Box {
                half_size: DVec3::new(
                    need(0, "three half-sizes")?,
                    need(1, "three half-sizes")?,
                    need(2, "three half-sizes")?,
                ),
            },
            _ => {
                let radius = need(0, "radius")?;
                let half_length = match half_length_from_fromto {
                    Some(h) => h,
                    None => need(1, "radius and half-length (or fromto)")?,
                };
                if kind == "capsule" {
                    GeomShape::Capsule {
                        radius,
                        half_length,
                    }
                } else {
                    GeomShape::Cylinder {
                        radius,
                        half_length,
                    }
                }
            }
        };
        let mass = match (e.get("mass"), e.get("density")) {
            (Some(a), _) => {
                let m = scalar(src, a)?;
                if m < 0.0 {
                    return Err(src.error_at(a.pos, "geom mass must not be negative"));
                }
                m
            }
            (None, Some(a)) => {
                let rho = scalar(src, a)?;
                if rho < 0.0 {
                    return Err(src.error_at(a.pos, "geom density must not be negative"));
                }
                rho * frames::volume(&shape)
            }
            (None, None) => 1000.0 * frames::volume(&shape),
        };
        let contype = e
            .get("contype")
            .map(|a| bits(src, a))
            .transpose()?
            .unwrap_or(1);
        let conaffinity = e
            .get("conaffinity")
            .map(|a| bits(src, a))
            .transpose()?
            .unwrap_or(1);
        let rgba = match e.get("rgba") {
            Some(a) => fixed::<4>(src, a)?.map(|x| x as f32),
            None => [0.5, 0.5, 0.5, 1.0],
        };
        // MuJoCo's default inertiagrouprange is 0–5: geoms of higher groups add no mass.
        let group = e
            .get("group")
            .map(|a| bits(src, a))
            .transpose()?
            .unwrap_or(0);
        let part = MassProperties::from_principal(
            mass,
            pos,
            quat,
            frames::principal_inertia(&shape, mass),
        );
        if !part.mass.is_finite() || !part.inertia.is_finite() {
            return Err(src.error(n, format!("the {kind} geom's mass or inertia overflows (mass {mass} kg); check its size and density")));
        }
        if group <= 5 {
            self.geom_mass[body] = self.geom_mass[body].combine(part);
        }
        self.model.geoms.push(Geom {
            name,
            body,
            shape,
            pos,
            quat,
            contype,
            conaffinity,
            rgba,
        });
        Ok(())
    }

    fn site(
        &mut self,
        n: Node<'a, 'a>,
        body: usize,
        childclass: Option<&'a str>,
    ) -> Result<(), Error> {
        let src = self.src;
        no_children(src, n)?;
        let defaults = Rc::clone(&self.defaults);
        let class = self.class_of(&defaults, n, childclass)?.map(|c| &c.site);
        let e = Element::new(src, n, SITE_ATTRS, class)?;
        let id = self.model.sites.len();
        let name = self.unique_name(
            &e,
            "site",
            id,
            self.model.sites.iter().map(|s| s.name.as_str()),
        )?;
        if let Some(a) = e.get("type") {
            keyword(
                src,
                a,
                &["sphere", "capsule", "box", "cylinder", "ellipsoid"],
            )?;
        }
        if let Some(a) = e.get("size") {
            numbers(src, a, 1, 3)?;
        }
        if let Some(a) = e.get("rgba") {
            fixed::<4>(src, a)?;
        }
        if let Some(a) = e.get("group") {
            bits(src, a)?;
        }
        let pos = e
            .get("pos")
            .map(|a| vec3(src, a))
            .transpose()?
            .unwrap_or(DVec3::ZERO);
        let quat = self.orientation(&e)?;
        self.model.sites.push(Site {
            name,
            body,
            pos,
            quat,
        });
        Ok(())
    }

    fn actuators(&mut self, n: Node<'a, 'a>) -> Result<(), Error> {
        let src = self.src;
        Element::new(src, n, &[], None)?;
        for c in n.children().filter(|c| c.is_element()) {
            if c.tag_name().name() != "motor" {
                return Err(src.error(
                    c,
                    format!(
                        "actuator <{}> is outside the subset; bodygen has <motor> actuators",
                        c.tag_name().name()
                    ),
                ));
            }
            no_children(src, c)?;
            let defaults = Rc::clone(&self.defaults);
            let class = self.class_of(&defaults, c, None)?.map(|k| &k.motor);
            let e = Element::new(src, c, MOTOR_ATTRS, class)?;
            let id = self.model.actuators.len();
            let name = self.unique_name(
                &e,
                "actuator",
                id,
                self.model.actuators.iter().map(|a| a.name.as_str()),
            )?;
            let joint_attr = e.get("joint").ok_or_else(|| {
                src.error(c, "the motor needs joint=\"…\" naming the joint it drives")
            })?;
            let joint = self.model.joint_id(joint_attr.value.trim()).ok_or_else(|| {
                let known: Vec<&str> = self.model.joints.iter().map(|j| j.name.as_str()).collect();
                src.error_at(
                    joint_attr.pos,
                    format!(
                        "motor \"{name}\" names joint \"{}\", which the model does not have (joints: {})",
                        joint_attr.value,
                        if known.is_empty() { "none".to_string() } else { known.join(", ") }
                    ),
                )
            })?;
            let gear = match e.get("gear") {
                Some(a) => numbers(src, a, 1, 6)?[0],
                None => 1.0,
            };
            let range = |key: &str, flag: &str| -> Result<Option<(f64, f64)>, Error> {
                let attr = e.get(key);
                let v = attr.map(|a| fixed::<2>(src, a)).transpose()?;
                if !limited(src, e.get(flag), v.is_some(), self.autolimits)? {
                    return Ok(None);
                }
                let [lo, hi] =
                    v.ok_or_else(|| src.error(c, format!("{flag} is true but there is no {key}")))?;
                if lo >= hi {
                    let at = attr.map(|a| a.pos).unwrap_or(c.range().start);
                    return Err(src.error_at(
                        at,
                        format!("{key} [{lo}, {hi}] is empty; give lower < upper"),
                    ));
                }
                Ok(Some((lo, hi)))
            };
            let ctrlrange = range("ctrlrange", "ctrllimited")?;
            let forcerange = range("forcerange", "forcelimited")?;
            self.model.actuators.push(Actuator {
                name,
                joint,
                gear,
                ctrlrange,
                forcerange,
            });
        }
        Ok(())
    }

    fn finish(mut self) -> Result<Model, Error> {
        let model = &mut self.model;
        for (b, body) in model.bodies.iter_mut().enumerate().skip(1) {
            let p = self.explicit_inertia[b].unwrap_or(self.geom_mass[b]);
            body.mass = p.mass;
            body.com = p.com;
            body.inertia = p.inertia;
        }
        // The previous dof on the path to the root, for the mass matrix's sparsity.
        model.dof_parent = vec![None; model.joints.len()];
        let mut last_dof_of_body: Vec<Option<usize>> = vec![None; model.bodies.len()];
        for b in 1..model.bodies.len() {
            let mut inherited = last_dof_of_body[model.bodies[b].parent];
            for j in model.bodies[b].joints.clone() {
                model.dof_parent[j] = inherited;
                inherited = Some(j);
            }
            last_dof_of_body[b] = inherited;
        }
        model.body_last_dof = last_dof_of_body;
        model.refresh_contact_pairs();
        check_mass_matrix(model)?;
        Ok(self.model)
    }
}

fn no_children(src: &Source<'_>, n: Node<'_, '_>) -> Result<(), Error> {
    match n.children().find(|c| c.is_element()) {
        Some(c) => Err(src.error(
            c,
            format!(
                "<{}> inside <{}> is outside the subset; remove it",
                c.tag_name().name(),
                n.tag_name().name()
            ),
        )),
        None => Ok(()),
    }
}

fn positive_definite(m: DMat3) -> bool {
    let a = m.x_axis.x;
    let minor2 = m.x_axis.x * m.y_axis.y - m.x_axis.y * m.y_axis.x;
    a > 0.0 && minor2 > 0.0 && m.determinant() > 0.0
}

/// A joint that moves no mass makes the mass matrix singular: say which.
pub(crate) fn check_mass_matrix(model: &Model) -> Result<(), Error> {
    if model.nv() == 0 {
        return Ok(());
    }
    let mut data = crate::dynamics::Data::new(model);
    crate::dynamics::kinematics(model, &mut data);
    let m = crate::dynamics::mass_matrix(model, &data);
    if m.iter().any(|x| !x.is_finite()) {
        return Err(Error::Model(
            "the model's mass matrix is not finite: check the masses, sizes and positions".into(),
        ));
    }
    if m.clone().cholesky().is_none() || (0..model.nv()).any(|i| m[(i, i)] <= 1e-12) {
        let bad: Vec<&str> = (0..model.nv())
            .filter(|&i| m[(i, i)] <= 1e-12)
            .map(|i| model.joints[i].name.as_str())
            .collect();
        return Err(Error::Model(format!(
            "the model's mass matrix is singular{}: give the moving bodies mass (an <inertial> or geoms) or the joints armature",
            if bad.is_empty() {
                String::new()
            } else {
                format!(" (joints that move no inertia: {})", bad.join(", "))
            }
        )));
    }
    Ok(())
}
