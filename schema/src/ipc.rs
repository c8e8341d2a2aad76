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

use crate::pose::Pose;
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// Bytes of every fixed-length name field, the terminating NUL included (so at most 63 bytes
/// of UTF-8).
pub const NAME_LEN: usize = 64;
/// Most grasps one reply can carry; also the largest valid `k`.
pub const MAX_K: usize = 32;
/// Most joints of a hand whose values fit in a reply grasp.
pub const MAX_JOINTS: usize = 24;
/// Most preshapes a hand description carries.
pub const MAX_PRESHAPES: usize = 16;
/// Most links a hand description carries.
pub const MAX_LINKS: usize = 32;
/// Protocol version carried in every request and reply; bump with any layout change.
pub const PROTOCOL_VERSION: u32 = 3;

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
pub const QUATERNION_NORM_TOLERANCE: f32 = Pose::QUATERNION_TOLERANCE as f32;
/// Shortest approach axis accepted (its length is computed in f64, so no finite axis
/// overflows).
pub const MIN_APPROACH_AXIS_LEN: f64 = 1e-6;

/// What a request asks for (the `kind` field of [`QueryRequest`], echoed in the reply).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RequestKind {
    /// The best `k` grasps of an object; the reply body is [`ReplyBody::grasps`].
    Grasps = 0,
    /// The description of a hand (joints, preshapes, links in wire order); the reply body is
    /// [`ReplyBody::hand`]. Only `version`, `flags`, `request_id`, `kind` and `hand` are read.
    DescribeHand = 1,
}

impl RequestKind {
    /// The kind of a raw code; `None` for a code this version does not define.
    pub fn from_code(code: u32) -> Option<RequestKind> {
        match code {
            0 => Some(RequestKind::Grasps),
            1 => Some(RequestKind::DescribeHand),
            _ => None,
        }
    }
}

/// A query: "the best k grasps of this object for this hand, given where the object is", or
/// (with `kind` = [`RequestKind::DescribeHand`]) "describe this hand".
///
/// Serde (the Unix-socket baseline's bincode frames) writes the fields in layout order, each
/// name as its bytes up to the NUL ([`name_serde`]); the byte layout above is only the shared
/// memory's.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("graspdb::QueryRequest")]
pub struct QueryRequest {
    /// Must equal [`PROTOCOL_VERSION`].
    pub version: u32,
    /// Bit set of `FLAG_*`.
    pub flags: u32,
    /// Chosen by the client, echoed in the reply.
    pub request_id: u64,
    /// Object name (mesh file stem), NUL-terminated UTF-8; bytes after the NUL are ignored.
    #[serde(with = "name_serde")]
    pub object: [u8; NAME_LEN],
    /// Hand name, NUL-terminated; empty = the server's default hand (the first by name).
    #[serde(with = "name_serde")]
    pub hand: [u8; NAME_LEN],
    /// Preshape name, NUL-terminated; empty = every preshape.
    #[serde(with = "name_serde")]
    pub preshape: [u8; NAME_LEN],
    /// Number of grasps wanted, 1..=[`MAX_K`].
    pub k: u32,
    /// Only grasps with ε ≥ this value (−∞ or any value ≤ the smallest ε for "any").
    pub min_epsilon: f32,
    /// World ← object translation (m).
    pub object_translation: [f32; 3],
    /// World ← object rotation, unit quaternion `[x, y, z, w]` (either sign).
    pub object_rotation: [f32; 4],
    /// Approach-cone axis in the world frame, length ≥ [`MIN_APPROACH_AXIS_LEN`]; used with
    /// [`FLAG_APPROACH_CONE`]. A grasp passes when the angle between its approach direction
    /// (the hand's palmar direction, see `graspdb_query::index`) and this axis is at most
    /// `approach_max_angle`.
    pub approach_axis: [f32; 3],
    /// Cone half-angle (rad), in [0, π].
    pub approach_max_angle: f32,
    /// A [`RequestKind`] code (0 = grasps, 1 = describe hand).
    pub kind: u32,
}

/// Reply status codes (the `status` field of [`QueryReply`]).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// `count` grasps follow (possibly 0: nothing passes the filters, or the object has no
    /// grasps for that hand), or the hand description follows.
    Ok = 0,
    /// No object of that name in the current store generation.
    UnknownObject = 1,
    /// No hand of that name in the current store generation.
    UnknownHand = 2,
    /// The request itself is malformed (see `detail` of the reply for which field).
    BadRequest = 3,
    /// The server has no store generation loaded yet.
    NotReady = 4,
    /// The preshape is not one of the hand's preshapes.
    UnknownPreshape = 5,
    /// The stored grasps of that (object, hand), the stored model of that hand, or the stored
    /// record of that object failed their checksum: refused, not served in part, until a build
    /// repairs them.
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
            Status::Damaged => "damaged store records (rebuild the store)",
        }
    }
}

/// Which field of a request was refused (the `detail` field of a `BadRequest` reply). Fields
/// are checked in the order version, flags, kind, then the remaining fields in layout order;
/// the first bad one is reported.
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
    #[error("approach_axis: not finite or shorter than {MIN_APPROACH_AXIS_LEN}")]
    ApproachAxis = 10,
    #[error("approach_max_angle: not in [0, π]")]
    ApproachAngle = 11,
    #[error("kind: not 0 (grasps) or 1 (describe hand)")]
    Kind = 12,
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
            12 => Kind,
            _ => return None,
        })
    }
}

/// Which stored record is damaged (the `detail` of a [`Status::Damaged`] reply, the
/// discriminant: `record as u32`), so that a client can say what the store lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DamagedRecord {
    Grasps = 1,
    Hand = 2,
    Object = 3,
}

impl DamagedRecord {
    const ALL: [DamagedRecord; 3] = [
        DamagedRecord::Grasps,
        DamagedRecord::Hand,
        DamagedRecord::Object,
    ];

    /// What is damaged, for messages.
    pub fn as_str(self) -> &'static str {
        match self {
            DamagedRecord::Grasps => "the stored grasps of this object and hand",
            DamagedRecord::Hand => "the stored model of this hand",
            DamagedRecord::Object => "the stored record of this object",
        }
    }

    /// The record of a raw `detail` code (the enum's discriminant, `record as u32`), `None`
    /// for 0 or an unknown code.
    pub fn from_code(code: u32) -> Option<DamagedRecord> {
        Self::ALL.into_iter().find(|&r| r as u32 == code)
    }
}

/// A grasps request checked field by field: names borrowed from the request, pose normalised.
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
    /// World ← object, the quaternion normalised (in f64, from the request's f32 values).
    pub object_pose: Pose,
    /// Unit axis and half-angle, when the cone filter is on.
    pub approach: Option<([f32; 3], f32)>,
}

/// A request checked for its kind: what the server answers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ValidKind<'a> {
    Grasps(ValidRequest<'a>),
    /// Describe this hand (`None` = the default hand).
    DescribeHand {
        hand: Option<&'a str>,
    },
}

/// Reads a fixed-length NUL-terminated name: `None` when there is no NUL or the bytes before
/// it are not UTF-8. Bytes after the first NUL are ignored.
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

/// Writes `name` into a fixed-length field, cut at `NAME_LEN - 1` bytes (on a UTF-8 character
/// boundary) so the NUL always remains. For names the server copies out of a store, which
/// validated them; this only guards the layout.
pub fn write_name_cut(dst: &mut [u8; NAME_LEN], name: &str) {
    let mut n = name.len().min(NAME_LEN - 1);
    while n > 0 && !name.is_char_boundary(n) {
        n -= 1;
    }
    *dst = [0; NAME_LEN];
    if let (Some(d), Some(s)) = (dst.get_mut(..n), name.as_bytes().get(..n)) {
        d.copy_from_slice(s);
    }
}

/// Serde form of a fixed-length name field: its bytes up to the first NUL (all `NAME_LEN` of
/// them when there is none), so an encoding carries a name at its own length. Read back, the
/// bytes make the field the shared memory would hold: NUL-padded, cut at `NAME_LEN`. A name
/// that does not fit therefore arrives unterminated and is refused by
/// [`QueryRequest::validate`] as that field's error, as over shared memory; it is not a
/// decoding error, so the reply can still echo the request id.
mod name_serde {
    use super::NAME_LEN;
    use serde::de::{Error, SeqAccess, Visitor};
    use serde::{Deserializer, Serializer};

    pub fn serialize<S: Serializer>(field: &[u8; NAME_LEN], s: S) -> Result<S::Ok, S::Error> {
        let end = field.iter().position(|&b| b == 0).unwrap_or(NAME_LEN);
        s.serialize_bytes(field.get(..end).unwrap_or(&[]))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[u8; NAME_LEN], D::Error> {
        d.deserialize_bytes(NameVisitor)
    }

    struct NameVisitor;

    impl<'de> Visitor<'de> for NameVisitor {
        type Value = [u8; NAME_LEN];

        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("the bytes of a name")
        }

        fn visit_bytes<E: Error>(self, v: &[u8]) -> Result<Self::Value, E> {
            let mut field = [0u8; NAME_LEN];
            for (dst, src) in field.iter_mut().zip(v) {
                *dst = *src;
            }
            Ok(field)
        }

        fn visit_str<E: Error>(self, v: &str) -> Result<Self::Value, E> {
            self.visit_bytes(v.as_bytes())
        }

        /// Formats without a byte type (JSON) write the bytes as a sequence of numbers.
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
            let mut field = [0u8; NAME_LEN];
            let mut n = 0;
            while let Some(b) = seq.next_element::<u8>()? {
                if let Some(dst) = field.get_mut(n) {
                    *dst = b;
                }
                n += 1;
            }
            Ok(field)
        }
    }
}

/// The wire `grasp_id` of the grasp at `position` (0-based) in the stored grasp list of
/// preshape `preshape_index` (the hand's preshape order, as in the hand description) of its
/// (object, hand) pair: `preshape_index · 2³² + position`. Both halves are readable without
/// the store; see docs/protocol.md "Grasp id".
pub fn grasp_id(preshape_index: u32, position: u32) -> u64 {
    (u64::from(preshape_index) << 32) | u64::from(position)
}

/// The (preshape index, position) of a wire `grasp_id` (inverse of [`grasp_id`]).
pub fn split_grasp_id(id: u64) -> (u32, u32) {
    ((id >> 32) as u32, id as u32)
}

/// The one of ±q that replies carry (q and −q are the same rotation): w > 0, or for w = 0 the
/// one whose first non-zero component among x, y, z is positive (docs/protocol.md).
pub fn canonical_quaternion(q: [f64; 4]) -> [f64; 4] {
    let [x, y, z, w] = q;
    // Decide by w, then by the first non-zero of x, y, z, so exactly one of ±q is chosen.
    let flip = if w != 0.0 {
        w < 0.0
    } else if x != 0.0 {
        x < 0.0
    } else if y != 0.0 {
        y < 0.0
    } else {
        z < 0.0
    };
    if flip {
        [-x, -y, -z, -w]
    } else {
        [x, y, z, w]
    }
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
            kind: RequestKind::Grasps as u32,
        })
    }

    /// A request for the description of `hand` (`""` = the default hand). `None` when the name
    /// does not fit.
    pub fn describe_hand(request_id: u64, hand: &str) -> Option<QueryRequest> {
        let mut r = QueryRequest::new(request_id, "-", 1)?;
        r.object = [0; NAME_LEN];
        r.hand = write_name(hand)?;
        r.kind = RequestKind::DescribeHand as u32;
        Some(r)
    }

    /// Checks version, flags and kind, then the fields that kind reads, in layout order; the
    /// first bad field is the error.
    pub fn validate_kind(&self) -> Result<ValidKind<'_>, RequestError> {
        if self.version != PROTOCOL_VERSION {
            return Err(RequestError::Version);
        }
        if self.flags & !KNOWN_FLAGS != 0 {
            return Err(RequestError::Flags);
        }
        match RequestKind::from_code(self.kind).ok_or(RequestError::Kind)? {
            RequestKind::Grasps => self.validate_grasps().map(ValidKind::Grasps),
            RequestKind::DescribeHand => {
                let hand = read_name(&self.hand).ok_or(RequestError::HandName)?;
                Ok(ValidKind::DescribeHand {
                    hand: (!hand.is_empty()).then_some(hand),
                })
            }
        }
    }

    /// Checks every field of a grasps request (version, flags, kind, then layout order).
    pub fn validate(&self) -> Result<ValidRequest<'_>, RequestError> {
        match self.validate_kind()? {
            ValidKind::Grasps(v) => Ok(v),
            ValidKind::DescribeHand { .. } => Err(RequestError::Kind),
        }
    }

    fn validate_grasps(&self) -> Result<ValidRequest<'_>, RequestError> {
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
        // In f64: a finite f32 quaternion cannot overflow the norm.
        let qn = q.iter().map(|&v| f64::from(v).powi(2)).sum::<f64>().sqrt();
        if (qn - 1.0).abs() > f64::from(QUATERNION_NORM_TOLERANCE) {
            return Err(RequestError::Rotation);
        }
        let object_pose = Pose {
            translation: self.object_translation.map(f64::from),
            rotation: q.map(|v| f64::from(v) / qn),
        };
        let approach = if self.flags & FLAG_APPROACH_CONE != 0 {
            let a = self.approach_axis;
            if !a.iter().all(|v| v.is_finite()) {
                return Err(RequestError::ApproachAxis);
            }
            let an = a.iter().map(|&v| f64::from(v).powi(2)).sum::<f64>().sqrt();
            if an < MIN_APPROACH_AXIS_LEN {
                return Err(RequestError::ApproachAxis);
            }
            let angle = self.approach_max_angle;
            if !(0.0..=std::f32::consts::PI).contains(&angle) {
                return Err(RequestError::ApproachAngle);
            }
            Some((a.map(|v| (f64::from(v) / an) as f32), angle))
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
            object_pose,
            approach,
        })
    }
}

/// One grasp of a reply, everything in the world frame. Serde writes it as
/// [`QueryRequest`] is written (fields in layout order, the name up to its NUL).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("graspdb::ReplyGrasp")]
pub struct ReplyGrasp {
    /// Id of the grasp within its (object, hand) pair: [`grasp_id`]`(preshape_index,
    /// position in that preshape's stored list)`.
    pub grasp_id: u64,
    /// Position in this reply's ranking (0 = best).
    pub rank: u32,
    /// Index of the preshape in the hand's preshape list (the hand description's order).
    pub preshape_index: u32,
    /// Preshape name, NUL-terminated.
    #[serde(with = "name_serde")]
    pub preshape: [u8; NAME_LEN],
    /// World ← hand root translation (m).
    pub translation: [f32; 3],
    /// World ← hand root rotation `[x, y, z, w]`, with w ≥ 0 ([`canonical_quaternion`]).
    pub rotation: [f32; 4],
    /// Joint values (rad, or m for prismatic joints) in the hand's joint order; the first
    /// `joint_count` of the reply are meaningful, the rest are 0.
    pub joints: [f32; MAX_JOINTS],
    /// Ds (eq. 5).
    pub dissimilarity: f32,
    /// Ferrari–Canny ε.
    pub epsilon: f32,
    /// 1 when ε > 0, else 0.
    pub stable: u32,
    /// Number of contacts of the stored grasp.
    pub contact_count: u32,
    /// Unit approach direction in the world (the direction the hand closes onto the object,
    /// the one the approach cone tests).
    pub approach: [f32; 3],
}

/// One joint of a hand description.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("graspdb::HandJoint")]
pub struct HandJoint {
    /// Joint name, NUL-terminated.
    pub name: [u8; NAME_LEN],
    /// 0 revolute (values in rad), 1 prismatic (values in m).
    pub joint_type: u32,
    /// Lower and upper limit.
    pub lower: f32,
    pub upper: f32,
    /// Index of the joint this one mimics (value = multiplier · leader + offset), or −1.
    pub mimic: i32,
    pub mimic_multiplier: f32,
    pub mimic_offset: f32,
}

/// Joint type code of a revolute joint.
pub const JOINT_REVOLUTE: u32 = 0;
/// Joint type code of a prismatic joint.
pub const JOINT_PRISMATIC: u32 = 1;
/// Joint type code of a fixed joint (its value is always 0).
pub const JOINT_FIXED: u32 = 2;

/// The reply body of a [`RequestKind::DescribeHand`] request: the hand's names in wire order
/// (the order of `ReplyGrasp::joints` and `ReplyGrasp::preshape_index`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("graspdb::HandDescription")]
pub struct HandDescription {
    /// Hand name, NUL-terminated.
    pub name: [u8; NAME_LEN],
    /// The hand's root (base) link: the frame whose pose `ReplyGrasp` carries.
    pub root_link: [u8; NAME_LEN],
    /// The hand's counts; entries past [`MAX_JOINTS`], [`MAX_PRESHAPES`] or [`MAX_LINKS`] are
    /// not carried.
    pub joint_count: u32,
    pub preshape_count: u32,
    pub link_count: u32,
    /// 0.
    pub reserved: u32,
    pub joints: [HandJoint; MAX_JOINTS],
    pub preshapes: [[u8; NAME_LEN]; MAX_PRESHAPES],
    pub links: [[u8; NAME_LEN]; MAX_LINKS],
}

/// The reply body: grasps for a grasps request, the hand for a describe-hand request (the
/// reply's `kind` says which). Every bit pattern is valid for both members.
#[repr(C)]
#[derive(Clone, Copy, ZeroCopySend)]
#[type_name("graspdb::ReplyBody")]
pub union ReplyBody {
    pub grasps: [ReplyGrasp; MAX_K],
    pub hand: HandDescription,
}

/// The reply to one [`QueryRequest`], written in place in the shared-memory sample.
#[repr(C)]
#[derive(Clone, Copy, ZeroCopySend)]
#[type_name("graspdb::QueryReply")]
pub struct QueryReply {
    /// [`PROTOCOL_VERSION`] of the server.
    pub version: u32,
    /// A [`Status`] code.
    pub status: u32,
    /// The request's `request_id`.
    pub request_id: u64,
    /// Store generation the server serves (0 only when it has none: status 4).
    pub generation: u64,
    /// For `BadRequest`, the [`RequestError`] code of the field at fault; for `Damaged`, the
    /// [`DamagedRecord`] code of the damaged record; else 0.
    pub detail: u32,
    /// Number of valid entries in `grasps`.
    pub count: u32,
    /// How many grasps passed the filters in total (≥ `count`).
    pub matched: u32,
    /// Number of meaningful joint values per grasp (the hand's joint count, capped at
    /// [`MAX_JOINTS`]).
    pub joint_count: u32,
    /// The request's [`RequestKind`] (0 when the request was refused before its kind was read).
    pub kind: u32,
    /// 0.
    pub reserved: u32,
    /// The served store's identity (UUID bytes, made when the store was created), in every
    /// reply of a server with a generation loaded; all zero only with `NotReady`.
    pub store_id: [u8; 16],
    /// Grasps or hand description, per `kind`.
    pub body: ReplyBody,
}

impl std::fmt::Debug for QueryReply {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QueryReply")
            .field("version", &self.version)
            .field("status", &self.status)
            .field("request_id", &self.request_id)
            .field("generation", &self.generation)
            .field("detail", &self.detail)
            .field("count", &self.count)
            .field("matched", &self.matched)
            .field("joint_count", &self.joint_count)
            .field("kind", &self.kind)
            .field("grasps", &self.grasps())
            .finish_non_exhaustive()
    }
}

const ZERO_GRASP: ReplyGrasp = ReplyGrasp {
    grasp_id: 0,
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
    approach: [0.0; 3],
};

impl QueryReply {
    /// The status, or `None` for an unknown code.
    pub fn status(&self) -> Option<Status> {
        Status::from_code(self.status)
    }

    /// Every grasp slot of the body (meaningful for a grasps reply).
    pub fn all_grasps(&self) -> &[ReplyGrasp; MAX_K] {
        // SAFETY: both union members are plain old data (integers, floats, arrays of them),
        // so every bit pattern of the body is a valid `[ReplyGrasp; MAX_K]`.
        unsafe { &self.body.grasps }
    }

    /// Every grasp slot, mutably (the server writes a grasps reply through this).
    pub fn all_grasps_mut(&mut self) -> &mut [ReplyGrasp; MAX_K] {
        // SAFETY: as in `all_grasps`; any value written is valid for both members.
        unsafe { &mut self.body.grasps }
    }

    /// The valid grasps (`count` clamped to [`MAX_K`], so a corrupt count cannot over-read).
    /// Empty unless this is an ok grasps reply.
    pub fn grasps(&self) -> &[ReplyGrasp] {
        if self.kind != RequestKind::Grasps as u32 {
            return &[];
        }
        carried(self.all_grasps(), self.count)
    }

    /// The hand description of a describe-hand reply (`None` for any other reply).
    pub fn hand(&self) -> Option<&HandDescription> {
        if self.kind != RequestKind::DescribeHand as u32 || self.status != Status::Ok as u32 {
            return None;
        }
        // SAFETY: plain old data, every bit pattern valid (see `all_grasps`).
        Some(unsafe { &self.body.hand })
    }

    /// The hand description slot, mutably (the server writes a describe reply through this).
    pub fn hand_mut(&mut self) -> &mut HandDescription {
        // SAFETY: plain old data, every bit pattern valid (see `all_grasps`).
        unsafe { &mut self.body.hand }
    }

    /// An all-zero reply (every field 0 but version, status and request id).
    pub fn empty(request_id: u64, status: Status) -> QueryReply {
        QueryReply {
            version: PROTOCOL_VERSION,
            status: status as u32,
            request_id,
            generation: 0,
            detail: 0,
            count: 0,
            matched: 0,
            joint_count: 0,
            kind: 0,
            reserved: 0,
            store_id: [0; 16],
            body: ReplyBody {
                grasps: [ZERO_GRASP; MAX_K],
            },
        }
    }
}

impl ReplyGrasp {
    /// An all-zero grasp (what a reply holds past `count`).
    pub const ZERO: ReplyGrasp = ZERO_GRASP;

    /// The joint values that are meaningful for a hand with `joint_count` joints.
    pub fn joints(&self, joint_count: u32) -> &[f32] {
        carried(&self.joints, joint_count)
    }

    /// The preshape name, or `None` when the field is not NUL-terminated UTF-8.
    pub fn preshape_name(&self) -> Option<&str> {
        read_name(&self.preshape)
    }
}

impl HandDescription {
    /// The joints carried (`joint_count` clamped).
    pub fn joints(&self) -> &[HandJoint] {
        carried(&self.joints, self.joint_count)
    }

    /// The preshape names carried, in wire order (unreadable names as `""`).
    pub fn preshape_names(&self) -> Vec<&str> {
        carried_names(&self.preshapes, self.preshape_count)
    }

    /// The link names carried (unreadable names as `""`).
    pub fn link_names(&self) -> Vec<&str> {
        carried_names(&self.links, self.link_count)
    }
}

/// The first `count` items of a fixed-size wire array: what the message carries. A count
/// over the array's length (a malformed message) is clamped to it.
fn carried<T>(items: &[T], count: u32) -> &[T] {
    let n = (count as usize).min(items.len());
    items.get(..n).unwrap_or(&[])
}

/// The first `count` names of a fixed-size wire array ([`carried`]), unreadable ones as `""`.
fn carried_names(names: &[[u8; NAME_LEN]], count: u32) -> Vec<&str> {
    carried(names, count)
        .iter()
        .map(|p| read_name(p).unwrap_or(""))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{align_of, offset_of, size_of};

    /// (field, offset, size) of every field of a struct, from the compiler.
    macro_rules! layout {
        ($t:ty, $v:expr; $($f:ident),* $(,)?) => {
            vec![$((stringify!($f), offset_of!($t, $f), std::mem::size_of_val(&$v.$f))),*]
        };
    }

    fn request_layout() -> Vec<(&'static str, usize, usize)> {
        let r = QueryRequest::new(0, "x", 1).unwrap();
        layout!(QueryRequest, r; version, flags, request_id, object, hand, preshape, k,
            min_epsilon, object_translation, object_rotation, approach_axis,
            approach_max_angle, kind)
    }

    fn reply_layout() -> Vec<(&'static str, usize, usize)> {
        let r = QueryReply::empty(0, Status::Ok);
        layout!(QueryReply, r; version, status, request_id, generation, detail, count, matched,
            joint_count, kind, reserved, store_id, body)
    }

    fn grasp_layout() -> Vec<(&'static str, usize, usize)> {
        let g = ReplyGrasp::ZERO;
        layout!(ReplyGrasp, g; grasp_id, rank, preshape_index, preshape, translation, rotation,
            joints, dissimilarity, epsilon, stable, contact_count, approach)
    }

    fn hand_layout() -> Vec<(&'static str, usize, usize)> {
        let r = QueryReply::empty(0, Status::Ok);
        // SAFETY: plain old data (see QueryReply::all_grasps).
        let h = unsafe { r.body.hand };
        layout!(HandDescription, h; name, root_link, joint_count, preshape_count, link_count,
            reserved, joints, preshapes, links)
    }

    fn joint_layout() -> Vec<(&'static str, usize, usize)> {
        let r = QueryReply::empty(0, Status::Ok);
        // SAFETY: plain old data (see QueryReply::all_grasps).
        let j = unsafe { r.body.hand.joints[0] };
        layout!(HandJoint, j; name, joint_type, lower, upper, mimic, mimic_multiplier,
            mimic_offset)
    }

    #[test]
    fn layout_matches_protocol_doc_sizes_and_alignments() {
        assert_eq!(
            (size_of::<QueryRequest>(), align_of::<QueryRequest>()),
            (264, 8)
        );
        assert_eq!(
            (size_of::<ReplyGrasp>(), align_of::<ReplyGrasp>()),
            (232, 8)
        );
        assert_eq!((size_of::<HandJoint>(), align_of::<HandJoint>()), (88, 4));
        assert_eq!(
            (size_of::<HandDescription>(), align_of::<HandDescription>()),
            (5328, 4)
        );
        assert_eq!((size_of::<ReplyBody>(), align_of::<ReplyBody>()), (7424, 8));
        assert_eq!(
            (size_of::<QueryReply>(), align_of::<QueryReply>()),
            (7488, 8)
        );
        // No hidden padding: the fields tile each struct.
        for (name, fields, size) in [
            ("QueryRequest", request_layout(), size_of::<QueryRequest>()),
            ("QueryReply", reply_layout(), size_of::<QueryReply>()),
            ("ReplyGrasp", grasp_layout(), size_of::<ReplyGrasp>()),
            (
                "HandDescription",
                hand_layout(),
                size_of::<HandDescription>(),
            ),
            ("HandJoint", joint_layout(), size_of::<HandJoint>()),
        ] {
            let mut end = 0;
            for (f, off, sz) in &fields {
                assert_eq!(*off, end, "{name}.{f} does not follow the previous field");
                end = off + sz;
            }
            assert_eq!(end, size, "{name} has trailing padding");
        }
    }

    /// Parses the rows `| offset | size | type | `field` | ... |` of the table under the
    /// heading that names `type_name` in docs/protocol.md. Sizes may be written `a × b`.
    fn doc_table(doc: &str, type_name: &str) -> Vec<(String, usize, usize)> {
        let heading = format!("`graspdb::{type_name}`");
        let start = doc
            .lines()
            .position(|l| l.starts_with('#') && l.contains(&heading))
            .unwrap_or_else(|| panic!("docs/protocol.md has no heading for {type_name}"));
        let num = |s: &str| -> usize {
            s.split('×')
                .map(|p| {
                    p.trim()
                        .parse::<usize>()
                        .unwrap_or_else(|_| panic!("`{s}`"))
                })
                .product()
        };
        doc.lines()
            .skip(start + 1)
            .skip_while(|l| !l.starts_with('|'))
            .take_while(|l| l.starts_with('|'))
            .filter_map(|l| {
                let cells: Vec<&str> = l.split('|').map(str::trim).collect();
                let (off, size, field) = (cells.get(1)?, cells.get(2)?, cells.get(4)?);
                if !off.chars().all(|c| c.is_ascii_digit()) || off.is_empty() {
                    return None; // header and separator rows
                }
                Some((field.trim_matches('`').to_string(), num(off), num(size)))
            })
            .collect()
    }

    /// Every row of the doc's layout tables is the compiler's offset and size, and every
    /// field is in the doc: the doc cannot drift from the types.
    #[test]
    fn layout_matches_protocol_doc_tables() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/protocol.md");
        let doc = std::fs::read_to_string(path).expect("docs/protocol.md");
        for (type_name, fields) in [
            ("QueryRequest", request_layout()),
            ("QueryReply", reply_layout()),
            ("ReplyGrasp", grasp_layout()),
            ("HandDescription", hand_layout()),
            ("HandJoint", joint_layout()),
        ] {
            let table = doc_table(&doc, type_name);
            let want: Vec<(String, usize, usize)> = fields
                .iter()
                .map(|(f, o, s)| (f.to_string(), *o, *s))
                .collect();
            assert_eq!(table, want, "docs/protocol.md table of {type_name}");
        }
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
        assert_eq!(PROTOCOL_VERSION, 3);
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
        for code in 1..=12 {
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
        assert_eq!(r.grasps()[0].joints(u32::MAX).len(), MAX_JOINTS);
        r.kind = RequestKind::DescribeHand as u32;
        assert!(r.grasps().is_empty(), "a hand reply has no grasps");
        r.hand_mut().joint_count = u32::MAX;
        r.hand_mut().preshape_count = u32::MAX;
        r.hand_mut().link_count = u32::MAX;
        let h = r.hand().unwrap();
        assert_eq!(
            (
                h.joints().len(),
                h.preshape_names().len(),
                h.link_names().len()
            ),
            (MAX_JOINTS, MAX_PRESHAPES, MAX_LINKS)
        );
    }

    #[test]
    fn checks_go_version_flags_kind_then_layout_order() {
        // Several bad fields: the first in check order is reported.
        let mut r = QueryRequest::new(1, "mug", 0).unwrap();
        r.object_translation = [f32::NAN; 3];
        assert_eq!(r.validate(), Err(RequestError::K));
        r.kind = 7;
        assert_eq!(r.validate(), Err(RequestError::Kind));
        r.flags = 1 << 30;
        assert_eq!(r.validate(), Err(RequestError::Flags));
        r.version = 2;
        assert_eq!(r.validate(), Err(RequestError::Version));
        // A describe request reads only its hand.
        let mut d = QueryRequest::describe_hand(2, "sah").unwrap();
        d.k = 0;
        d.object_rotation = [f32::NAN; 4];
        assert_eq!(
            d.validate_kind(),
            Ok(ValidKind::DescribeHand { hand: Some("sah") })
        );
        d.hand = [b'h'; NAME_LEN];
        assert_eq!(d.validate_kind(), Err(RequestError::HandName));
    }

    #[test]
    fn bytes_after_the_nul_are_ignored() {
        let mut f = write_name("mug").unwrap();
        f[10..20].copy_from_slice(b"garbage\xff\xfe!");
        assert_eq!(read_name(&f), Some("mug"));
    }

    #[test]
    fn approach_axis_length_rule() {
        let mut r = QueryRequest::new(1, "mug", 1).unwrap();
        r.flags = FLAG_APPROACH_CONE;
        r.approach_max_angle = 0.5;
        r.approach_axis = [0.0, 0.0, 9e-7];
        assert_eq!(r.validate(), Err(RequestError::ApproachAxis));
        r.approach_axis = [0.0, 0.0, 2e-6];
        assert_eq!(r.validate().unwrap().approach, Some(([0.0, 0.0, 1.0], 0.5)));
        // Finite but with squares that overflow f32: accepted (the norm is taken in f64).
        r.approach_axis = [f32::MAX, 0.0, f32::MAX];
        let (a, _) = r.validate().unwrap().approach.unwrap();
        assert!(
            (a[0] - std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-6,
            "{a:?}"
        );
        r.approach_axis = [f32::INFINITY, 0.0, 0.0];
        assert_eq!(r.validate(), Err(RequestError::ApproachAxis));
    }

    #[test]
    fn canonical_quaternion_picks_one_of_the_pair() {
        assert_eq!(
            canonical_quaternion([0.1, 0.2, 0.3, -0.9]),
            [-0.1, -0.2, -0.3, 0.9]
        );
        assert_eq!(
            canonical_quaternion([0.1, 0.2, 0.3, 0.9]),
            [0.1, 0.2, 0.3, 0.9]
        );
        assert_eq!(
            canonical_quaternion([-1.0, 0.0, 0.0, 0.0]),
            [1.0, 0.0, 0.0, 0.0]
        );
        assert_eq!(
            canonical_quaternion([0.0, 0.0, -1.0, -0.0]),
            [0.0, 0.0, 1.0, 0.0]
        );
    }

    #[test]
    fn serde_form_carries_names_at_their_length_and_round_trips() {
        let cfg = bincode::config::standard();
        let mut r = QueryRequest::new(7, "mug", 10).unwrap();
        r.preshape = write_name("wide").unwrap();
        let bytes = bincode::serde::encode_to_vec(r, cfg).unwrap();
        // Three names of 3, 0 and 4 bytes, each with a 1-byte length: far below 3 × NAME_LEN.
        assert!(bytes.len() < 80, "{} bytes", bytes.len());
        let (back, _): (QueryRequest, usize) =
            bincode::serde::decode_from_slice(&bytes, cfg).unwrap();
        assert_eq!(back, r);

        let mut g = ReplyGrasp::ZERO;
        g.preshape = write_name("wide").unwrap();
        g.joints[3] = 0.25;
        g.stable = 1;
        let bytes = bincode::serde::encode_to_vec(g, cfg).unwrap();
        let (back, _): (ReplyGrasp, usize) =
            bincode::serde::decode_from_slice(&bytes, cfg).unwrap();
        assert_eq!(back, g);
    }

    #[test]
    fn serde_form_of_a_name_that_does_not_fit_is_refused_by_validation() {
        // A socket peer may send a name of any length: it decodes, unterminated, and the
        // request is refused for that field, as an unterminated shared-memory name is.
        let cfg = bincode::config::standard();
        let good = QueryRequest::new(9, "mug", 1).unwrap();
        // The fields before `object`, then the name (bincode writes a `u8` slice as it writes
        // bytes: a length, then the bytes), then everything after it.
        let head = |name: &[u8]| {
            let fields = (good.version, good.flags, good.request_id, name);
            bincode::serde::encode_to_vec(fields, cfg).unwrap()
        };
        let full = bincode::serde::encode_to_vec(good, cfg).unwrap();
        let tail = &full[head(b"mug").len()..];
        for len in [NAME_LEN - 1, NAME_LEN, NAME_LEN + 30] {
            let mut frame = head(&vec![b'o'; len]);
            frame.extend_from_slice(tail);
            let (r, _): (QueryRequest, usize) =
                bincode::serde::decode_from_slice(&frame, cfg).unwrap();
            assert_eq!(r.request_id, 9);
            if len < NAME_LEN {
                assert_eq!(r.validate().unwrap().object, "o".repeat(len));
            } else {
                assert_eq!(r.validate(), Err(RequestError::ObjectName), "{len} bytes");
            }
        }
    }

    #[test]
    fn grasp_id_halves_round_trip() {
        assert_eq!(grasp_id(3, 17), 3 * (1u64 << 32) + 17);
        assert_eq!(split_grasp_id(grasp_id(u32::MAX, 5)), (u32::MAX, 5));
    }
}
