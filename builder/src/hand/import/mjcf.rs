//! MJCF reader (MuJoCo XML): the body tree with hinge and slide joints, collision geoms,
//! `<equality><joint>` couplings and fixed tendons.
//!
//! Conventions (MuJoCo's XML reference): quaternions are `w x y z`; `<compiler angle>` is
//! "degree" unless set (joint ranges of hinges, `euler`, `axisangle`), `eulerseq` "xyz"
//! (lower case: axes that move with the frame); geom `size` holds radii and half-lengths; a
//! geom is for collision unless both `contype` and `conaffinity` are 0; `<default>` classes
//! nest, an element takes the class it names or its body's `childclass` (inherited down the
//! tree) or "main"; mesh files are relative to `<compiler meshdir>` (or `assetdir`), itself
//! relative to the model file, and mesh `scale` is honoured.
//!
//! The hand frame is the frame of the single top-level body; its own pose in the world is
//! dropped. A body without a joint is fixed to its parent; a body with several joints, or a
//! ball or free joint, is refused. `<equality><joint joint1 joint2 polycoef>` with a linear
//! polynomial becomes `joint1 = c0 + c1 · joint2`. A fixed tendon over two free joints cannot
//! be written as a mimic: the second joint follows the first so that both contribute alike
//! (multiplier c_first / c_second), and a note says so.

use super::robot::{RobotDescription, RobotJoint, RobotLink};
use super::xml::{child, line, numbers, parse_document, XmlContext};
use super::{load_mesh_part, ImportError};
use crate::hand::fitting::{CollisionPart, CollisionShape, LinkGeometry};
use graspdb_schema::hand::{JointType, Mimic};
use nalgebra::{
    Isometry3, Matrix3, Quaternion, Rotation3, Translation3, Unit, UnitQuaternion, Vector3,
};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

type Attrs = BTreeMap<String, String>;

/// One `<default>` class: its parent and, per element tag, the attributes it sets.
#[derive(Debug, Clone, Default)]
struct DefaultClass {
    parent: Option<String>,
    elements: BTreeMap<String, Attrs>,
}

struct Reader<'a, 'input> {
    cx: XmlContext<'a, 'input>,
    doc: &'a roxmltree::Document<'input>,
    classes: BTreeMap<String, DefaultClass>,
    degrees: bool,
    eulerseq: String,
    mesh_dir: PathBuf,
    /// Mesh asset name → (file, scale).
    meshes: BTreeMap<String, (PathBuf, [f64; 3])>,
    links: Vec<RobotLink>,
    joints: Vec<RobotJoint>,
    notes: Vec<String>,
}

/// Reads an MJCF file.
pub fn read_mjcf(path: &Path) -> Result<RobotDescription, ImportError> {
    let text = std::fs::read_to_string(path).map_err(|source| ImportError::Io {
        file: path.display().to_string(),
        message: source.to_string(),
    })?;
    parse_mjcf(&text, path)
}

/// Parses MJCF text; `path` locates the mesh directory and names the file in errors.
pub fn parse_mjcf(text: &str, path: &Path) -> Result<RobotDescription, ImportError> {
    let doc = parse_document(text, path)?;
    let root = doc.root_element();
    let cx = XmlContext::new(&doc, path);
    if !root.has_tag_name("mujoco") {
        return Err(cx.invalid(root, "the root element is not <mujoco>"));
    }
    if let Some(n) = root.children().find(|n| n.has_tag_name("include")) {
        // The sentence used to stop at "pass the file it includes into".
        return Err(cx.invalid(
            n,
            &format!(
                "<include file=\"{}\"> is not supported: paste that file's content here in its place",
                n.attribute("file").unwrap_or_default()
            ),
        ));
    }
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut r = Reader {
        cx,
        doc: &doc,
        classes: BTreeMap::new(),
        degrees: true,
        eulerseq: "xyz".into(),
        mesh_dir: dir.clone(),
        meshes: BTreeMap::new(),
        links: Vec::new(),
        joints: Vec::new(),
        notes: Vec::new(),
    };
    for c in root.children().filter(|n| n.has_tag_name("compiler")) {
        if let Some(a) = c.attribute("angle") {
            r.degrees = match a {
                "degree" => true,
                "radian" => false,
                other => {
                    return Err(r
                        .cx
                        .invalid(c, &format!("angle=\"{other}\": degree or radian")))
                }
            };
        }
        if let Some(s) = c.attribute("eulerseq") {
            if s.len() != 3 || !s.chars().all(|ch| "xyzXYZ".contains(ch)) {
                return Err(r
                    .cx
                    .invalid(c, &format!("eulerseq=\"{s}\": three of x y z X Y Z")));
            }
            r.eulerseq = s.to_string();
        }
        if let Some(d) = c.attribute("assetdir") {
            r.mesh_dir = dir.join(d);
        }
        if let Some(d) = c.attribute("meshdir") {
            r.mesh_dir = dir.join(d);
        }
    }
    for d in root.children().filter(|n| n.has_tag_name("default")) {
        r.read_default(d, None)?;
    }
    for a in root.children().filter(|n| n.has_tag_name("asset")) {
        for m in a.children().filter(|n| n.has_tag_name("mesh")) {
            r.read_mesh_asset(m)?;
        }
    }
    let Some(world) = child(root, "worldbody") else {
        return Err(r.cx.invalid(root, "no <worldbody>"));
    };
    let tops: Vec<roxmltree::Node> = world
        .children()
        .filter(|n| n.has_tag_name("body"))
        .collect();
    let top = match tops.as_slice() {
        [one] => *one,
        [] => return Err(r.cx.invalid(world, "no body in <worldbody>")),
        _ => {
            return Err(r.cx.invalid(
                world,
                "several top-level bodies: a hand description has one base body",
            ))
        }
    };
    let root_name = body_name(top, 0);
    r.read_body(top, None, None)?;
    r.read_equalities(root)?;
    r.read_tendons(root)?;
    let name = root.attribute("model").unwrap_or("mjcf").to_string();
    Ok(RobotDescription {
        name,
        root: root_name,
        links: r.links,
        joints: r.joints,
        notes: r.notes,
    })
}

fn body_name(node: roxmltree::Node, index: usize) -> String {
    node.attribute("name")
        .map(str::to_string)
        .unwrap_or_else(|| format!("body{index}"))
}

impl<'a, 'input> Reader<'a, 'input> {
    fn read_default(
        &mut self,
        node: roxmltree::Node,
        parent: Option<&str>,
    ) -> Result<(), ImportError> {
        let name = node.attribute("class").unwrap_or("main").to_string();
        let mut class = DefaultClass {
            parent: parent.map(str::to_string),
            elements: BTreeMap::new(),
        };
        for e in node
            .children()
            .filter(|n| n.is_element() && !n.has_tag_name("default"))
        {
            let attrs: Attrs = e
                .attributes()
                .map(|a| (a.name().to_string(), a.value().to_string()))
                .collect();
            class
                .elements
                .insert(e.tag_name().name().to_string(), attrs);
        }
        self.classes.insert(name.clone(), class);
        for d in node.children().filter(|n| n.has_tag_name("default")) {
            self.read_default(d, Some(&name))?;
        }
        Ok(())
    }

    /// The attributes of element `node` after its class defaults (`class` attribute, else the
    /// inherited `childclass`, else "main"), its own attributes last.
    fn resolved(
        &self,
        node: roxmltree::Node,
        childclass: Option<&str>,
    ) -> Result<Attrs, ImportError> {
        let class = node.attribute("class").or(childclass).unwrap_or("main");
        if !self.classes.contains_key(class) && class != "main" {
            return Err(self
                .cx
                .invalid(node, &format!("class \"{class}\" is not defined")));
        }
        let mut chain = Vec::new();
        let mut cur = Some(class.to_string());
        while let Some(c) = cur {
            if chain.contains(&c) || chain.len() > 64 {
                break;
            }
            cur = self.classes.get(&c).and_then(|d| d.parent.clone());
            chain.push(c);
        }
        let tag = node.tag_name().name();
        let mut out = Attrs::new();
        for c in chain.iter().rev() {
            if let Some(a) = self.classes.get(c).and_then(|d| d.elements.get(tag)) {
                out.extend(a.clone());
            }
        }
        for a in node.attributes() {
            out.insert(a.name().to_string(), a.value().to_string());
        }
        Ok(out)
    }

    fn read_mesh_asset(&mut self, m: roxmltree::Node) -> Result<(), ImportError> {
        let a = self.resolved(m, None)?;
        let Some(file) = a.get("file") else {
            return Err(self
                .cx
                .invalid(m, "a mesh asset without a file is not supported"));
        };
        let name = a.get("name").cloned().unwrap_or_else(|| {
            Path::new(file)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        });
        let scale = match a.get("scale") {
            Some(s) => self.vec3(m, "scale", s)?,
            None => [1.0; 3],
        };
        self.meshes.insert(name, (self.mesh_dir.join(file), scale));
        Ok(())
    }

    fn vec3(&self, node: roxmltree::Node, what: &str, text: &str) -> Result<[f64; 3], ImportError> {
        numbers(text)
            .and_then(|v| <[f64; 3]>::try_from(v).ok())
            .ok_or_else(|| {
                self.cx.invalid(
                    node,
                    &format!("{what}=\"{text}\": expected 3 finite numbers"),
                )
            })
    }

    fn nums(&self, node: roxmltree::Node, what: &str, text: &str) -> Result<Vec<f64>, ImportError> {
        numbers(text).ok_or_else(|| {
            self.cx
                .invalid(node, &format!("{what}=\"{text}\": not finite numbers"))
        })
    }

    fn angle(&self, v: f64) -> f64 {
        if self.degrees {
            v.to_radians()
        } else {
            v
        }
    }

    /// The frame of an element from `pos` and one of `quat`, `axisangle`, `euler`, `xyaxes`,
    /// `zaxis`.
    fn frame(&self, node: roxmltree::Node, a: &Attrs) -> Result<Isometry3<f64>, ImportError> {
        let pos = match a.get("pos") {
            Some(p) => self.vec3(node, "pos", p)?,
            None => [0.0; 3],
        };
        let given: Vec<&str> = ["quat", "axisangle", "euler", "xyaxes", "zaxis"]
            .into_iter()
            .filter(|k| a.contains_key(*k))
            .collect();
        if given.len() > 1 {
            return Err(self.cx.invalid(
                node,
                &format!("several orientations given ({})", given.join(", ")),
            ));
        }
        let rot = match given.first().copied() {
            None => UnitQuaternion::identity(),
            Some("quat") => {
                let q = self.nums(node, "quat", &a["quat"])?;
                let [w, x, y, z] = <[f64; 4]>::try_from(q)
                    .map_err(|_| self.cx.invalid(node, "quat: expected 4 numbers (w x y z)"))?;
                let q = Quaternion::new(w, x, y, z);
                if q.norm() < 1e-12 {
                    return Err(self.cx.invalid(node, "quat: zero quaternion"));
                }
                UnitQuaternion::from_quaternion(q)
            }
            Some("axisangle") => {
                let v = self.nums(node, "axisangle", &a["axisangle"])?;
                let [x, y, z, t] = <[f64; 4]>::try_from(v)
                    .map_err(|_| self.cx.invalid(node, "axisangle: expected 4 numbers"))?;
                let axis = Unit::try_new(Vector3::new(x, y, z), 1e-12)
                    .ok_or_else(|| self.cx.invalid(node, "axisangle: zero axis"))?;
                UnitQuaternion::from_axis_angle(&axis, self.angle(t))
            }
            Some("euler") => {
                let e = self.vec3(node, "euler", &a["euler"])?;
                let mut r = UnitQuaternion::identity();
                for (ch, v) in self.eulerseq.chars().zip(e) {
                    let axis = match ch.to_ascii_lowercase() {
                        'x' => Vector3::x_axis(),
                        'y' => Vector3::y_axis(),
                        _ => Vector3::z_axis(),
                    };
                    let step = UnitQuaternion::from_axis_angle(&axis, self.angle(v));
                    r = if ch.is_ascii_lowercase() {
                        r * step
                    } else {
                        step * r
                    };
                }
                r
            }
            Some("xyaxes") => {
                let v = self.nums(node, "xyaxes", &a["xyaxes"])?;
                let v = <[f64; 6]>::try_from(v)
                    .map_err(|_| self.cx.invalid(node, "xyaxes: expected 6 numbers"))?;
                let x = Vector3::new(v[0], v[1], v[2]);
                let y = Vector3::new(v[3], v[4], v[5]);
                let x = x
                    .try_normalize(1e-12)
                    .ok_or_else(|| self.cx.invalid(node, "xyaxes: zero x"))?;
                let y = (y - x * x.dot(&y))
                    .try_normalize(1e-12)
                    .ok_or_else(|| self.cx.invalid(node, "xyaxes: y parallel to x"))?;
                let m = Matrix3::from_columns(&[x, y, x.cross(&y)]);
                UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
            }
            Some(_) => {
                let z = self.vec3(node, "zaxis", &a["zaxis"])?;
                let z = Vector3::from(z)
                    .try_normalize(1e-12)
                    .ok_or_else(|| self.cx.invalid(node, "zaxis: zero"))?;
                UnitQuaternion::rotation_between(&Vector3::z(), &z).unwrap_or_else(|| {
                    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
                })
            }
        };
        Ok(Isometry3::from_parts(
            Translation3::new(pos[0], pos[1], pos[2]),
            rot,
        ))
    }

    fn read_body(
        &mut self,
        body: roxmltree::Node,
        parent: Option<(&str, Isometry3<f64>)>,
        inherited: Option<&str>,
    ) -> Result<(), ImportError> {
        let name = body_name(body, self.links.len());
        if self.links.iter().any(|l| l.name == name) {
            return Err(self
                .cx
                .invalid(body, &format!("body name \"{name}\" used twice")));
        }
        let childclass = body
            .attribute("childclass")
            .or(inherited)
            .map(str::to_string);
        let cc = childclass.as_deref();
        let mut parts = Vec::new();
        for g in body.children().filter(|n| n.has_tag_name("geom")) {
            let a = self.resolved(g, cc)?;
            let off = |k: &str| a.get(k).is_some_and(|v| v.trim() == "0");
            if off("contype") && off("conaffinity") {
                continue;
            }
            match self.geom_part(g, &a)? {
                Some(p) => parts.push(p),
                // Dropped without a word before.
                None => self.notes.push(format!(
                    "{} geom (line {}) not fitted: it is a ground shape, not a hand part",
                    a.get("type").map_or("sphere", String::as_str),
                    line(self.doc, g)
                )),
            }
        }
        self.links.push(RobotLink {
            name: name.clone(),
            geometry: LinkGeometry { parts },
        });
        let joints: Vec<roxmltree::Node> = body
            .children()
            .filter(|n| n.has_tag_name("joint") || n.has_tag_name("freejoint"))
            .collect();
        if let Some((parent_name, parent_to_body)) = parent {
            match joints.as_slice() {
                [] => self.joints.push(RobotJoint {
                    name: format!("{name}_fixed"),
                    kind: JointType::Fixed,
                    parent: parent_name.to_string(),
                    child: name.clone(),
                    origin: parent_to_body,
                    axis: Vector3::z_axis(),
                    limits: [0.0, 0.0],
                    mimic: None,
                }),
                [j] => {
                    let joint = self.read_joint(*j, cc, parent_name, &name, parent_to_body)?;
                    self.joints.push(joint);
                }
                [_, second, ..] => {
                    return Err(self.cx.invalid(
                        *second,
                        &format!(
                            "body \"{name}\" has several joints; one joint per body is supported"
                        ),
                    ))
                }
            }
        } else if !joints.is_empty() {
            return Err(self
                .cx
                .invalid(joints[0], "the base body of a hand cannot have a joint"));
        } else if body.attribute("pos").is_some() || body.attribute("quat").is_some() {
            self.notes.push(format!(
                "the hand frame is body \"{name}\"'s frame; its pose in the world (line {}) is dropped",
                line(self.doc, body)
            ));
        }
        for b in body.children().filter(|n| n.has_tag_name("body")) {
            let a = self.resolved(b, cc)?;
            let frame = self.frame(b, &a)?;
            self.read_body(b, Some((&name, frame)), cc)?;
        }
        Ok(())
    }

    fn read_joint(
        &self,
        j: roxmltree::Node,
        childclass: Option<&str>,
        parent: &str,
        child_name: &str,
        origin: Isometry3<f64>,
    ) -> Result<RobotJoint, ImportError> {
        if j.has_tag_name("freejoint") {
            return Err(self.cx.invalid(j, "a free joint is not part of a hand"));
        }
        let a = self.resolved(j, childclass)?;
        let name = a
            .get("name")
            .cloned()
            .unwrap_or_else(|| format!("{child_name}_joint"));
        let kind = match a.get("type").map(String::as_str).unwrap_or("hinge") {
            "hinge" => JointType::Revolute,
            "slide" => JointType::Prismatic,
            other => {
                return Err(self.cx.invalid(
                    j,
                    &format!("joint \"{name}\": type \"{other}\" is not supported (hinge, slide)"),
                ))
            }
        };
        if let Some(p) = a.get("pos") {
            let p = self.vec3(j, "pos", p)?;
            if p.iter().any(|v| v.abs() > 1e-12) {
                return Err(self.cx.invalid(
                    j,
                    &format!("joint \"{name}\": pos {p:?} off the body origin is not supported"),
                ));
            }
        }
        let axis = match a.get("axis") {
            Some(t) => self.vec3(j, "axis", t)?,
            None => [0.0, 0.0, 1.0],
        };
        let axis = Unit::try_new(Vector3::from(axis), 1e-12)
            .ok_or_else(|| self.cx.invalid(j, &format!("joint \"{name}\": zero axis")))?;
        let limited = match a.get("limited").map(String::as_str) {
            Some("true") => true,
            Some("false") => false,
            _ => a.contains_key("range"),
        };
        let limits = if limited {
            let r = a.get("range").map(String::as_str).unwrap_or("0 0");
            let v = self.nums(j, "range", r)?;
            let [lo, hi] = <[f64; 2]>::try_from(v).map_err(|_| {
                self.cx
                    .invalid(j, &format!("joint \"{name}\": range needs 2 numbers"))
            })?;
            match kind {
                JointType::Revolute => [self.angle(lo), self.angle(hi)],
                _ => [lo, hi],
            }
        } else if kind == JointType::Revolute {
            [-std::f64::consts::PI, std::f64::consts::PI]
        } else {
            return Err(self
                .cx
                .invalid(j, &format!("slide joint \"{name}\" has no range")));
        };
        Ok(RobotJoint {
            name,
            kind,
            parent: parent.to_string(),
            child: child_name.to_string(),
            origin,
            axis,
            limits,
            mimic: None,
        })
    }

    fn geom_part(
        &self,
        g: roxmltree::Node,
        a: &Attrs,
    ) -> Result<Option<CollisionPart>, ImportError> {
        let kind = a.get("type").map(String::as_str).unwrap_or("sphere");
        let size = match a.get("size") {
            Some(s) => self.nums(g, "size", s)?,
            None => Vec::new(),
        };
        let need = |n: usize| -> Result<(), ImportError> {
            if size.len() >= n {
                Ok(())
            } else {
                Err(self
                    .cx
                    .invalid(g, &format!("a {kind} geom needs {n} size values")))
            }
        };
        // `fromto` gives the axis of a capsule, cylinder or box: the frame is at its middle
        // with z along it.
        let fromto = match a.get("fromto") {
            Some(t) => {
                let v = self.nums(g, "fromto", t)?;
                let v = <[f64; 6]>::try_from(v)
                    .map_err(|_| self.cx.invalid(g, "fromto: expected 6 numbers"))?;
                let p0 = Vector3::new(v[0], v[1], v[2]);
                let p1 = Vector3::new(v[3], v[4], v[5]);
                let d = p1 - p0;
                let rot =
                    UnitQuaternion::rotation_between(&Vector3::z(), &d).unwrap_or_else(|| {
                        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
                    });
                Some((
                    Isometry3::from_parts(Translation3::from(0.5 * (p0 + p1)), rot),
                    0.5 * d.norm(),
                ))
            }
            None => None,
        };
        let pose = match fromto {
            Some((f, _)) => f,
            None => self.frame(g, a)?,
        };
        let shape = match kind {
            "sphere" => {
                need(1)?;
                CollisionShape::Sphere { radius: size[0] }
            }
            "capsule" | "cylinder" => {
                let (radius, half_length) = match fromto {
                    Some((_, h)) => {
                        need(1)?;
                        (size[0], h)
                    }
                    None => {
                        need(2)?;
                        (size[0], size[1])
                    }
                };
                if kind == "capsule" {
                    CollisionShape::Capsule {
                        radius,
                        half_length,
                    }
                } else {
                    CollisionShape::Cylinder {
                        radius,
                        half_length,
                    }
                }
            }
            "box" => {
                need(3)?;
                CollisionShape::Cuboid {
                    half_extents: [size[0], size[1], size[2]],
                }
            }
            "mesh" => {
                let Some(m) = a.get("mesh") else {
                    return Err(self.cx.invalid(g, "a mesh geom without a mesh"));
                };
                let Some((file, scale)) = self.meshes.get(m) else {
                    return Err(self.cx.invalid(g, &format!("mesh \"{m}\" is not an asset")));
                };
                // The mesh file's own error names only it: say which geom wanted it.
                load_mesh_part(file, *scale).map_err(|e| self.cx.invalid(g, &e.to_string()))?
            }
            "plane" | "hfield" => return Ok(None),
            other => {
                return Err(self.cx.invalid(
                    g,
                    &format!(
                    "geom type \"{other}\" is not supported (sphere, capsule, cylinder, box, mesh)"
                ),
                ))
            }
        };
        Ok(Some(CollisionPart { shape, pose }))
    }

    fn read_equalities(&mut self, root: roxmltree::Node) -> Result<(), ImportError> {
        for eq in root.children().filter(|n| n.has_tag_name("equality")) {
            for e in eq.children().filter(|n| n.is_element()) {
                let a = self.resolved(e, None)?;
                if !e.has_tag_name("joint") {
                    self.notes.push(format!(
                        "equality <{}> (line {}) ignored: only joint couplings become mimics",
                        e.tag_name().name(),
                        line(self.doc, e)
                    ));
                    continue;
                }
                if a.get("active").is_some_and(|v| v == "false") {
                    continue;
                }
                let Some(j1) = a.get("joint1").cloned() else {
                    return Err(self.cx.invalid(e, "joint equality without joint1"));
                };
                let poly = match a.get("polycoef") {
                    Some(p) => self.nums(e, "polycoef", p)?,
                    None => vec![0.0, 1.0, 0.0, 0.0, 0.0],
                };
                let c = |i: usize| poly.get(i).copied().unwrap_or(0.0);
                let Some(j2) = a.get("joint2").cloned() else {
                    self.notes.push(format!(
                        "equality fixing \"{j1}\" at {} (line {}) ignored",
                        c(0),
                        line(self.doc, e)
                    ));
                    continue;
                };
                if (2..poly.len()).any(|i| c(i) != 0.0) {
                    self.notes.push(format!(
                        "equality \"{j1}\" = poly(\"{j2}\") (line {}) is not linear; linearised at 0 as {} + {}·{j2}",
                        line(self.doc, e),
                        c(0),
                        c(1)
                    ));
                }
                let Some(joint) = self.joints.iter_mut().find(|j| j.name == j1) else {
                    return Err(self
                        .cx
                        .invalid(e, &format!("joint1 \"{j1}\" is not a joint")));
                };
                joint.mimic = Some(Mimic {
                    joint: j2,
                    multiplier: c(1),
                    offset: c(0),
                });
            }
        }
        Ok(())
    }

    fn read_tendons(&mut self, root: roxmltree::Node) -> Result<(), ImportError> {
        for t in root.children().filter(|n| n.has_tag_name("tendon")) {
            for f in t.children().filter(|n| n.has_tag_name("fixed")) {
                let name = f.attribute("name").unwrap_or("(unnamed)").to_string();
                let mut terms = Vec::new();
                for j in f.children().filter(|n| n.has_tag_name("joint")) {
                    let a = self.resolved(j, None)?;
                    let Some(jn) = a.get("joint").cloned() else {
                        return Err(self.cx.invalid(j, "tendon joint without joint="));
                    };
                    let coef = match a.get("coef") {
                        Some(c) => self.nums(j, "coef", c)?.first().copied().unwrap_or(1.0),
                        None => 1.0,
                    };
                    terms.push((jn, coef));
                }
                let sum = terms
                    .iter()
                    .map(|(j, c)| format!("{c}·{j}"))
                    .collect::<Vec<_>>()
                    .join(" + ");
                let coupled = |n: &str, joints: &[RobotJoint]| {
                    joints.iter().any(|j| {
                        j.name == n && j.mimic.is_some()
                            || j.mimic.as_ref().is_some_and(|m| m.joint == n)
                    })
                };
                match terms.as_slice() {
                    [(a, ca), (b, cb)] if *cb != 0.0 => {
                        if coupled(a, &self.joints) || coupled(b, &self.joints) {
                            self.notes.push(format!(
                                "fixed tendon \"{name}\" ({sum}): its joints are already coupled; tendon ignored"
                            ));
                            continue;
                        }
                        let multiplier = ca / cb;
                        let Some(follower) = self.joints.iter_mut().find(|j| &j.name == b) else {
                            return Err(self.cx.invalid(f, &format!("tendon joint \"{b}\" is not a joint")));
                        };
                        follower.mimic = Some(Mimic {
                            joint: a.clone(),
                            multiplier,
                            offset: 0.0,
                        });
                        self.notes.push(format!(
                            "fixed tendon \"{name}\" ({sum}) has no mimic form; \"{b}\" now follows \"{a}\" (multiplier {multiplier})"
                        ));
                    }
                    _ => self.notes.push(format!(
                        "fixed tendon \"{name}\" ({sum}) ignored: only two-joint tendons become couplings"
                    )),
                }
            }
        }
        Ok(())
    }
}
