//! Answering one request from an index: the one function the iceoryx2 server, the UDS
//! baseline and the tests share, so that every path returns the same grasps.

use crate::index::{GraspIndex, HandEntry, LookupError, Query};
use graspdb_schema::ipc::{
    self, DamagedRecord, HandDescription, QueryReply, QueryRequest, ReplyGrasp, RequestError,
    RequestKind, Status, ValidKind, ValidRequest, MAX_JOINTS, MAX_LINKS, MAX_PRESHAPES,
    PROTOCOL_VERSION,
};
use nalgebra::Vector3;

/// Fills `out` (which the caller has zeroed: every entry past `count` stays zero) with the answer
/// to `req`. Never panics, whatever the request bytes: a malformed request gets `BadRequest` with
/// the field in `detail`, unknown names get their status, no index gets `NotReady`. Every reply
/// of a server with an index carries that index's generation and store identity, whatever its
/// status, so a client can always tell which store answered.
pub fn answer(index: Option<&GraspIndex>, req: &QueryRequest, out: &mut QueryReply) {
    out.version = PROTOCOL_VERSION;
    out.request_id = req.request_id;
    out.generation = index.map_or(0, |i| i.generation());
    out.store_id = index.map_or([0; 16], |i| i.store_id());
    let valid = match req.validate_kind() {
        Ok(v) => v,
        Err(e) => {
            out.status = Status::BadRequest as u32;
            out.detail = e.code();
            return;
        }
    };
    let Some(index) = index else {
        out.status = Status::NotReady as u32;
        if let ValidKind::DescribeHand { .. } = valid {
            out.kind = RequestKind::DescribeHand as u32;
        }
        return;
    };
    match valid {
        ValidKind::Grasps(v) => answer_grasps(index, &v, out),
        ValidKind::DescribeHand { hand } => {
            out.kind = RequestKind::DescribeHand as u32;
            if index.hand_is_damaged(hand) {
                out.status = Status::Damaged as u32;
                out.detail = DamagedRecord::Hand as u32;
                return;
            }
            match index.hand(hand) {
                Some(h) => {
                    out.status = Status::Ok as u32;
                    out.joint_count = h.joint_names.len().min(MAX_JOINTS) as u32;
                    describe(h, out.hand_mut());
                }
                None => out.status = Status::UnknownHand as u32,
            }
        }
    }
}

fn answer_grasps(index: &GraspIndex, v: &ValidRequest<'_>, out: &mut QueryReply) {
    // `validate` has checked and normalised the pose, so this cannot fail; it is not unwrapped
    // so that no request can reach a panic.
    let Some(object_pose) = v.object_pose.to_isometry() else {
        out.status = Status::BadRequest as u32;
        out.detail = RequestError::Rotation.code();
        return;
    };
    let query = Query {
        object: v.object,
        hand: v.hand,
        preshape: v.preshape,
        stable_only: v.stable_only,
        min_epsilon: v.min_epsilon as f64,
        object_pose,
        approach: v
            .approach
            .map(|(axis, angle)| (Vector3::from(axis.map(f64::from)), angle as f64)),
    };
    let sel = match index.select(&query) {
        Ok(s) => s,
        Err(e) => {
            out.status = match e {
                LookupError::UnknownObject => Status::UnknownObject,
                LookupError::UnknownHand => Status::UnknownHand,
                LookupError::UnknownPreshape => Status::UnknownPreshape,
                LookupError::DamagedGrasps
                | LookupError::DamagedHand
                | LookupError::DamagedObject => Status::Damaged,
            } as u32;
            out.detail = e.damaged_record().map_or(0, |r| r as u32);
            return;
        }
    };
    let hand = sel.hand();
    out.status = Status::Ok as u32;
    out.joint_count = hand.joint_names.len().min(MAX_JOINTS) as u32;
    let mut count = 0usize;
    let mut matched = 0u32;
    let slots = out.all_grasps_mut();
    for e in sel.iter() {
        matched += 1;
        if count >= v.k {
            continue;
        }
        let Some(slot) = slots.get_mut(count) else {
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
    let a = sel.world_approach(e);
    slot.grasp_id = e.grasp_id;
    slot.rank = rank;
    slot.preshape_index = e.preshape;
    if let Some(name) = sel.hand().preshapes.get(e.preshape as usize) {
        ipc::write_name_cut(&mut slot.preshape, name);
    }
    slot.translation = [t.x as f32, t.y as f32, t.z as f32];
    slot.rotation = ipc::canonical_quaternion([q.x, q.y, q.z, q.w]).map(|c| c as f32);
    for (dst, src) in slot.joints.iter_mut().zip(sel.joints(e)) {
        *dst = *src as f32;
    }
    slot.dissimilarity = e.dissimilarity as f32;
    slot.epsilon = e.epsilon as f32;
    slot.stable = e.stable as u32;
    slot.contact_count = e.contact_count;
    slot.approach = [a.x as f32, a.y as f32, a.z as f32];
}

/// Writes a hand's description in wire order: joints as in the model (the order of
/// `ReplyGrasp::joints`), preshapes as in the model (`ReplyGrasp::preshape_index`), links.
fn describe(hand: &HandEntry, out: &mut HandDescription) {
    let m = &hand.model;
    ipc::write_name_cut(&mut out.name, &m.name);
    ipc::write_name_cut(&mut out.root_link, &m.root);
    out.joint_count = m.joints.len() as u32;
    out.preshape_count = m.preshapes.len() as u32;
    out.link_count = m.links.len() as u32;
    for (dst, j) in out.joints.iter_mut().zip(&m.joints) {
        ipc::write_name_cut(&mut dst.name, &j.name);
        dst.joint_type = match j.kind {
            graspdb_schema::JointType::Revolute => ipc::JOINT_REVOLUTE,
            graspdb_schema::JointType::Prismatic => ipc::JOINT_PRISMATIC,
            graspdb_schema::JointType::Fixed => ipc::JOINT_FIXED,
        };
        dst.lower = j.limits[0] as f32;
        dst.upper = j.limits[1] as f32;
        dst.mimic = -1;
        dst.mimic_multiplier = 0.0;
        dst.mimic_offset = 0.0;
        if let Some(mm) = &j.mimic {
            if let Some(leader) = m.joints.iter().position(|x| x.name == mm.joint) {
                dst.mimic = leader as i32;
                dst.mimic_multiplier = mm.multiplier as f32;
                dst.mimic_offset = mm.offset as f32;
            }
        }
    }
    for (dst, p) in out
        .preshapes
        .iter_mut()
        .zip(&m.preshapes)
        .take(MAX_PRESHAPES)
    {
        ipc::write_name_cut(dst, &p.name);
    }
    for (dst, l) in out.links.iter_mut().zip(&m.links).take(MAX_LINKS) {
        ipc::write_name_cut(dst, &l.name);
    }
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
        let g0 = &r.grasps()[0];
        assert_eq!(g0.preshape_name(), Some("narrow"));
        assert_eq!(g0.preshape_index, 1);
        assert_eq!(g0.translation, [1.0, 0.1, 0.0]);
        assert_eq!(g0.joints(r.joint_count), &[0.3f32]);
        assert_eq!((g0.epsilon, g0.stable), (0.5, 1));
        assert_eq!(r.all_grasps()[1], ReplyGrasp::ZERO);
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

    /// Regression: a damaged object record failed the whole index load; now only that object
    /// is refused, with status 6 (damaged), not 1 (unknown).
    #[test]
    fn a_damaged_object_gets_status_damaged() {
        let mut inp = input(vec![grasp("wide", 0.1, 0.1, 0.0)]);
        inp.damaged_objects.push(crate::index::RefusedRecord {
            name: "cup".into(),
            reason: "checksum mismatch".into(),
        });
        let idx = GraspIndex::build(inp).unwrap();
        let rep = ask(Some(&idx), &QueryRequest::new(1, "cup", 3).unwrap());
        assert_eq!((rep.status(), rep.count), (Some(Status::Damaged), 0));
        assert_eq!(
            rep.detail,
            DamagedRecord::Object as u32,
            "detail names the record"
        );
        let rep = ask(Some(&idx), &QueryRequest::new(1, "mug", 3).unwrap());
        assert_eq!((rep.status(), rep.count), (Some(Status::Ok), 1));
    }

    /// Status 6 used to leave `detail` 0: a client could not tell a damaged grasp set from a
    /// damaged hand model or object record. Now `detail` names the record.
    #[test]
    fn damaged_replies_name_the_damaged_record_in_detail() {
        let damaged = |name: &str| crate::index::RefusedRecord {
            name: name.into(),
            reason: "checksum mismatch".into(),
        };
        // The (mug, sah) grasp set is damaged.
        let mut inp = input(vec![grasp("wide", 0.1, 0.1, 0.0)]);
        inp.damaged.push(crate::index::DamagedPair {
            object: "mug".into(),
            hand: "sah".into(),
            reason: "checksum mismatch".into(),
        });
        let idx = GraspIndex::build(inp).unwrap();
        let rep = ask(Some(&idx), &QueryRequest::new(1, "mug", 3).unwrap());
        assert_eq!(rep.status(), Some(Status::Damaged));
        assert_eq!(
            DamagedRecord::from_code(rep.detail),
            Some(DamagedRecord::Grasps)
        );

        // Hand "duo", first by name and so the default, is damaged: grasps and description.
        let mut inp = input(vec![grasp("wide", 0.1, 0.1, 0.0)]);
        inp.damaged_hands.push(damaged("duo"));
        let idx = GraspIndex::build(inp).unwrap();
        for req in [
            QueryRequest::new(2, "mug", 3).unwrap(),
            QueryRequest::describe_hand(3, "duo").unwrap(),
            QueryRequest::describe_hand(4, "").unwrap(),
        ] {
            let rep = ask(Some(&idx), &req);
            assert_eq!(rep.status(), Some(Status::Damaged), "{}", rep.request_id);
            assert_eq!(
                DamagedRecord::from_code(rep.detail),
                Some(DamagedRecord::Hand),
                "{}",
                rep.request_id
            );
        }
        // Other statuses keep detail 0.
        let rep = ask(Some(&idx), &QueryRequest::new(5, "plate", 3).unwrap());
        assert_eq!((rep.status(), rep.detail), (Some(Status::UnknownObject), 0));
    }
}
