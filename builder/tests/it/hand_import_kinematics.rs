//! Forward kinematics of the imported hands against their robot descriptions.
//!
//! For random joint values, every link frame the hand model computes (root ← link) must equal
//! the frame composed here directly from the URDF or MJCF, to 1e-9. The composer in this file
//! shares no code with the importer: it reads the XML with `roxmltree`, builds rotations from
//! their formulas (URDF rpy = Rz·Ry·Rx, MJCF quaternion w x y z, Rodrigues for the joint
//! motion) and multiplies 4×4 homogeneous matrices. Couplings are checked the same way: the
//! description's (`<mimic>`, MJCF `<equality><joint>`) and the overlay's, read here.
//!
//! Both the shipped hand files (`data/hands/*.toml`, what users load) and a fresh import
//! (with a cheap fit, since only the kinematics are compared) are checked. Skipped with a
//! printed reason when `../shared/data` is absent.

use crate::imported_hands::{self, ImportedHandCase};
use graspdb_builder::hand::fitting::FitOptions;
use graspdb_builder::hand::import::{ImportOptions, Overlay};
use graspdb_builder::hand::HandKinematics;
use graspdb_schema::hand::HandModel;
use nalgebra::{Matrix3, Matrix4, Vector3};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const TOL: f64 = 1e-9;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Revolute,
    Prismatic,
    Fixed,
}

#[derive(Debug, Clone)]
struct DJoint {
    name: String,
    kind: Kind,
    parent: String,
    child: String,
    /// parent ← joint frame at zero value.
    origin: Matrix4<f64>,
    axis: Vector3<f64>,
    limits: [f64; 2],
}

/// A kinematic tree read straight from the file. `couplings` are (follower, leader,
/// multiplier, offset).
#[derive(Debug, Clone, Default)]
struct Desc {
    root: String,
    links: Vec<String>,
    joints: Vec<DJoint>,
    couplings: Vec<(String, String, f64, f64)>,
}

fn homogeneous(r: Matrix3<f64>, t: Vector3<f64>) -> Matrix4<f64> {
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(&t);
    m
}

fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Rodrigues: R = I + sin θ K + (1 − cos θ) K², K the cross-product matrix of the unit axis.
fn rodrigues(axis: &Vector3<f64>, theta: f64) -> Matrix3<f64> {
    let k = Matrix3::new(
        0.0, -axis.z, axis.y, axis.z, 0.0, -axis.x, -axis.y, axis.x, 0.0,
    );
    Matrix3::identity() + k * theta.sin() + k * k * (1.0 - theta.cos())
}

/// The rotation matrix of the quaternion w + xi + yj + zk, normalised first.
fn quat_matrix(w: f64, x: f64, y: f64, z: f64) -> Matrix3<f64> {
    let n = (w * w + x * x + y * y + z * z).sqrt();
    let (w, x, y, z) = (w / n, x / n, y / n, z / n);
    Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - z * w),
        2.0 * (x * z + y * w),
        2.0 * (x * y + z * w),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - x * w),
        2.0 * (x * z - y * w),
        2.0 * (y * z + x * w),
        1.0 - 2.0 * (x * x + y * y),
    )
}

fn nums(s: &str) -> Vec<f64> {
    s.split_whitespace()
        .map(|t| t.parse::<f64>().expect("a number"))
        .collect()
}

fn vec3(s: Option<&str>, default: [f64; 3]) -> Vector3<f64> {
    match s {
        Some(s) => {
            let v = nums(s);
            assert_eq!(v.len(), 3, "three numbers in {s:?}");
            Vector3::new(v[0], v[1], v[2])
        }
        None => Vector3::from(default),
    }
}

fn urdf(path: &Path) -> Desc {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let robot = doc.root_element();
    let mut d = Desc::default();
    for l in robot.children().filter(|n| n.has_tag_name("link")) {
        d.links.push(l.attribute("name").unwrap().to_string());
    }
    for j in robot.children().filter(|n| n.has_tag_name("joint")) {
        let el = |tag: &str| j.children().find(|n| n.has_tag_name(tag));
        let (t, rpy) = match el("origin") {
            Some(o) => (
                vec3(o.attribute("xyz"), [0.0; 3]),
                vec3(o.attribute("rpy"), [0.0; 3]),
            ),
            None => (Vector3::zeros(), Vector3::zeros()),
        };
        // Fixed axes X, Y, Z in turn: R = Rz(yaw) · Ry(pitch) · Rx(roll).
        let r = rot_z(rpy.z) * rot_y(rpy.y) * rot_x(rpy.x);
        let kind = match j.attribute("type").unwrap() {
            "revolute" | "continuous" => Kind::Revolute,
            "prismatic" => Kind::Prismatic,
            "fixed" => Kind::Fixed,
            other => panic!("joint type {other}"),
        };
        let limits = match el("limit") {
            Some(l) if kind != Kind::Fixed => [
                l.attribute("lower").map_or(0.0, |v| v.parse().unwrap()),
                l.attribute("upper").map_or(0.0, |v| v.parse().unwrap()),
            ],
            _ => [0.0, 0.0],
        };
        let name = j.attribute("name").unwrap().to_string();
        if let Some(m) = el("mimic") {
            d.couplings.push((
                name.clone(),
                m.attribute("joint").unwrap().to_string(),
                m.attribute("multiplier")
                    .map_or(1.0, |v| v.parse().unwrap()),
                m.attribute("offset").map_or(0.0, |v| v.parse().unwrap()),
            ));
        }
        d.joints.push(DJoint {
            name,
            kind,
            parent: el("parent").unwrap().attribute("link").unwrap().to_string(),
            child: el("child").unwrap().attribute("link").unwrap().to_string(),
            origin: homogeneous(r, t),
            axis: vec3(el("axis").and_then(|a| a.attribute("xyz")), [1.0, 0.0, 0.0]).normalize(),
            limits,
        });
    }
    d.root = d
        .links
        .iter()
        .find(|l| !d.joints.iter().any(|j| &j.child == *l))
        .unwrap()
        .clone();
    d
}

/// The joint attributes of MJCF default classes: class → (parent class, attributes).
type Classes = BTreeMap<String, (Option<String>, BTreeMap<String, String>)>;

fn mjcf_classes(node: roxmltree::Node, parent: Option<&str>, out: &mut Classes) {
    let name = node.attribute("class").unwrap_or("main").to_string();
    let mut attrs = BTreeMap::new();
    if let Some(j) = node.children().find(|n| n.has_tag_name("joint")) {
        for a in j.attributes() {
            attrs.insert(a.name().to_string(), a.value().to_string());
        }
    }
    out.insert(name.clone(), (parent.map(str::to_string), attrs));
    for c in node.children().filter(|n| n.has_tag_name("default")) {
        mjcf_classes(c, Some(&name), out);
    }
}

/// A joint's attributes: its class chain (outermost first), then its own.
fn joint_attrs(
    j: roxmltree::Node,
    childclass: Option<&str>,
    classes: &Classes,
) -> BTreeMap<String, String> {
    let mut chain = Vec::new();
    let mut cur = Some(
        j.attribute("class")
            .or(childclass)
            .unwrap_or("main")
            .to_string(),
    );
    while let Some(c) = cur {
        let entry = classes.get(&c);
        chain.push(c);
        cur = entry.and_then(|e| e.0.clone());
    }
    let mut out = BTreeMap::new();
    for c in chain.iter().rev() {
        if let Some((_, a)) = classes.get(c) {
            out.extend(a.clone());
        }
    }
    for a in j.attributes() {
        out.insert(a.name().to_string(), a.value().to_string());
    }
    out
}

fn mjcf_body(
    body: roxmltree::Node,
    parent: Option<&str>,
    childclass: Option<&str>,
    classes: &Classes,
    degrees: bool,
    d: &mut Desc,
) {
    let name = body.attribute("name").unwrap().to_string();
    let cc = body.attribute("childclass").or(childclass);
    for a in ["euler", "axisangle", "xyaxes", "zaxis"] {
        assert!(body.attribute(a).is_none(), "this composer reads quat only");
    }
    let t = vec3(body.attribute("pos"), [0.0; 3]);
    let q = body
        .attribute("quat")
        .map_or(vec![1.0, 0.0, 0.0, 0.0], nums);
    let origin = homogeneous(quat_matrix(q[0], q[1], q[2], q[3]), t);
    d.links.push(name.clone());
    if let Some(parent) = parent {
        let joints: Vec<_> = body
            .children()
            .filter(|n| n.has_tag_name("joint"))
            .collect();
        assert!(joints.len() <= 1);
        let joint = match joints.first() {
            None => DJoint {
                name: format!("{name} (fixed)"),
                kind: Kind::Fixed,
                parent: parent.to_string(),
                child: name.clone(),
                origin,
                axis: Vector3::z(),
                limits: [0.0, 0.0],
            },
            Some(j) => {
                let a = joint_attrs(*j, cc, classes);
                let kind = match a.get("type").map_or("hinge", String::as_str) {
                    "hinge" => Kind::Revolute,
                    "slide" => Kind::Prismatic,
                    other => panic!("joint type {other}"),
                };
                let r = a.get("range").map_or(vec![0.0, 0.0], |s| nums(s));
                let s = if degrees && kind == Kind::Revolute {
                    std::f64::consts::PI / 180.0
                } else {
                    1.0
                };
                DJoint {
                    name: a["name"].clone(),
                    kind,
                    parent: parent.to_string(),
                    child: name.clone(),
                    origin,
                    axis: vec3(a.get("axis").map(String::as_str), [0.0, 0.0, 1.0]).normalize(),
                    limits: [r[0] * s, r[1] * s],
                }
            }
        };
        d.joints.push(joint);
    } else {
        // The hand frame is the top body's own frame: its pose in the world is not part of it.
        d.root = name.clone();
    }
    for b in body.children().filter(|n| n.has_tag_name("body")) {
        mjcf_body(b, Some(&name), cc, classes, degrees, d);
    }
}

fn mjcf(path: &Path) -> Desc {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let root = doc.root_element();
    let degrees = root
        .children()
        .filter(|n| n.has_tag_name("compiler"))
        .all(|c| c.attribute("angle") != Some("radian"));
    let mut classes = Classes::new();
    for d in root.children().filter(|n| n.has_tag_name("default")) {
        mjcf_classes(d, None, &mut classes);
    }
    let world = root
        .children()
        .find(|n| n.has_tag_name("worldbody"))
        .unwrap();
    let top = world.children().find(|n| n.has_tag_name("body")).unwrap();
    let mut d = Desc::default();
    mjcf_body(top, None, None, &classes, degrees, &mut d);
    for eq in root.children().filter(|n| n.has_tag_name("equality")) {
        for e in eq.children().filter(|n| n.has_tag_name("joint")) {
            // joint1 = c0 + c1·joint2 + …; MuJoCo's default polycoef is 0 1 0 0 0.
            let c = e.attribute("polycoef").map_or(vec![0.0, 1.0], nums);
            d.couplings.push((
                e.attribute("joint1").unwrap().to_string(),
                e.attribute("joint2").unwrap().to_string(),
                c[1],
                c[0],
            ));
        }
    }
    d
}

/// Root ← link for every link of the description, for joint values by name.
fn compose(d: &Desc, q: &BTreeMap<String, f64>) -> BTreeMap<String, Matrix4<f64>> {
    let mut frames = BTreeMap::new();
    frames.insert(d.root.clone(), Matrix4::identity());
    // Repeat until every child is placed, whatever order the joints are listed in.
    for _ in 0..=d.joints.len() {
        for j in &d.joints {
            let Some(parent) = frames.get(&j.parent).copied() else {
                continue;
            };
            let v = q.get(&j.name).copied().unwrap_or(0.0);
            let motion = match j.kind {
                Kind::Revolute => homogeneous(rodrigues(&j.axis, v), Vector3::zeros()),
                Kind::Prismatic => homogeneous(Matrix3::identity(), j.axis * v),
                Kind::Fixed => Matrix4::identity(),
            };
            frames.insert(j.child.clone(), parent * j.origin * motion);
        }
    }
    frames
}

/// Deterministic uniform numbers in [0, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Compares the model's frames with the description's for `trials` random joint vectors.
fn check(tag: &str, model: &HandModel, d: &Desc, overlay: Option<&Overlay>, trials: usize) {
    // `resolve`: this compares frames only. A freshly imported model has no
    // `[[self_collision.allow]]` list yet, so `new` (which refuses self-penetrating preshapes,
    // issue 14) can refuse it before an overlay adds one.
    let kin = HandKinematics::resolve(model).unwrap_or_else(|e| panic!("{tag}: {e}"));
    // Every description joint between links the model keeps is in the model with the same
    // name; a link the model lacks hangs from its parent by a fixed joint (folded).
    for l in &d.links {
        if kin.link_index(l).is_none() {
            let j = d.joints.iter().find(|j| &j.child == l);
            assert!(
                j.is_some_and(|j| j.kind == Kind::Fixed),
                "{tag}: link {l} missing from the model but not fixed to its parent"
            );
        }
    }
    for j in d.joints.iter().filter(|j| j.kind != Kind::Fixed) {
        let i = kin
            .joint_index(&j.name)
            .unwrap_or_else(|| panic!("{tag}: joint {} missing", j.name));
        let mj = &kin.model().joints[i];
        assert_eq!(mj.limits, j.limits, "{tag}: limits of {}", j.name);
    }
    let mut couplings = d.couplings.clone();
    for c in overlay.map_or(&[][..], |o| &o.couplings[..]) {
        couplings.retain(|x| x.0 != c.joint);
        let m = &c.mimic;
        couplings.push((c.joint.clone(), m.joint.clone(), m.multiplier, m.offset));
    }
    let mut rng = Lcg(0x5eed ^ tag.len() as u64);
    for trial in 0..trials {
        let raw: Vec<f64> = kin
            .model()
            .joints
            .iter()
            .map(|j| j.limits[0] + (j.limits[1] - j.limits[0]) * rng.next())
            .collect();
        let q = kin.coupled(&raw);
        let by_name: BTreeMap<String, f64> = kin
            .model()
            .joints
            .iter()
            .zip(&q)
            .map(|(j, v)| (j.name.clone(), *v))
            .collect();
        for (follower, leader, m, off) in &couplings {
            let lo_hi = d
                .joints
                .iter()
                .find(|j| &j.name == follower)
                .unwrap()
                .limits;
            let want = (m * by_name[leader] + off).clamp(lo_hi[0], lo_hi[1]);
            assert!(
                (by_name[follower] - want).abs() <= TOL,
                "{tag}: {follower} = {} but {m}·{leader} + {off} = {want}",
                by_name[follower]
            );
        }
        let want = compose(d, &by_name);
        let got = kin.link_poses(&q);
        for (li, link) in kin.model().links.iter().enumerate() {
            let w = want.get(&link.name).unwrap_or_else(|| {
                panic!("{tag}: model link {} not in the description", link.name)
            });
            let g = got[li].to_homogeneous();
            let err = (g - w).abs().max();
            assert!(
                err <= TOL,
                "{tag} trial {trial}: link {} differs by {err:e}\nmodel {g}\ndescription {w}",
                link.name
            );
        }
    }
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn shipped(file: &str) -> HandModel {
    let path = repo().join("data/hands").join(file);
    HandModel::from_toml_str(&std::fs::read_to_string(&path).unwrap(), file)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Only the kinematics are compared: a coarse fit keeps the import quick.
fn cheap() -> ImportOptions {
    ImportOptions {
        fit: FitOptions {
            max_bodies: 1,
            fit_points: 60,
            selection_samples: 200,
            iou_samples: 200,
            surface_samples: 50,
            ..FitOptions::default()
        },
        ..ImportOptions::default()
    }
}

fn run(case: &ImportedHandCase) {
    let Some(path) = graspdb_fixtures::shared_data::shared_file(case.description) else {
        return;
    };
    let d = if case.urdf { urdf(&path) } else { mjcf(&path) };
    let ov = case.overlay();
    check(case.hand, &shipped(case.hand), &d, Some(&ov), 50);
    // A fresh import with the overlay, and one without it (only the description's own
    // couplings).
    for (what, ov, trials) in [("fresh import", Some(&ov), 50), ("no overlay", None, 20)] {
        let fresh = case
            .import(&path, ov, &cheap())
            .unwrap_or_else(|e| panic!("{} ({what}): {e}", case.description));
        let tag = format!("{} ({what})", case.hand);
        check(&tag, &fresh.model, &d, ov, trials);
    }
}

/// Each shipped imported hand in turn (every message names the hand).
#[test]
fn imported_hands_link_frames_match_the_description() {
    for case in &imported_hands::IMPORTED {
        run(case);
    }
}
