//! Robot descriptions (URDF, MJCF) turned into hand models: the kinematic tree keeps the
//! description's base frame and its link and joint names; fixed joints are folded into their
//! parent; couplings become mimics; each link's collision geometry becomes superellipsoids
//! through [`crate::hand::fitting`]; what the description does not say comes from an
//! [`overlay::Overlay`] or is derived:
//! - palm: the base link; palmar direction: from the palm origin towards the mean leaf-link
//!   origin at zero joint values;
//! - fingers: each chain from the palm to a leaf link, with its free joints (not coupled, not
//!   fixed), closing by increasing values;
//! - preshapes `open`, `half`, `closed`: every finger joint at its opening limit, midway, and
//!   at its closing limit; other joints at 0 clamped into their limits;
//! - contact zone: on the palm, at the centre of its palmar face.

pub mod collada;
pub mod mjcf;
pub mod overlay;
pub mod robot;
pub mod urdf;
mod xml;

pub use overlay::Overlay;
pub use robot::{RobotDescription, RobotJoint, RobotLink};

use crate::hand::fitting::{fit_link, CollisionShape, FitError, FitOptions, FitReport};
use graspdb_schema::hand::{
    Closing, ContactZone, Finger, HandModel, Joint, JointType, Link, Mimic, Preshape,
};
use graspdb_schema::HandModelError;
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `package://NAME/…` → directory, from `--package-dir NAME=DIR`.
pub type PackageDirs = BTreeMap<String, PathBuf>;

/// Why a description could not become a hand. Every variant names the file, and where it can
/// the line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ImportError {
    #[error("{file}: {message}")]
    Io { file: String, message: String },
    #[error("{file}: not well-formed XML: {message}")]
    Xml { file: String, message: String },
    #[error("{file}:{line}: {reason}")]
    Invalid {
        file: String,
        line: u32,
        reason: String,
    },
    #[error("{0}")]
    Mesh(String),
    #[error("overlay {file}: {message}")]
    Overlay { file: String, message: String },
    #[error("link \"{link}\": {source}")]
    Fit { link: String, source: FitError },
    #[error("the imported hand is not valid: {0}")]
    Hand(#[from] HandModelError),
    /// No link has collision geometry (URDF `<collision>`, MJCF geoms with contacts on).
    #[error(
        "none of the {links} links has collision geometry (URDF <collision>, or an MJCF geom whose contype/conaffinity are not both 0): the hand would have no bodies"
    )]
    NoGeometry { links: usize },
    /// An error found after reading (fitting, validation) that does not itself name the
    /// description file; [`import_urdf`] and [`import_mjcf`] add it.
    #[error("{file}: {inner}")]
    InFile {
        file: String,
        inner: Box<ImportError>,
    },
}

impl ImportError {
    /// `self`, naming `path` when it names no file of its own.
    fn in_file(self, path: &Path) -> ImportError {
        match self {
            ImportError::Fit { .. } | ImportError::Hand(_) | ImportError::NoGeometry { .. } => {
                ImportError::InFile {
                    file: path.display().to_string(),
                    inner: Box::new(self),
                }
            }
            other => other,
        }
    }
}

/// Settings of an import.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ImportOptions {
    pub packages: PackageDirs,
    pub fit: FitOptions,
}

/// One link's fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinkFit {
    pub link: String,
    #[serde(flatten)]
    pub report: FitReport,
}

/// The line a hand file's header (and the import example) gives each link's fit.
impl std::fmt::Display for LinkFit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let r = &self.report;
        write!(
            f,
            "fit {}: {} bodies ({}), volume IoU {:.3}, largest surface distance {:.4} m",
            self.link,
            r.bodies,
            r.methods.join(", "),
            r.volume_iou,
            r.max_surface_distance
        )
    }
}

/// An imported hand: the validated model, the fit of every link that has collision geometry,
/// and what the importer did that the user should know.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedHand {
    pub model: HandModel,
    pub fits: Vec<LinkFit>,
    pub notes: Vec<String>,
}

impl ImportedHand {
    /// The smallest volume IoU over the fitted links (1 when none has geometry).
    pub fn worst_iou(&self) -> f64 {
        self.fits
            .iter()
            .map(|f| f.report.volume_iou)
            .fold(1.0, f64::min)
    }

    /// The hand file: a header comment (source, notes, fit per link) and the model as TOML.
    pub fn to_toml(&self, source: &str) -> Result<String, ImportError> {
        let body = toml::to_string(&self.model).map_err(|e| ImportError::Overlay {
            file: source.to_string(),
            message: format!("cannot write the hand as TOML: {e}"),
        })?;
        let mut out = format!(
            "# {} — imported by `graspdb hand-import` from {source}.\n\
             # Frames, link and joint names are the description's; joint values are rad, or m\n\
             # for prismatic joints.\n",
            self.model.name
        );
        for n in &self.notes {
            out.push_str(&format!("# note: {n}\n"));
        }
        for f in &self.fits {
            out.push_str(&format!("# {f}\n"));
        }
        out.push('\n');
        out.push_str(&body);
        Ok(out)
    }
}

/// Reads the triangle mesh at `path` (COLLADA, OBJ, STL, PLY or OFF), scaled per axis.
pub(crate) fn load_mesh_part(path: &Path, scale: [f64; 3]) -> Result<CollisionShape, ImportError> {
    let is_dae = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("dae"));
    let (positions, triangles) = if is_dae {
        collada::read_collada(path)?
    } else {
        let m = crate::mesh::io::load_mesh(path).map_err(|e| ImportError::Mesh(e.to_string()))?;
        (m.mesh.positions, m.mesh.triangles)
    };
    let positions = positions
        .into_iter()
        .map(|p| Point3::new(p.x * scale[0], p.y * scale[1], p.z * scale[2]))
        .collect();
    Ok(CollisionShape::Mesh {
        positions,
        triangles,
    })
}

/// Reads a URDF file and imports it (see the module doc).
pub fn import_urdf(
    path: &Path,
    overlay: Option<&Overlay>,
    opts: &ImportOptions,
) -> Result<ImportedHand, ImportError> {
    let desc = urdf::read_urdf(path, &opts.packages)?;
    import_description(desc, overlay, opts).map_err(|e| e.in_file(path))
}

/// Reads an MJCF file and imports it (see the module doc).
pub fn import_mjcf(
    path: &Path,
    overlay: Option<&Overlay>,
    opts: &ImportOptions,
) -> Result<ImportedHand, ImportError> {
    let desc = mjcf::read_mjcf(path)?;
    import_description(desc, overlay, opts).map_err(|e| e.in_file(path))
}

/// A short name for store keys and the command line: lower case, `[a-z0-9_]`.
fn short_name(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    let s = s.trim_matches('_').to_string();
    if s.is_empty() {
        "hand".into()
    } else {
        s
    }
}

/// Turns a description into a validated hand model (see the module doc).
pub fn import_description(
    mut desc: RobotDescription,
    overlay: Option<&Overlay>,
    opts: &ImportOptions,
) -> Result<ImportedHand, ImportError> {
    let empty = Overlay::default();
    let ov = overlay.unwrap_or(&empty);
    let mut notes = std::mem::take(&mut desc.notes);
    for (child, parent) in desc.fold_fixed() {
        notes.push(format!("fixed link \"{child}\" folded into \"{parent}\""));
    }
    // Overlay couplings replace the description's for the same joint.
    for c in &ov.couplings {
        let Some(j) = desc.joints.iter_mut().find(|j| j.name == c.joint) else {
            return Err(ImportError::Overlay {
                file: ov.origin.clone(),
                message: format!(
                    "couplings: joint \"{}\" is not a joint of the hand (joints: {})",
                    c.joint,
                    names(desc.joints.iter().map(|j| j.name.as_str()))
                ),
            });
        };
        j.mimic = Some(c.mimic.clone());
    }
    resolve_mimic_chains(&mut desc.joints, &mut notes);

    let mut fit_opts = opts.fit.clone();
    if let Some(f) = &ov.fit {
        if let Some(v) = f.max_bodies {
            fit_opts.max_bodies = v;
        }
        if let Some(v) = f.split_below_iou {
            fit_opts.split_below_iou = v;
        }
        if let Some(v) = f.edge_exponent {
            fit_opts.edge_exponent = v;
        }
    }
    // Links with the same collision geometry (a hand's fingers share their meshes) are fitted
    // once: the fit is deterministic, so each copy would come out the same.
    let mut unique: Vec<&crate::hand::fitting::LinkGeometry> = Vec::new();
    let slot: Vec<Option<usize>> = desc
        .links
        .iter()
        .map(|l| {
            if l.geometry.parts.is_empty() {
                return None;
            }
            Some(match unique.iter().position(|g| **g == l.geometry) {
                Some(i) => i,
                None => {
                    unique.push(&l.geometry);
                    unique.len() - 1
                }
            })
        })
        .collect();
    if unique.is_empty() {
        // A hand of no bodies has no surface: every later step (hand mesh, matching) would
        // fail far from the cause, so the import refuses it here.
        return Err(ImportError::NoGeometry {
            links: desc.links.len(),
        });
    }
    let fitted: Vec<Result<_, FitError>> =
        unique.par_iter().map(|g| fit_link(g, &fit_opts)).collect();
    let mut links = Vec::with_capacity(desc.links.len());
    let mut fits = Vec::new();
    for (l, s) in desc.links.iter().zip(&slot) {
        let Some(&i) = s.as_ref() else {
            links.push(Link {
                name: l.name.clone(),
                bodies: Vec::new(),
            });
            continue;
        };
        let Some(result) = fitted.get(i) else {
            continue;
        };
        let (bodies, report) = result.clone().map_err(|source| ImportError::Fit {
            link: l.name.clone(),
            source,
        })?;
        links.push(Link {
            name: l.name.clone(),
            bodies,
        });
        fits.push(LinkFit {
            link: l.name.clone(),
            report,
        });
    }

    let joints: Vec<Joint> = desc
        .joints
        .iter()
        .map(|j| Joint {
            name: j.name.clone(),
            kind: j.kind,
            parent: j.parent.clone(),
            child: j.child.clone(),
            origin: graspdb_schema::Pose::from_isometry(&j.origin),
            axis: [j.axis.x, j.axis.y, j.axis.z],
            limits: j.limits,
            mimic: j.mimic.clone(),
        })
        .collect();

    let palm = ov.palm.clone().unwrap_or_else(|| desc.root.clone());
    if !desc.links.iter().any(|l| l.name == palm) {
        return Err(ImportError::Overlay {
            file: ov.origin.clone(),
            message: format!(
                "palm \"{palm}\" is not a link of the hand (links: {})",
                names(desc.links.iter().map(|l| l.name.as_str()))
            ),
        });
    }
    let fingers = if ov.fingers.is_empty() {
        derived_fingers(&desc, &palm)
    } else {
        ov.fingers.clone()
    };
    let palmar = match ov.palmar {
        Some(p) => p,
        None => {
            let p = derived_palmar(&desc, &palm);
            notes.push(format!(
                "palmar direction derived as [{:.3}, {:.3}, {:.3}] in \"{palm}\" (towards the leaf links); give `palmar` in an overlay to set it",
                p[0], p[1], p[2]
            ));
            p
        }
    };
    let contact_zone = match &ov.contact_zone {
        Some(cz) => cz.clone(),
        None => {
            let link = links.iter().find(|l| l.name == palm);
            ContactZone {
                link: palm.clone(),
                point: palmar_face_centre(link.map_or(&[][..], |l| &l.bodies), palmar),
                palmar,
            }
        }
    };
    let preshapes = if ov.preshapes.is_empty() {
        derived_preshapes(&desc, &fingers)
    } else {
        ov.preshapes.clone()
    };
    let model = HandModel {
        name: short_name(ov.name.as_deref().unwrap_or(&desc.name)),
        description: ov
            .description
            .clone()
            .unwrap_or_else(|| format!("{} imported from its robot description", desc.name)),
        root: desc.root.clone(),
        links,
        joints,
        fingers,
        preshapes,
        contact_zone,
        self_collision: ov.self_collision.clone().unwrap_or_default(),
    };
    model.validate()?;
    let mut model = model;
    model.normalise();
    Ok(ImportedHand { model, fits, notes })
}

/// `names` as a comma-separated list, for errors that refuse a name.
fn names<'a>(names: impl Iterator<Item = &'a str>) -> String {
    names.collect::<Vec<_>>().join(", ")
}

/// A mimic whose leader is itself coupled follows the leader's leader instead (composition of
/// the two linear maps), since the hand model allows no chains.
fn resolve_mimic_chains(joints: &mut [RobotJoint], notes: &mut Vec<String>) {
    for _ in 0..joints.len() {
        let mut changed = false;
        for i in 0..joints.len() {
            let Some(m) = joints[i].mimic.clone() else {
                continue;
            };
            let Some(lead) = joints
                .iter()
                .find(|j| j.name == m.joint)
                .and_then(|j| j.mimic.clone())
            else {
                continue;
            };
            notes.push(format!(
                "\"{}\" followed \"{}\", itself coupled to \"{}\": it now follows \"{}\" directly",
                joints[i].name, m.joint, lead.joint, lead.joint
            ));
            joints[i].mimic = Some(Mimic {
                joint: lead.joint,
                multiplier: m.multiplier * lead.multiplier,
                offset: m.multiplier * lead.offset + m.offset,
            });
            changed = true;
        }
        if !changed {
            break;
        }
    }
}

/// Links below `palm` that have no child joint.
fn leaves<'a>(desc: &'a RobotDescription, palm: &str) -> Vec<Vec<&'a RobotJoint>> {
    let mut chains = Vec::new();
    let mut stack: Vec<(String, Vec<&RobotJoint>)> = vec![(palm.to_string(), Vec::new())];
    while let Some((link, chain)) = stack.pop() {
        let children: Vec<&RobotJoint> = desc.joints.iter().filter(|j| j.parent == link).collect();
        if children.is_empty() {
            if !chain.is_empty() {
                chains.push(chain);
            }
            continue;
        }
        for j in children {
            let mut c = chain.clone();
            c.push(j);
            stack.push((j.child.clone(), c));
        }
    }
    chains.reverse();
    chains
}

fn derived_fingers(desc: &RobotDescription, palm: &str) -> Vec<Finger> {
    let mut taken = std::collections::BTreeSet::new();
    let mut out = Vec::new();
    for chain in leaves(desc, palm) {
        let joints: Vec<String> = chain
            .iter()
            .filter(|j| j.mimic.is_none() && j.kind != JointType::Fixed)
            .map(|j| j.name.clone())
            .filter(|n| taken.insert(n.clone()))
            .collect();
        if joints.is_empty() {
            continue;
        }
        let name = chain.last().map(|j| j.child.clone()).unwrap_or_default();
        out.push(Finger {
            name,
            joints,
            closes: Closing::Increasing,
        });
    }
    out
}

fn derived_palmar(desc: &RobotDescription, palm: &str) -> [f64; 3] {
    let frames = desc.link_frames(&BTreeMap::new());
    let Some(palm_frame) = frames.get(palm) else {
        return [0.0, 0.0, 1.0];
    };
    let mut sum = Vector3::zeros();
    for chain in leaves(desc, palm) {
        if let Some(f) = chain.last().and_then(|j| frames.get(&j.child)) {
            sum += (palm_frame.inverse() * f).translation.vector;
        }
    }
    match sum.try_normalize(1e-9) {
        Some(v) => [v.x, v.y, v.z],
        None => [0.0, 0.0, 1.0],
    }
}

/// The centre of the palm bodies' box, moved to its face on the palmar side.
fn palmar_face_centre(
    bodies: &[graspdb_schema::hand::Superellipsoid],
    palmar: [f64; 3],
) -> [f64; 3] {
    let posed: Vec<crate::hand::superellipsoid::PosedSuperellipsoid> = bodies
        .iter()
        // Fitted bodies always carry valid poses; one that did not would simply not count.
        .filter_map(|b| {
            Some(crate::hand::superellipsoid::PosedSuperellipsoid::new(
                b,
                &b.pose.to_isometry()?,
            ))
        })
        .collect();
    let Some((lo, hi)) = posed
        .iter()
        .map(|p| p.aabb())
        .reduce(|(a, b), (c, d)| (a.inf(&c), b.sup(&d)))
    else {
        return [0.0; 3];
    };
    let c = nalgebra::center(&lo, &hi);
    let half = (hi - lo) * 0.5;
    let n = Vector3::from(palmar)
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::z);
    let reach = n.x.abs() * half.x + n.y.abs() * half.y + n.z.abs() * half.z;
    let p = c + n * reach;
    [p.x, p.y, p.z]
}

fn derived_preshapes(desc: &RobotDescription, fingers: &[Finger]) -> Vec<Preshape> {
    let limits: BTreeMap<&str, [f64; 2]> = desc
        .joints
        .iter()
        .map(|j| (j.name.as_str(), j.limits))
        .collect();
    let mut out = Vec::new();
    for (name, t) in [("open", 0.0), ("half", 0.5), ("closed", 1.0)] {
        let mut joints = BTreeMap::new();
        for f in fingers {
            for j in &f.joints {
                let Some(&[lo, hi]) = limits.get(j.as_str()) else {
                    continue;
                };
                let (open, close) = match f.closes {
                    Closing::Increasing => (lo, hi),
                    Closing::Decreasing => (hi, lo),
                };
                joints.insert(j.clone(), open + t * (close - open));
            }
        }
        out.push(Preshape {
            name: name.to_string(),
            description: format!(
                "finger joints {:.0} % of the way from open to closed",
                t * 100.0
            ),
            joints,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A palm and a two-link finger of boxes (primitives: no mesh fit). The overlay's allowed
    /// pairs must reach the hand model and survive its TOML.
    const URDF: &str = r#"<robot name="t">
      <link name="palm"><collision><geometry><box size="0.04 0.04 0.01"/></geometry></collision></link>
      <link name="a"><collision><origin xyz="0 0 0.009"/><geometry><box size="0.01 0.01 0.02"/></geometry></collision></link>
      <link name="b"><collision><origin xyz="0 0 0.009"/><geometry><box size="0.01 0.01 0.02"/></geometry></collision></link>
      <joint name="ja" type="revolute"><parent link="palm"/><child link="a"/><origin xyz="0.012 0 0.005"/><axis xyz="0 1 0"/><limit lower="0" upper="1"/></joint>
      <joint name="jb" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 0.02"/><axis xyz="0 1 0"/><limit lower="0" upper="1"/></joint>
    </robot>"#;

    #[test]
    fn overlay_self_collision_pairs_reach_the_hand_file() {
        let desc = urdf::parse_urdf(URDF, Path::new("t.urdf"), &PackageDirs::new()).unwrap();
        let ov = Overlay::from_toml_str(
            "[[self_collision.allow]]\nlinks = [\"palm\", \"b\"]\n",
            "t.overlay.toml",
        )
        .unwrap();
        let hand = import_description(desc, Some(&ov), &ImportOptions::default()).unwrap();
        let allow = &hand.model.self_collision.allow;
        assert_eq!(allow.len(), 1);
        assert_eq!(allow[0].links, ["palm".to_string(), "b".to_string()]);
        let text = hand.to_toml("t.urdf").unwrap();
        let back = graspdb_schema::HandModel::from_toml_str(&text, "t.toml").unwrap();
        assert_eq!(back.self_collision, hand.model.self_collision);
    }

    #[test]
    fn overlay_refuses_an_unknown_self_collision_key() {
        for text in [
            "[self_collision]\nallowed = []\n",
            "[[self_collision.allow]]\nlinks = [\"a\", \"b\"]\nwhy = \"x\"\n",
        ] {
            let err = Overlay::from_toml_str(text, "o.toml")
                .unwrap_err()
                .to_string();
            assert!(err.contains("unknown field"), "{err}");
        }
    }
}
