//! Placements for a parallel-jaw gripper, which the paper's matching (§IV) cannot make. The
//! paper places a hand where its concave palm-and-finger patch fits a convex object patch, so
//! that the hand envelops the object. A parallel jaw envelops nothing: it holds an object
//! between two small flat pads, and every patch of R = 30 mm on a 17 mm pad is convex, so the
//! QSD filter keeps almost no object patch (docs/design/matching.md §7). What a jaw needs of
//! an object is an antipodal pair: two surface points whose chord lies inside both friction
//! cones and is no longer than the jaw opens (Nguyen's two-finger force closure, the
//! candidate rule of GPD and Dex-Net). So for a parallel jaw each described sample p, with
//! outward normal n, is paired with the point q where the ray from p along −n leaves the
//! object; the pair is kept when q's outward normal is within atan μ of that ray and |pq| is
//! at most the open jaw's width. Each kept pair gives [`APPROACHES`] placements: the jaw axis
//! along pq, the grip centre on the chord's midpoint, and the palm on one of the directions
//! around the chord, starting from the patch's λmin. The final configuration then runs as for
//! any hand (palm adjustment, [`crate::adjustment::parallel_jaw`]'s centring, closing, ε).
//!
//! `HandPlacement::dissimilarity` of such a placement is the pair's antipodal angle (rad,
//! between q's normal and the chord), which ranks them as Ds ranks matched ones: smaller is
//! better.

use crate::adjustment::parallel_jaw::JawGrip;
use crate::collision::convert::{point_to_parry, vector_from_parry, vector_to_parry};
use crate::collision::ObjectModel;
use graspdb_schema::grasp::HandPlacement;
use graspdb_schema::{PatchDescriptor, Pose};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::query::{Ray, RayCullingMode};

/// Palm directions tried around each antipodal chord (every 45°).
pub const APPROACHES: usize = 8;

/// Every antipodal placement of `grip` on the object, from its described samples, sorted by
/// antipodal angle (ties by sample, then approach). `friction` is μ.
pub fn antipodal_placements(
    object: &ObjectModel,
    descriptors: &[PatchDescriptor],
    grip: &JawGrip,
    friction: f64,
) -> Vec<HandPlacement> {
    let cone = friction.max(0.0).atan();
    let hand_frame = frame(&grip.axis, &grip.approach);
    let mut out = Vec::new();
    for (i, d) in descriptors.iter().enumerate() {
        let p = Point3::from(d.position);
        let Some(n) = Vector3::from(d.frame[2]).try_normalize(1e-12) else {
            continue;
        };
        // λmin, made exactly perpendicular to the chord (−n).
        let lambda = Vector3::from(d.frame[0]);
        let Some(e1) = (lambda - n * lambda.dot(&n)).try_normalize(1e-9) else {
            continue;
        };
        let Some((width, exit)) = chord(object, &p, &-n, grip.width) else {
            continue;
        };
        let angle = exit.dot(&-n).clamp(-1.0, 1.0).acos();
        if angle > cone {
            continue;
        }
        let mid = p - n * (0.5 * width);
        let e2 = (-n).cross(&e1);
        for k in 0..APPROACHES {
            let t = std::f64::consts::TAU * k as f64 / APPROACHES as f64;
            let approach = e1 * t.cos() + e2 * t.sin();
            let object_frame = frame(&-n, &approach);
            let rotation = object_frame * hand_frame.transpose();
            let rotation =
                UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(rotation));
            let pose = Isometry3::from_parts(
                Translation3::from(mid.coords - rotation * grip.centre.coords),
                rotation,
            );
            out.push(HandPlacement {
                sample: i as u32,
                pose: Pose::from_isometry(&pose),
                dissimilarity: angle,
                shape_index: d.shape_index,
                symmetry_distance: d.symmetry_distance,
            });
        }
    }
    // Stable: equal angles keep sample then approach order.
    out.sort_by(|a, b| a.dissimilarity.total_cmp(&b.dissimilarity));
    out
}

/// The columns (axis, approach, axis × approach) of a right-handed frame.
fn frame(axis: &Vector3<f64>, approach: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::from_columns(&[*axis, *approach, axis.cross(approach)])
}

/// Where the ray from surface point `p` along unit `dir` (into the object) leaves it: the
/// chord length and the outward unit normal there, when that is within `max` of `p`.
fn chord(
    object: &ObjectModel,
    p: &Point3<f64>,
    dir: &Vector3<f64>,
    max: f64,
) -> Option<(f64, Vector3<f64>)> {
    let ray = Ray::new(point_to_parry(p), vector_to_parry(dir));
    // Only faces the ray leaves through: the faces around p itself face the other way.
    let hit =
        object
            .trimesh
            .cast_local_ray_with_culling(&ray, max, RayCullingMode::IgnoreFrontfaces)?;
    let normal = vector_from_parry(hit.normal).try_normalize(1e-12)?;
    // Outward at the exit: along the ray.
    let normal = if normal.dot(dir) < 0.0 {
        -normal
    } else {
        normal
    };
    (hit.time_of_impact > 1e-9).then_some((hit.time_of_impact, normal))
}
