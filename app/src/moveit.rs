//! Grasps shaped like ROS `moveit_msgs/Grasp` (`graspdb query --format moveit`): the field
//! names of the message, as JSON a ROS node can turn into messages field for field. The schema
//! `docs/moveit_grasp.schema.json` describes it; `tests/it/query_moveit.rs` validates against it.

use crate::json::GraspsJson;
use serde::Serialize;

/// How far the hand travels along its approach direction before closing (the message's
/// `pre_grasp_approach.desired_distance`); graspdb stores no approach path, so this is a
/// documented default, as is `min_distance` = half of it.
pub const APPROACH_DESIRED_DISTANCE: f64 = 0.1;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Header {
    pub frame_id: String,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}

/// `geometry_msgs/PoseStamped`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseStamped {
    pub header: Header,
    pub pose: Pose,
}

/// `trajectory_msgs/JointTrajectoryPoint` (positions only).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrajectoryPoint {
    pub positions: Vec<f64>,
}

/// `trajectory_msgs/JointTrajectory`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointTrajectory {
    pub joint_names: Vec<String>,
    pub points: Vec<TrajectoryPoint>,
}

/// `geometry_msgs/Vector3Stamped`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Vector3Stamped {
    pub header: Header,
    pub vector: Point,
}

/// `moveit_msgs/GripperTranslation`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GripperTranslation {
    pub direction: Vector3Stamped,
    pub desired_distance: f64,
    pub min_distance: f64,
}

/// `moveit_msgs/Grasp` (the fields graspdb knows).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Grasp {
    /// `OBJECT/HAND/GRASP_ID` (the wire `grasp_id`, docs/protocol.md), followed by
    /// `@STORE_ID:GENERATION` when the grasps come from a store: `moveit_msgs/Grasp` has no
    /// other field that can say which store generation a grasp id belongs to, and a message
    /// filled field for field refuses extra keys.
    pub id: String,
    /// The preshape's joint values (the hand opened before the approach).
    pub pre_grasp_posture: JointTrajectory,
    /// The grasp's joint values.
    pub grasp_posture: JointTrajectory,
    /// `frame_id` ← hand base link.
    pub grasp_pose: PoseStamped,
    /// Ferrari–Canny ε.
    pub grasp_quality: f64,
    /// Along the grasp's approach direction (the hand's palmar direction).
    pub pre_grasp_approach: GripperTranslation,
}

/// The MoveIt form of `grasps`. `joint_names` is the hand's joint order; `preshape_joints`
/// gives each preshape's full joint vector (couplings applied) by name.
pub fn moveit_grasps(
    grasps: &GraspsJson,
    joint_names: &[String],
    preshape_joints: &dyn Fn(&str) -> Option<Vec<f64>>,
) -> Vec<Grasp> {
    let header = || Header {
        frame_id: grasps.frame_id.clone(),
    };
    let provenance = match (&grasps.store_id, grasps.generation) {
        (Some(id), Some(generation)) => format!("@{id}:{generation}"),
        _ => String::new(),
    };
    grasps
        .grasps
        .iter()
        .map(|g| {
            let [px, py, pz] = g.pose.translation;
            let [qx, qy, qz, qw] = g.pose.rotation;
            let [ax, ay, az] = g.approach.unwrap_or([0.0; 3]);
            let positions = joint_names
                .iter()
                .map(|n| g.joints.get(n).copied().unwrap_or(0.0))
                .collect();
            Grasp {
                id: format!(
                    "{}/{}/{}{}",
                    grasps.object,
                    grasps.hand,
                    g.grasp_id
                        .map_or_else(|| format!("rank{}", g.rank), |i| i.to_string()),
                    provenance
                ),
                pre_grasp_posture: JointTrajectory {
                    joint_names: joint_names.to_vec(),
                    points: vec![TrajectoryPoint {
                        positions: preshape_joints(&g.preshape)
                            .unwrap_or_else(|| vec![0.0; joint_names.len()]),
                    }],
                },
                grasp_posture: JointTrajectory {
                    joint_names: joint_names.to_vec(),
                    points: vec![TrajectoryPoint { positions }],
                },
                grasp_pose: PoseStamped {
                    header: header(),
                    pose: Pose {
                        position: Point {
                            x: px,
                            y: py,
                            z: pz,
                        },
                        orientation: Quaternion {
                            x: qx,
                            y: qy,
                            z: qz,
                            w: qw,
                        },
                    },
                },
                grasp_quality: g.epsilon,
                pre_grasp_approach: GripperTranslation {
                    direction: Vector3Stamped {
                        header: header(),
                        vector: Point {
                            x: ax,
                            y: ay,
                            z: az,
                        },
                    },
                    desired_distance: APPROACH_DESIRED_DISTANCE,
                    min_distance: APPROACH_DESIRED_DISTANCE / 2.0,
                },
            }
        })
        .collect()
}
