//! The contact-zone centre (paper §III-A): the hand-mesh vertex on the palmar surface closest
//! to the anchor point (by default the centre of the middle finger's middle phalanx).

use super::{HandError, HandKinematics};
use crate::mesh::SurfaceMesh;
use nalgebra::{Point3, Unit, Vector3};

/// A vertex counts as palmar when its outward normal is within about 45° of the anchor's
/// palmar direction (cosine ≥ this).
pub const PALMAR_COS: f64 = 0.7;

/// The anchor point and palmar direction of the hand's contact zone in the root frame.
pub fn anchor(kin: &HandKinematics, joints: &[f64]) -> (Point3<f64>, Unit<Vector3<f64>>) {
    let cz = &kin.model().contact_zone;
    let pose = kin
        .link_index(&cz.link)
        .and_then(|i| kin.link_poses(joints).get(i).copied())
        .unwrap_or_else(nalgebra::Isometry3::identity);
    let [px, py, pz] = cz.point;
    let [dx, dy, dz] = cz.palmar;
    (
        pose * Point3::new(px, py, pz),
        Unit::new_normalize(pose.rotation * Vector3::new(dx, dy, dz)),
    )
}

/// Index and outward unit normal of the palmar vertex closest to the anchor.
pub fn contact_centre(
    kin: &HandKinematics,
    joints: &[f64],
    mesh: &SurfaceMesh,
) -> Result<(u32, Vector3<f64>), HandError> {
    let (point, palmar) = anchor(kin, joints);
    mesh.positions
        .iter()
        .zip(&mesh.normals)
        .enumerate()
        .filter(|(_, (_, n))| n.dot(&palmar) >= PALMAR_COS)
        .map(|(i, (p, n))| (i, (p - point).norm_squared(), *n))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _, n)| (i as u32, n))
        .ok_or_else(|| HandError::NoPalmarVertex {
            link: kin.model().contact_zone.link.clone(),
        })
}
