//! `query --via-service` without the transport: the shared-memory request for an
//! [`ObjectGrasps`] lookup and a [`Filter`], and the join of the server's reply with the
//! stored records (the reply carries no contacts or bodies).

use crate::json::GraspJson;
use crate::lookup::{grasp_json, Filter, ObjectGrasps};
use graspdb_schema::ipc::{
    self, QueryReply, QueryRequest, Status, FLAG_APPROACH_CONE, FLAG_STABLE_ONLY,
};
use graspdb_schema::Pose;
use nalgebra::Isometry3;

/// Why a service query could not be made or joined.
#[derive(Debug, thiserror::Error)]
pub enum ServiceFailure {
    #[error("-k must be in 1..={max} through the service", max = ipc::MAX_K)]
    BadK,
    #[error("{what} `{name}` is longer than {max} bytes", max = ipc::NAME_LEN - 1)]
    NameTooLong { what: &'static str, name: String },
    #[error("the service answered {0}")]
    Status(String),
    #[error(
        "the service answered from generation {served} but the store is at generation {store}, \
         so its contacts and bodies cannot be joined; retry once both serve the same generation"
    )]
    Generation { served: u64, store: u64 },
    #[error(
        "the service serves another store (store id {served}) than --store (store id {store}): \
         its grasp ids do not name this store's grasps; ask the server of this store (--service), \
         or restart it on this store"
    )]
    ForeignStore { served: String, store: String },
    #[error(
        "the service's grasp {rank} names grasp id {id} ({preshape}) of ({object}, {hand}), \
         which the store's generation {generation} does not hold"
    )]
    UnknownId {
        rank: usize,
        id: u64,
        preshape: String,
        object: String,
        hand: String,
        generation: u64,
    },
}

/// The request for the `k` best grasps of `og` (its object and hand) under `filter`.
pub fn request(
    og: &ObjectGrasps,
    filter: &Filter,
    k: usize,
) -> Result<QueryRequest, ServiceFailure> {
    if k == 0 || k > ipc::MAX_K {
        return Err(ServiceFailure::BadK);
    }
    let too_long = |what, name: &str| ServiceFailure::NameTooLong {
        what,
        name: name.to_string(),
    };
    let object = &og.object.name;
    let mut req =
        QueryRequest::new(1, object, k as u32).ok_or_else(|| too_long("object name", object))?;
    req.hand =
        ipc::write_name(&og.hand.name).ok_or_else(|| too_long("hand name", &og.hand.name))?;
    if let Some(p) = &filter.preshape {
        req.preshape = ipc::write_name(p).ok_or_else(|| too_long("preshape name", p))?;
    }
    if filter.stable_only {
        req.flags |= FLAG_STABLE_ONLY;
    }
    if let Some(m) = filter.min_epsilon {
        req.min_epsilon = m as f32;
    }
    let t = filter.object_pose.translation.vector;
    let q = filter.object_pose.rotation.coords;
    req.object_translation = [t.x as f32, t.y as f32, t.z as f32];
    req.object_rotation = [q.x as f32, q.y as f32, q.z as f32, q.w as f32];
    if let Some((axis, angle)) = filter.approach {
        req.flags |= FLAG_APPROACH_CONE;
        req.approach_axis = [axis.x as f32, axis.y as f32, axis.z as f32];
        req.approach_max_angle = angle as f32;
    }
    Ok(req)
}

/// Joins each reply grasp with its stored record by `grasp_id`. The reply's own values (pose
/// in the world, joints, Ds, ε, stable, preshape) are kept, in f32; contacts and bodies come
/// from the store, moved to the world (`world`, as the store path does). Refused when the
/// service serves another store (its store id differs: checked first, whatever the status,
/// since a foreign store's "unknown object" says nothing about this one), answered an error,
/// answered from another generation than the store's, or with an id that names no stored grasp
/// of the same preshape.
pub fn join_reply(
    og: &ObjectGrasps,
    reply: &QueryReply,
    world: Option<&Isometry3<f64>>,
) -> Result<Vec<GraspJson>, ServiceFailure> {
    // All zero: a server with nothing loaded (status 4), reported as that status below.
    if reply.store_id != [0; 16] && reply.store_id != og.store_id.0 {
        return Err(ServiceFailure::ForeignStore {
            served: graspdb_store::StoreId(reply.store_id).to_string(),
            store: og.store_id.to_string(),
        });
    }
    if reply.status() != Some(Status::Ok) {
        let what = reply.status().map_or("unknown status", |s| s.as_str());
        // `detail` means a refused field with status 3 and a damaged record with status 6.
        let detail = match reply.status() {
            Some(Status::BadRequest) => {
                ipc::RequestError::from_code(reply.detail).map(|e| format!(": {e}"))
            }
            Some(Status::Damaged) => {
                ipc::DamagedRecord::from_code(reply.detail).map(|r| format!(": {}", r.as_str()))
            }
            _ => None,
        }
        .unwrap_or_default();
        return Err(ServiceFailure::Status(format!("{what}{detail}")));
    }
    if reply.generation != og.generation {
        return Err(ServiceFailure::Generation {
            served: reply.generation,
            store: og.generation,
        });
    }
    let n = reply.joint_count;
    let f = |a: &[f32]| a.iter().map(|&v| v as f64).collect::<Vec<f64>>();
    let mut out = Vec::with_capacity(reply.grasps().len());
    for (rank, g) in reply.grasps().iter().enumerate() {
        let preshape = g.preshape_name().unwrap_or("");
        // grasp_id = (preshape index, position among that preshape's stored grasps).
        let (pi, position) = ipc::split_grasp_id(g.grasp_id);
        let record = og
            .hand
            .preshapes
            .get(pi as usize)
            .filter(|p| p.name == preshape)
            .and_then(|p| {
                og.grasps
                    .iter()
                    .filter(|r| r.preshape == p.name)
                    .nth(position as usize)
            });
        let Some(record) = record else {
            return Err(ServiceFailure::UnknownId {
                rank,
                id: g.grasp_id,
                preshape: preshape.to_string(),
                object: og.object.name.clone(),
                hand: og.hand.name.clone(),
                generation: og.generation,
            });
        };
        let mut j = grasp_json(rank, record, &og.hand, world);
        if let (Ok(translation), Ok(rotation)) =
            (f(&g.translation).try_into(), f(&g.rotation).try_into())
        {
            j.pose = Pose {
                translation,
                rotation,
            };
        }
        j.joints = og
            .hand
            .joints
            .iter()
            .map(|jt| jt.name.clone())
            .zip(f(g.joints(n)))
            .collect();
        j.dissimilarity = g.dissimilarity as f64;
        j.epsilon = g.epsilon as f64;
        j.stable = g.stable != 0;
        j.grasp_id = Some(g.grasp_id);
        j.approach = f(&g.approach).try_into().ok();
        out.push(j);
    }
    Ok(out)
}
