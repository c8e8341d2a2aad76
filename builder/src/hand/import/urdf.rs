//! URDF reader (ROS `urdf` XML): links with their collision geometry, and revolute,
//! continuous, prismatic and fixed joints with `<mimic>` couplings.
//!
//! Conventions (ROS REP 103 and the URDF spec): lengths in metres, angles in radians;
//! `origin rpy` is roll–pitch–yaw about the fixed axes X, then Y, then Z (R = Rz·Ry·Rx);
//! the joint axis defaults to (1, 0, 0); box sizes are full lengths, cylinder `length` is the
//! full length along z; a continuous joint is revolute over [−π, π]. Mesh `filename` is
//! relative to the URDF file, `file://` absolute, or `package://NAME/…` resolved through the
//! package directories given, else the nearest enclosing directory called NAME.

use super::robot::{RobotDescription, RobotJoint, RobotLink};
use super::xml::{attr, attr_f64, attr_vec, child, line, parse_document, XmlContext};
use super::{load_mesh_part, ImportError, PackageDirs};
use crate::hand::fitting::{CollisionPart, CollisionShape, LinkGeometry};
use graspdb_schema::hand::{JointType, Mimic};
use nalgebra::{Isometry3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};
use std::path::Path;

/// Reads a URDF file.
pub fn read_urdf(path: &Path, packages: &PackageDirs) -> Result<RobotDescription, ImportError> {
    let text = std::fs::read_to_string(path).map_err(|source| ImportError::Io {
        file: path.display().to_string(),
        message: source.to_string(),
    })?;
    parse_urdf(&text, path, packages)
}

/// Parses URDF text; `path` locates relative mesh files and names the file in errors.
pub fn parse_urdf(
    text: &str,
    path: &Path,
    packages: &PackageDirs,
) -> Result<RobotDescription, ImportError> {
    let doc = parse_document(text, path)?;
    let cx = XmlContext::new(&doc, path);
    let robot = doc.root_element();
    if !robot.has_tag_name("robot") {
        return Err(cx.invalid(robot, "the root element is not <robot>"));
    }
    let name = robot.attribute("name").unwrap_or("robot").to_string();
    let dir = path.parent().unwrap_or(Path::new("."));

    let mut links = Vec::new();
    let mut notes = Vec::new();
    for link in robot.children().filter(|n| n.has_tag_name("link")) {
        let lname = attr(&cx, link, "name")?.to_string();
        // Only <collision> is fitted: <visual> meshes are often detailed or decorative. A link
        // that has only <visual> gets no bodies, which the user must hear about (before, it
        // went silently, and a description without any <collision> made a hand of nothing).
        let has = |tag: &str| link.children().any(|n| n.has_tag_name(tag));
        if has("visual") && !has("collision") {
            notes.push(format!(
                "link \"{lname}\" (line {}) has <visual> but no <collision> geometry: it gets no bodies",
                line(&doc, link)
            ));
        }
        let mut parts = Vec::new();
        for col in link.children().filter(|n| n.has_tag_name("collision")) {
            let pose = origin(&cx, child(col, "origin"))?;
            let Some(geom) = child(col, "geometry") else {
                return Err(cx.invalid(col, "<collision> without <geometry>"));
            };
            let Some(shape) = geom.children().find(|n| n.is_element()) else {
                return Err(cx.invalid(geom, "<geometry> is empty"));
            };
            let part = match shape.tag_name().name() {
                "box" => {
                    let s = attr_vec::<3>(&cx, shape, "size")?;
                    CollisionShape::Cuboid {
                        half_extents: s.map(|v| 0.5 * v),
                    }
                }
                "cylinder" => CollisionShape::Cylinder {
                    radius: attr_f64(&cx, shape, "radius")?,
                    half_length: 0.5 * attr_f64(&cx, shape, "length")?,
                },
                "capsule" => CollisionShape::Capsule {
                    radius: attr_f64(&cx, shape, "radius")?,
                    half_length: 0.5 * attr_f64(&cx, shape, "length")?,
                },
                "sphere" => CollisionShape::Sphere {
                    radius: attr_f64(&cx, shape, "radius")?,
                },
                "mesh" => {
                    let file =
                        resolve_uri(&cx, shape, attr(&cx, shape, "filename")?, dir, packages)?;
                    let scale = match shape.attribute("scale") {
                        Some(_) => attr_vec::<3>(&cx, shape, "scale")?,
                        None => [1.0; 3],
                    };
                    // The mesh file's own error names only it: say which link wanted it.
                    load_mesh_part(&file, scale).map_err(|e| cx.invalid(shape, &e.to_string()))?
                }
                other => {
                    return Err(cx.invalid(shape, &format!("unknown geometry <{other}>")));
                }
            };
            parts.push(CollisionPart { shape: part, pose });
        }
        links.push(RobotLink {
            name: lname,
            geometry: LinkGeometry { parts },
        });
    }

    let mut joints = Vec::new();
    for j in robot.children().filter(|n| n.has_tag_name("joint")) {
        let jname = attr(&cx, j, "name")?.to_string();
        let kind = match attr(&cx, j, "type")? {
            "revolute" | "continuous" => JointType::Revolute,
            "prismatic" => JointType::Prismatic,
            "fixed" => JointType::Fixed,
            other => {
                return Err(cx.invalid(
                    j,
                    &format!("joint \"{jname}\": type \"{other}\" is not supported (revolute, continuous, prismatic, fixed)"),
                ))
            }
        };
        let link_of = |tag: &str| -> Result<String, ImportError> {
            let n = child(j, tag)
                .ok_or_else(|| cx.invalid(j, &format!("joint \"{jname}\" has no <{tag}>")))?;
            Ok(attr(&cx, n, "link")?.to_string())
        };
        let axis = match child(j, "axis") {
            Some(a) => attr_vec::<3>(&cx, a, "xyz")?,
            None => [1.0, 0.0, 0.0],
        };
        let axis = Unit::try_new(Vector3::from(axis), 1e-12)
            .ok_or_else(|| cx.invalid(j, &format!("joint \"{jname}\": zero axis")))?;
        let limits = match (attr(&cx, j, "type")?, child(j, "limit")) {
            ("fixed", _) => [0.0, 0.0],
            ("continuous", _) => [-std::f64::consts::PI, std::f64::consts::PI],
            (_, Some(l)) => [
                l.attribute("lower")
                    .map_or(Ok(0.0), |_| attr_f64(&cx, l, "lower"))?,
                l.attribute("upper")
                    .map_or(Ok(0.0), |_| attr_f64(&cx, l, "upper"))?,
            ],
            (_, None) => {
                return Err(cx.invalid(j, &format!("joint \"{jname}\" has no <limit>")));
            }
        };
        let mimic = match child(j, "mimic") {
            Some(m) => Some(Mimic {
                joint: attr(&cx, m, "joint")?.to_string(),
                multiplier: m
                    .attribute("multiplier")
                    .map_or(Ok(1.0), |_| attr_f64(&cx, m, "multiplier"))?,
                offset: m
                    .attribute("offset")
                    .map_or(Ok(0.0), |_| attr_f64(&cx, m, "offset"))?,
            }),
            None => None,
        };
        let (parent, child_link) = (link_of("parent")?, link_of("child")?);
        joints.push((
            line(&doc, j),
            RobotJoint {
                name: jname,
                kind,
                parent,
                child: child_link,
                origin: origin(&cx, child(j, "origin"))?,
                axis,
                limits,
                mimic,
            },
        ));
    }

    // The root is the one link that is no joint's child; joints are ordered parents first.
    let roots: Vec<&RobotLink> = links
        .iter()
        .filter(|l| !joints.iter().any(|(_, j)| j.child == l.name))
        .collect();
    let root = match roots.as_slice() {
        [one] => one.name.clone(),
        [] => return Err(cx.invalid(robot, "every link is a joint's child (a cycle)")),
        many => {
            let names: Vec<&str> = many.iter().map(|l| l.name.as_str()).collect();
            return Err(cx.invalid(
                robot,
                &format!(
                    "several root links ({}): the links do not form one tree",
                    names.join(", ")
                ),
            ));
        }
    };
    let mut ordered = Vec::with_capacity(joints.len());
    let mut frontier = vec![root.clone()];
    while let Some(link) = frontier.pop() {
        for (_, j) in joints.iter().filter(|(_, j)| j.parent == link) {
            ordered.push(j.clone());
            frontier.push(j.child.clone());
        }
    }
    if ordered.len() != joints.len() {
        let (l, j) = joints
            .iter()
            .find(|(_, j)| !ordered.iter().any(|o| o.name == j.name))
            .map(|(l, j)| (*l, j.name.clone()))
            .unwrap_or((0, String::new()));
        return Err(ImportError::Invalid {
            file: path.display().to_string(),
            line: l,
            reason: format!("joint \"{j}\" is not reachable from the root link \"{root}\""),
        });
    }
    Ok(RobotDescription {
        name,
        root,
        links,
        joints: ordered,
        notes,
    })
}

/// `<origin xyz rpy>` as parent ← child; identity when absent.
fn origin(cx: &XmlContext, node: Option<roxmltree::Node>) -> Result<Isometry3<f64>, ImportError> {
    let Some(n) = node else {
        return Ok(Isometry3::identity());
    };
    let xyz = match n.attribute("xyz") {
        Some(_) => attr_vec::<3>(cx, n, "xyz")?,
        None => [0.0; 3],
    };
    let rpy = match n.attribute("rpy") {
        Some(_) => attr_vec::<3>(cx, n, "rpy")?,
        None => [0.0; 3],
    };
    Ok(Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        rpy_rotation(rpy),
    ))
}

/// Fixed-axis roll, pitch, yaw: R = Rz(yaw) · Ry(pitch) · Rx(roll).
pub fn rpy_rotation(rpy: [f64; 3]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]))
}

/// A mesh URI as a path: `package://NAME/rest`, `file:///abs`, or relative to `dir`.
fn resolve_uri(
    cx: &XmlContext,
    node: roxmltree::Node,
    uri: &str,
    dir: &Path,
    packages: &PackageDirs,
) -> Result<std::path::PathBuf, ImportError> {
    if let Some(rest) = uri.strip_prefix("package://") {
        let (pkg, sub) = rest.split_once('/').unwrap_or((rest, ""));
        if let Some(base) = packages.get(pkg) {
            return Ok(base.join(sub));
        }
        // The nearest enclosing directory named like the package, or holding its package.xml.
        let mut cur = Some(dir);
        while let Some(d) = cur {
            if d.file_name().is_some_and(|n| n == pkg) || package_xml_names(d, pkg) {
                return Ok(d.join(sub));
            }
            cur = d.parent();
        }
        return Err(cx.invalid(
            node,
            &format!("cannot resolve \"{uri}\": no enclosing directory is package \"{pkg}\"; pass --package-dir {pkg}=DIR"),
        ));
    }
    if let Some(abs) = uri.strip_prefix("file://") {
        return Ok(std::path::PathBuf::from(abs));
    }
    Ok(dir.join(uri))
}

/// True when `dir/package.xml` declares `<name>pkg</name>`.
fn package_xml_names(dir: &Path, pkg: &str) -> bool {
    std::fs::read_to_string(dir.join("package.xml"))
        .map(|t| t.contains(&format!("<name>{pkg}</name>")))
        .unwrap_or(false)
}
