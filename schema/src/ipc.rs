//! Shared-memory request and reply of the query service (byte layout: `docs/protocol.md`).
//!
//! Both types are `#[repr(C)]`, fixed size, contain only integers, floats and arrays of them
//! (every bit pattern is a valid value, so bytes from another process are never undefined
//! behaviour to read), and carry an explicit `#[type_name]` so that every binary, in any
//! language, names them alike. What crosses the boundary is `f32`.
//!
//! The iceoryx2 derive comes from the two small `iceoryx2-bb-*` crates (a proc macro and a
//! trait-only crate) rather than from `iceoryx2` itself, so `schema` stays free of the POSIX
//! layer; `iceoryx2::prelude::ZeroCopySend` is the same trait re-exported.

use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

/// Bytes of every fixed-length name field, the terminating NUL included (so at most 63 bytes
/// of UTF-8).
pub const NAME_LEN: usize = 64;
/// Most grasps one reply can carry; also the largest valid `k`.
pub const MAX_K: usize = 32;
/// Most joints of a hand whose values fit in a reply grasp.
pub const MAX_JOINTS: usize = 24;
/// Protocol version carried in every request and reply; bump with any layout change.
pub const PROTOCOL_VERSION: u32 = 2;

/// Request flag: only grasps with ε > 0.
pub const FLAG_STABLE_ONLY: u32 = 1 << 0;
/// Request flag: apply the approach cone (`approach_axis`, `approach_max_angle`).
pub const FLAG_APPROACH_CONE: u32 = 1 << 1;
/// Request flag: the client blocks on the reply event, so the server must notify it after
/// sending the reply (set by clients in `block` / `hybrid` wait mode).
pub const FLAG_NOTIFY_REPLY: u32 = 1 << 2;
/// Every flag bit this protocol version defines; a request with other bits set is refused.
pub const KNOWN_FLAGS: u32 = FLAG_STABLE_ONLY | FLAG_APPROACH_CONE | FLAG_NOTIFY_REPLY;

/// Largest tolerated deviation of |q| from 1 for the object pose quaternion (it is normalised
/// after the check, since f32 round trips drift a little).
pub const QUATERNION_NORM_TOLERANCE: f32 = 1e-3;

/// A query: "the best k grasps of this object for this hand, given where the object is".
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("graspdb::QueryRequest")]
pub struct QueryRequest {
    /// Must equal [`PROTOCOL_VERSION`].
    pub version: u32,
    /// Bit set of `FLAG_*`.
    pub flags: u32,
    /// Chosen by the client, echoed in the reply.
    pub request_id: u64,
    /// Object name (mesh file stem), NUL-terminated UTF-8.
    pub object: [u8; NAME_LEN],
    /// Hand name, NUL-terminated; empty = the server's default hand (the first by name).
    pub hand: [u8; NAME_LEN],
    /// Preshape name, NUL-terminated; empty = every preshape.
    pub preshape: [u8; NAME_LEN],
    /// Number of grasps wanted, 1..=[`MAX_K`].
    pub k: u32,
    /// Only grasps with ε ≥ this value (use 0 or a negative value for "any").
    pub min_epsilon: f32,
    /// World ← object translation (m).
    pub object_translation: [f32; 3],
    /// World ← object rotation, unit quaternion `[x, y, z, w]`.
    pub object_rotation: [f32; 4],
    /// Approach-cone axis in the world frame (any non-zero length); used with
    /// [`FLAG_APPROACH_CONE`]. A grasp passes when the angle between its approach direction
    /// (the hand's palmar direction, see `graspdb_query::index`) and this axis is at most
    /// `approach_max_angle`.
    pub approach_axis: [f32; 3],
    /// Cone half-angle (rad), in [0, π].
    pub approach_max_angle: f32,
}

/// Reply status codes (the `status` field of [`QueryReply`]).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// `count` grasps follow (possibly 0 when nothing passes the filters).
    Ok = 0,
    /// No object of that name in the current store generation.
    UnknownObject = 1,
    /// No hand of that name, or no grasps for that (object, hand) pair.
    UnknownHand = 2,
    /// The request itself is malformed (see `detail` of the reply for which field).
    BadRequest = 3,
    /// The server has no store generation loaded yet.
    NotReady = 4,
    /// The preshape is not one of the hand's preshapes.
    UnknownPreshape = 5,
    /// The stored grasps of that (object, hand) failed their checksum: refused, not served in
    /// part, until a build repairs them.
    Damaged = 6,
}

impl Status {
    /// The status of a raw code; `None` for a code this version does not define.
    pub fn from_code(code: u32) -> Option<Status> {
        Some(match code {
            0 => Status::Ok,
            1 => Status::UnknownObject,
            2 => Status::UnknownHand,
            3 => Status::BadRequest,
            4 => Status::NotReady,
            5 => Status::UnknownPreshape,
            6 => Status::Damaged,
            _ => return None,
        })
    }

    /// Short lowercase name, as printed by the CLI.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::UnknownObject => "unknown object",
            Status::UnknownHand => "unknown hand",
            Status::BadRequest => "bad request",
            Status::NotReady => "not ready",
            Status::UnknownPreshape => "unknown preshape",
            Status::Damaged => "damaged grasp records (rebuild the store)",
        }
    }
}

/// Which field of a request was refused (the `detail` field of a `BadRequest` reply).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum RequestError {
    #[error("version: the request's protocol version is not {PROTOCOL_VERSION}")]
    Version = 1,
    #[error("flags: unknown flag bits")]
    Flags = 2,
    #[error("object: not NUL-terminated within {NAME_LEN} bytes, not UTF-8, or empty")]
    ObjectName = 3,
    #[error("hand: not NUL-terminated within {NAME_LEN} bytes or not UTF-8")]
    HandName = 4,
    #[error("preshape: not NUL-terminated within {NAME_LEN} bytes or not UTF-8")]
    PreshapeName = 5,
    #[error("k: must be in 1..={MAX_K}")]
    K = 6,
    #[error("min_epsilon: NaN")]
    MinEpsilon = 7,
    #[error("object_translation: not finite")]
    Translation = 8,
    #[error("object_rotation: not finite or not a unit quaternion")]
    Rotation = 9,
    #[error("approach_axis: not finite or zero length")]
    ApproachAxis = 10,
    #[error("approach_max_angle: not in [0, π]")]
    ApproachAngle = 11,
}

impl RequestError {
    /// The raw code written to [`QueryReply::detail`].
    pub fn code(self) -> u32 {
        self as u32
    }

    /// The error of a raw `detail` code, `None` for 0 or an unknown code.
    pub fn from_code(code: u32) -> Option<RequestError> {
        use RequestError::*;
        Some(match code {
            1 => Version,
            2 => Flags,
            3 => ObjectName,
            4 => HandName,
            5 => PreshapeName,
            6 => K,
            7 => MinEpsilon,
            8 => Translation,
            9 => Rotation,
            10 => ApproachAxis,
            11 => ApproachAngle,
            _ => return None,
        })
    }
}

/// A request checked field by field: names borrowed from the request, pose normalised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidRequest<'a> {
    pub request_id: u64,
    pub object: &'a str,
    /// `None` = the default hand.
    pub hand: Option<&'a str>,
    /// `None` = every preshape.
    pub preshape: Option<&'a str>,
    pub k: usize,
    pub stable_only: bool,
    pub notify_reply: bool,
    /// Grasps need ε ≥ this (−∞ = no minimum).
    pub min_epsilon: f32,
    pub object_translation: [f32; 3],
    /// Unit quaternion `[x, y, z, w]`.
    pub object_rotation: [f32; 4],
    /// Unit axis and half-angle, when the cone filter is on.
    pub approach: Option<([f32; 3], f32)>,
}

/// Reads a fixed-length NUL-terminated name: `None` when there is no NUL or the bytes before
/// it are not UTF-8.
pub fn read_name(field: &[u8; NAME_LEN]) -> Option<&str> {
    let end = field.iter().position(|&b| b == 0)?;
    std::str::from_utf8(field.get(..end)?).ok()
}

/// Writes `name` into a fixed-length field, NUL-padded. `None` when it does not fit (more than
/// `NAME_LEN - 1` bytes) or contains a NUL.
pub fn write_name(name: &str) -> Option<[u8; NAME_LEN]> {
    let bytes = name.as_bytes();
    if bytes.len() >= NAME_LEN || bytes.contains(&0) {
        return None;
    }
    let mut out = [0u8; NAME_LEN];
    out.get_mut(..bytes.len())?.copy_from_slice(bytes);
    Some(out)
}

impl QueryRequest {
    /// A request for the best `k` grasps of `object` (default hand, every preshape, object at the
    /// world origin, no filter). `None` when the name does not fit in [`NAME_LEN`].
    pub fn new(request_id: u64, object: &str, k: u32) -> Option<QueryRequest> {
        Some(QueryRequest {
            version: PROTOCOL_VERSION,
            flags: 0,
            request_id,
            object: write_name(object)?,
            hand: [0; NAME_LEN],
            preshape: [0; NAME_LEN],
            k,
            min_epsilon: f32::NEG_INFINITY,
            object_translation: [0.0; 3],
            object_rotation: [0.0, 0.0, 0.0, 1.0],
            approach_axis: [0.0, 0.0, 1.0],
            approach_max_angle: std::f32::consts::PI,
        })
    }

    /// Checks every field (the server calls this before anything else).
    pub fn validate(&self) -> Result<ValidRequest<'_>, RequestError> {
        if self.version != PROTOCOL_VERSION {
            return Err(RequestError::Version);
        }
        if self.flags & !KNOWN_FLAGS != 0 {
            return Err(RequestError::Flags);
        }
        let object = read_name(&self.object)
            .filter(|s| !s.is_empty())
            .ok_or(RequestError::ObjectName)?;
        let hand = read_name(&self.hand).ok_or(RequestError::HandName)?;
        let preshape = read_name(&self.preshape).ok_or(RequestError::PreshapeName)?;
        if self.k == 0 || self.k as usize > MAX_K {
            return Err(RequestError::K);
        }
        if self.min_epsilon.is_nan() {
            return Err(RequestError::MinEpsilon);
        }
        if !self.object_translation.iter().all(|v| v.is_finite()) {
            return Err(RequestError::Translation);
        }
        let q = self.object_rotation;
        if !q.iter().all(|v| v.is_finite()) {
            return Err(RequestError::Rotation);
        }
        let qn = q.iter().map(|v| v * v).sum::<f32>().sqrt();
        if (qn - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
            return Err(RequestError::Rotation);
        }
        let object_rotation = [q[0] / qn, q[1] / qn, q[2] / qn, q[3] / qn];
        let approach = if self.flags & FLAG_APPROACH_CONE != 0 {
            let a = self.approach_axis;
            if !a.iter().all(|v| v.is_finite()) {
                return Err(RequestError::ApproachAxis);
            }
            let an = a.iter().map(|v| v * v).sum::<f32>().sqrt();
            if an.is_nan() || an < 1e-6 || !an.is_finite() {
                return Err(RequestError::ApproachAxis);
            }
            let angle = self.approach_max_angle;
            if !(0.0..=std::f32::consts::PI).contains(&angle) {
                return Err(RequestError::ApproachAngle);
            }
            Some(([a[0] / an, a[1] / an, a[2] / an], angle))
        } else {
            None
        };
        Ok(ValidRequest {
            request_id: self.request_id,
            object,
            hand: (!hand.is_empty()).then_some(hand),
            preshape: (!preshape.is_empty()).then_some(preshape),
            k: self.k as usize,
            stable_only: self.flags & FLAG_STABLE_ONLY != 0,
            notify_reply: self.flags & FLAG_NOTIFY_REPLY != 0,
            min_epsilon: self.min_epsilon,
            object_translation: self.object_translation,
            object_rotation,
            approach,
        })
    }
}

/// One grasp of a reply, everything in the world frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("graspdb::ReplyGrasp")]
pub struct ReplyGrasp {
    /// Position in this reply's ranking (0 = best).
    pub rank: u32,
    /// Index of the preshape in the hand's preshape list.
    pub preshape_index: u32,
    /// Preshape name, NUL-terminated.
    pub preshape: [u8; NAME_LEN],
    /// World ← hand root translation (m).
    pub translation: [f32; 3],
    /// World ← hand root rotation `[x, y, z, w]`.
    pub rotation: [f32; 4],
    /// Joint values (rad) in the hand's joint order; the first `joint_count` of the reply are
    /// meaningful, the rest are 0.
    pub joints: [f32; MAX_JOINTS],
    /// Ds (eq. 5).
    pub dissimilarity: f32,
    /// Ferrari–Canny ε.
    pub epsilon: f32,
    /// 1 when ε > 0, else 0.
    pub stable: u32,
    /// Number of contacts of the stored grasp.
    pub contact_count: u32,
    /// Stable id of the grasp within its (object, hand) pair in the reply's `generation`: its
    /// position in the store's grasp list of that pair (every preshape's `GraspSet` in store
    /// order, concatenated). A client with the store at hand joins the full record (contacts,
    /// bodies) by this id; `graspdb query --via-service` does.
    pub grasp_id: u32,
}

/// The reply to one [`QueryRequest`], written in place in the shared-memory sample.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("graspdb::QueryReply")]
pub struct QueryReply {
    /// [`PROTOCOL_VERSION`] of the server.
    pub version: u32,
    /// A [`Status`] code.
    pub status: u32,
    /// The request's `request_id`.
    pub request_id: u64,
    /// Store generation the answer came from (0 when not ready).
    pub generation: u64,
    /// For `BadRequest`, the [`RequestError`] code of the field at fault; else 0.
    pub detail: u32,
    /// Number of valid entries in `grasps`.
    pub count: u32,
    /// How many grasps passed the filters in total (≥ `count`).
    pub matched: u32,
    /// Number of meaningful joint values per grasp (the hand's joint count, capped at
    /// [`MAX_JOINTS`]).
    pub joint_count: u32,
    /// The ranked grasps; entries past `count` are zero.
    pub grasps: [ReplyGrasp; MAX_K],
}

impl QueryReply {
    /// The status, or `None` for an unknown code.
    pub fn status(&self) -> Option<Status> {
        Status::from_code(self.status)
    }

    /// The valid grasps (`count` clamped to [`MAX_K`], so a corrupt count cannot over-read).
    pub fn grasps(&self) -> &[ReplyGrasp] {
        let n = (self.count as usize).min(MAX_K);
        self.grasps.get(..n).unwrap_or(&[])
    }

    /// An all-zero reply (every field 0) with the given request id and status.
    pub fn empty(request_id: u64, status: Status) -> QueryReply {
        let zero = ReplyGrasp {
            rank: 0,
            preshape_index: 0,
            preshape: [0; NAME_LEN],
            translation: [0.0; 3],
            rotation: [0.0; 4],
            joints: [0.0; MAX_JOINTS],
            dissimilarity: 0.0,
            epsilon: 0.0,
            stable: 0,
            contact_count: 0,
            grasp_id: 0,
        };
        QueryReply {
            version: PROTOCOL_VERSION,
            status: status as u32,
            request_id,
            generation: 0,
            detail: 0,
            count: 0,
            matched: 0,
            joint_count: 0,
            grasps: [zero; MAX_K],
        }
    }
}

impl ReplyGrasp {
    /// The joint values that are meaningful for a hand with `joint_count` joints.
    pub fn joints(&self, joint_count: u32) -> &[f32] {
        let n = (joint_count as usize).min(MAX_JOINTS);
        self.joints.get(..n).unwrap_or(&[])
    }

    /// The preshape name, or `None` when the field is not NUL-terminated UTF-8.
    pub fn preshape_name(&self) -> Option<&str> {
        read_name(&self.preshape)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{align_of, offset_of, size_of};

    /// The layout documented in docs/protocol.md, field by field.
    #[test]
    fn request_layout_matches_protocol_doc() {
        assert_eq!(offset_of!(QueryRequest, version), 0);
        assert_eq!(offset_of!(QueryRequest, flags), 4);
        assert_eq!(offset_of!(QueryRequest, request_id), 8);
        assert_eq!(offset_of!(QueryRequest, object), 16);
        assert_eq!(offset_of!(QueryRequest, hand), 80);
        assert_eq!(offset_of!(QueryRequest, preshape), 144);
        assert_eq!(offset_of!(QueryRequest, k), 208);
        assert_eq!(offset_of!(QueryRequest, min_epsilon), 212);
        assert_eq!(offset_of!(QueryRequest, object_translation), 216);
        assert_eq!(offset_of!(QueryRequest, object_rotation), 228);
        assert_eq!(offset_of!(QueryRequest, approach_axis), 244);
        assert_eq!(offset_of!(QueryRequest, approach_max_angle), 256);
        assert_eq!(size_of::<QueryRequest>(), 264);
        assert_eq!(align_of::<QueryRequest>(), 8);
    }

    #[test]
    fn reply_layout_matches_protocol_doc() {
        assert_eq!(offset_of!(ReplyGrasp, rank), 0);
        assert_eq!(offset_of!(ReplyGrasp, preshape_index), 4);
        assert_eq!(offset_of!(ReplyGrasp, preshape), 8);
        assert_eq!(offset_of!(ReplyGrasp, translation), 72);
        assert_eq!(offset_of!(ReplyGrasp, rotation), 84);
        assert_eq!(offset_of!(ReplyGrasp, joints), 100);
        assert_eq!(offset_of!(ReplyGrasp, dissimilarity), 196);
        assert_eq!(offset_of!(ReplyGrasp, epsilon), 200);
        assert_eq!(offset_of!(ReplyGrasp, stable), 204);
        assert_eq!(offset_of!(ReplyGrasp, contact_count), 208);
        assert_eq!(offset_of!(ReplyGrasp, grasp_id), 212);
        assert_eq!(size_of::<ReplyGrasp>(), 216);
        assert_eq!(align_of::<ReplyGrasp>(), 4);

        assert_eq!(offset_of!(QueryReply, version), 0);
        assert_eq!(offset_of!(QueryReply, status), 4);
        assert_eq!(offset_of!(QueryReply, request_id), 8);
        assert_eq!(offset_of!(QueryReply, generation), 16);
        assert_eq!(offset_of!(QueryReply, detail), 24);
        assert_eq!(offset_of!(QueryReply, count), 28);
        assert_eq!(offset_of!(QueryReply, matched), 32);
        assert_eq!(offset_of!(QueryReply, joint_count), 36);
        assert_eq!(offset_of!(QueryReply, grasps), 40);
        assert_eq!(size_of::<QueryReply>(), 40 + 32 * 216);
        assert_eq!(align_of::<QueryReply>(), 8);
    }

    #[test]
    fn type_names_are_explicit() {
        assert_eq!(
            unsafe { <QueryRequest as ZeroCopySend>::type_name() },
            "graspdb::QueryRequest"
        );
        assert_eq!(
            unsafe { <QueryReply as ZeroCopySend>::type_name() },
            "graspdb::QueryReply"
        );
    }

    #[test]
    fn names_round_trip_and_reject_overlong() {
        let f = write_name("mug").unwrap();
        assert_eq!(read_name(&f), Some("mug"));
        assert!(write_name(&"x".repeat(63)).is_some());
        assert!(write_name(&"x".repeat(64)).is_none());
        assert!(write_name("a\0b").is_none());
        assert_eq!(read_name(&[b'x'; NAME_LEN]), None);
        let mut bad = [0u8; NAME_LEN];
        bad[0] = 0xFF;
        bad[1] = 0xFE;
        assert_eq!(read_name(&bad), None);
    }

    #[test]
    fn validation_names_the_field_at_fault() {
        let good = QueryRequest::new(7, "mug", 10).unwrap();
        let v = good.validate().unwrap();
        assert_eq!((v.object, v.hand, v.preshape, v.k), ("mug", None, None, 10));

        let mut r = good;
        r.k = 0;
        assert_eq!(r.validate(), Err(RequestError::K));
        r.k = 33;
        assert_eq!(r.validate(), Err(RequestError::K));
        let mut r = good;
        r.object_translation[1] = f32::NAN;
        assert_eq!(r.validate(), Err(RequestError::Translation));
        let mut r = good;
        r.object_rotation = [0.0, 0.0, 0.0, 2.0];
        assert_eq!(r.validate(), Err(RequestError::Rotation));
        r.object_rotation = [f32::NAN, 0.0, 0.0, 1.0];
        assert_eq!(r.validate(), Err(RequestError::Rotation));
        let mut r = good;
        r.object = [b'a'; NAME_LEN];
        assert_eq!(r.validate(), Err(RequestError::ObjectName));
        r.object = [0; NAME_LEN];
        assert_eq!(r.validate(), Err(RequestError::ObjectName));
        let mut r = good;
        r.hand = [b'h'; NAME_LEN];
        assert_eq!(r.validate(), Err(RequestError::HandName));
        let mut r = good;
        r.preshape = [b'p'; NAME_LEN];
        assert_eq!(r.validate(), Err(RequestError::PreshapeName));
        let mut r = good;
        r.flags = 1 << 9;
        assert_eq!(r.validate(), Err(RequestError::Flags));
        let mut r = good;
        r.version = 99;
        assert_eq!(r.validate(), Err(RequestError::Version));
        let mut r = good;
        r.flags = FLAG_APPROACH_CONE;
        r.approach_axis = [0.0; 3];
        assert_eq!(r.validate(), Err(RequestError::ApproachAxis));
        r.approach_axis = [0.0, 0.0, 2.0];
        r.approach_max_angle = 4.0;
        assert_eq!(r.validate(), Err(RequestError::ApproachAngle));
        r.approach_max_angle = 0.5;
        let v = r.validate().unwrap();
        assert_eq!(v.approach, Some(([0.0, 0.0, 1.0], 0.5)));
    }

    #[test]
    fn error_codes_round_trip() {
        for code in 1..=11 {
            assert_eq!(RequestError::from_code(code).unwrap().code(), code);
        }
        assert_eq!(RequestError::from_code(0), None);
        for code in 0..=6 {
            assert_eq!(Status::from_code(code).unwrap() as u32, code);
        }
        assert_eq!(Status::from_code(7), None);
    }

    #[test]
    fn corrupt_count_cannot_over_read() {
        let mut r = QueryReply::empty(1, Status::Ok);
        r.count = u32::MAX;
        assert_eq!(r.grasps().len(), MAX_K);
        assert_eq!(r.grasps[0].joints(u32::MAX).len(), MAX_JOINTS);
    }
}
