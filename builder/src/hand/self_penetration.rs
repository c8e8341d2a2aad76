//! The hand model's self-collision rule (design.md, hand model): in every named preshape, the
//! bodies of links that no joint joins directly (and that the file does not allow to touch)
//! overlap by at most [`SELF_PENETRATION_LIMIT`]. A preshape that breaks it is refused, naming
//! the preshape, the two links and the depth.

use super::kinematics::HandKinematics;
use crate::collision::{deepest_self_overlap, HandBody, SelfCollisionPairs, SuperellipsoidShape};
use graspdb_schema::HandModelError;

/// Deepest overlap (m) tolerated between two bodies of links that must stay apart: the
/// penetration tolerance of the final configuration (0.5 mm).
pub const SELF_PENETRATION_LIMIT: f64 = 0.0005;

/// The hand's bodies in the root frame at `joints`, as the collision model takes them.
pub fn root_bodies(kin: &HandKinematics, joints: &[f64]) -> Vec<HandBody> {
    kin.bodies(joints)
        .into_iter()
        .map(|b| HandBody {
            link: b.link,
            pose: b.pose,
            shape: SuperellipsoidShape::from(&b.shape),
        })
        .collect()
}

/// Checks every preshape of `kin` against [`SELF_PENETRATION_LIMIT`].
pub fn check_preshapes(kin: &HandKinematics) -> Result<(), HandModelError> {
    let model = kin.model();
    let pairs = SelfCollisionPairs::new(model);
    let link_name = |l: u16| {
        model
            .links
            .get(usize::from(l))
            .map_or("?", |l| l.name.as_str())
    };
    for (pi, p) in model.preshapes.iter().enumerate() {
        let Ok(q) = kin.preshape(&p.name) else {
            continue;
        };
        let bodies = root_bodies(kin, &q);
        if let Some(o) = deepest_self_overlap(&bodies, &pairs, None, SELF_PENETRATION_LIMIT) {
            if o.depth > SELF_PENETRATION_LIMIT {
                return Err(HandModelError::Invalid {
                    field: format!("preshapes[{pi}] \"{}\"", p.name),
                    reason: format!(
                        "links \"{}\" and \"{}\" overlap by {:.2} mm (more than {} mm); \
                         re-pose the preshape, or list the pair in [[self_collision.allow]] \
                         if they may touch",
                        link_name(o.links.0),
                        link_name(o.links.1),
                        o.depth * 1e3,
                        SELF_PENETRATION_LIMIT * 1e3
                    ),
                });
            }
        }
    }
    Ok(())
}
