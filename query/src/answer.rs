//! Answering one request from an index: the one function the iceoryx2 server, the UDS
//! baseline and the tests share, so that every path returns the same grasps.

use crate::index::{GraspIndex, LookupError, Query};
use graspdb_schema::ipc::{
    QueryReply, QueryRequest, ReplyGrasp, Status, MAX_JOINTS, NAME_LEN, PROTOCOL_VERSION,
};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

/// Fills `out` (which the caller has zeroed: every entry past `count` stays zero) with the answer
/// to `req`. Never panics, whatever the request bytes: a malformed request gets `BadRequest` with
/// the field in `detail`, unknown names get their status, no index gets `NotReady`.
pub fn answer(index: Option<&GraspIndex>, req: &QueryRequest, out: &mut QueryReply) {
    out.version = PROTOCOL_VERSION;
    out.request_id = req.request_id;
    let v = match req.validate() {
        Ok(v) => v,
        Err(e) => {
            out.status = Status::BadRequest as u32;
            out.detail = e.code();
            return;
        }
    };
    let Some(index) = index else {
        out.status = Status::NotReady as u32;
        return;
    };
    out.generation = index.generation();
    let f = |a: [f32; 3]| Vector3::new(a[0] as f64, a[1] as f64, a[2] as f64);
    let [qx, qy, qz, qw] = v.object_rotation.map(|c| c as f64);
    let object_pose = Isometry3::from_parts(
        Translation3::from(f(v.object_translation)),
        UnitQuaternion::from_quaternion(Quaternion::new(qw, qx, qy, qz)),
    );
    let query = Query {
        object: v.object,
        hand: v.hand,
        preshape: v.preshape,
        stable_only: v.stable_only,
        min_epsilon: v.min_epsilon as f64,
        object_pose,
        approach: v.approach.map(|(axis, angle)| (f(axis), angle as f64)),
    };
    let sel = match index.select(&query) {
        Ok(s) => s,
        Err(e) => {
            out.status = match e {
                LookupError::UnknownObject => Status::UnknownObject,
                LookupError::UnknownHand => Status::UnknownHand,
                LookupError::UnknownPreshape => Status::UnknownPreshape,
                LookupError::Damaged => Status::Damaged,
            } as u32;
            return;
        }
    };
    let hand = sel.hand();
    out.status = Status::Ok as u32;
    out.joint_count = hand.joint_names.len().min(MAX_JOINTS) as u32;
    let mut count = 0usize;
    let mut matched = 0u32;
    for e in sel.iter() {
        matched += 1;
        if count >= v.k {
            continue;
        }
        let Some(slot) = out.grasps.get_mut(count) else {
            continue;
        };
        write_grasp(slot, count as u32, &sel, e);
        count += 1;
    }
    out.count = count as u32;
    out.matched = matched;
}

fn write_grasp(
    slot: &mut ReplyGrasp,
    rank: u32,
    sel: &crate::index::Selection<'_>,
    e: &crate::index::Entry,
) {
    let pose = sel.world_pose(e);
    let t = pose.translation.vector;
    let q = pose.rotation.coords; // [x, y, z, w] storage order in nalgebra
    slot.rank = rank;
    slot.preshape_index = e.preshape;
    if let Some(name) = sel.hand().preshapes.get(e.preshape as usize) {
        // Names longer than the field are cut, always leaving the NUL (index names come from
        // the store, which validated them; this only guards the layout).
        let n = name.len().min(NAME_LEN - 1);
        if let (Some(dst), Some(src)) = (slot.preshape.get_mut(..n), name.as_bytes().get(..n)) {
            dst.copy_from_slice(src);
        }
    }
    slot.translation = [t.x as f32, t.y as f32, t.z as f32];
    slot.rotation = [q.x as f32, q.y as f32, q.z as f32, q.w as f32];
    for (dst, src) in slot.joints.iter_mut().zip(sel.joints(e)) {
        *dst = *src as f32;
    }
    slot.dissimilarity = e.dissimilarity as f32;
    slot.epsilon = e.epsilon as f32;
    slot.stable = e.stable as u32;
    slot.contact_count = e.contact_count;
    slot.grasp_id = e.source;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::index::tests::{grasp, input};
    use graspdb_schema::ipc::{RequestError, FLAG_STABLE_ONLY};

    fn ask(index: Option<&GraspIndex>, req: &QueryRequest) -> QueryReply {
        let mut out = QueryReply::empty(0, Status::Ok);
        answer(index, req, &mut out);
        out
    }

    #[test]
    fn answers_k_best_with_world_poses() {
        let mut g = grasp("narrow", 0.5, 0.2, 0.3);
        g.pose.translation = [0.0, 0.1, 0.0];
        let idx = GraspIndex::build(input(vec![grasp("wide", 0.1, 0.1, 0.0), g])).unwrap();
        let mut req = QueryRequest::new(42, "mug", 1).unwrap();
        req.object_translation = [1.0, 0.0, 0.0];
        let r = ask(Some(&idx), &req);
        assert_eq!(r.status(), Some(Status::Ok));
        assert_eq!(
            (r.request_id, r.generation, r.count, r.matched),
            (42, 3, 1, 2)
        );
        let g0 = &r.grasps[0];
        assert_eq!(g0.preshape_name(), Some("narrow"));
        assert_eq!(g0.preshape_index, 1);
        assert_eq!(g0.translation, [1.0, 0.1, 0.0]);
        assert_eq!(g0.joints(r.joint_count), &[0.3f32]);
        assert_eq!((g0.epsilon, g0.stable), (0.5, 1));
        assert_eq!(r.grasps[1], QueryReply::empty(0, Status::Ok).grasps[1]);
    }

    #[test]
    fn statuses_for_bad_and_unknown() {
        let idx = GraspIndex::build(input(vec![grasp("wide", 0.1, 0.1, 0.0)])).unwrap();
        let req = QueryRequest::new(1, "mug", 3).unwrap();
        assert_eq!(ask(None, &req).status(), Some(Status::NotReady));
        let mut r = req;
        r.k = 0;
        let rep = ask(Some(&idx), &r);
        assert_eq!(rep.status(), Some(Status::BadRequest));
        assert_eq!(rep.detail, RequestError::K.code());
        let r = QueryRequest::new(1, "cup", 3).unwrap();
        assert_eq!(ask(Some(&idx), &r).status(), Some(Status::UnknownObject));
        let mut r = req;
        r.hand = graspdb_schema::ipc::write_name("barrett").unwrap();
        assert_eq!(ask(Some(&idx), &r).status(), Some(Status::UnknownHand));
        let mut r = req;
        r.flags = FLAG_STABLE_ONLY;
        r.min_epsilon = 0.5;
        let rep = ask(Some(&idx), &r);
        assert_eq!((rep.status(), rep.count), (Some(Status::Ok), 0));
    }
}
