//! The per-object flow after matching, shared by `graspdb plan` and the batch build: for each
//! ranked placement, the palm adjustment, the finger adjustment (fingers stop on the object
//! or on the hand's other links), a whole-hand penetration check against the object and
//! against itself, the clustered contacts and the Ferrari–Canny ε (paper §V).
//!
//! [`final_configuration`] handles one placement; [`finalize_placements`] runs the top
//! candidates in parallel (rayon; each task builds its own qhull instance) and explains, when
//! no stable grasp comes out, why.

use crate::adjustment::{
    adjust_fingers, adjust_palm, centre_parallel_jaws, free_threshold, hand_self_overlap,
    links_penetration, palm_neighbourhood, ArticulatedHand, HandAtObject, HandStructure, PalmStart,
    ParallelJaw,
};
use crate::budget::{BudgetError, MemoryBudget, Site};
use crate::collision::ObjectModel;
use crate::hand::self_penetration::SELF_PENETRATION_LIMIT;
use crate::stability::contacts::hand_contacts;
use crate::stability::{grasp_quality_within, hull_bytes, FrictionModel, QualityMetric};
use graspdb_schema::grasp::{BodyPose, Contact, Grasp, HandPlacement};
use graspdb_schema::params::BuildParameters;
use graspdb_schema::{Pose, StageTimings};
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use std::time::Instant;

/// Why a placement gave no grasp.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Rejection {
    #[error("placement pose is not a valid rigid transform")]
    InvalidPose,
    #[error("no penetration-free palm pose in the sampled neighbourhood")]
    NoPenetrationFreePose,
    #[error("a finger penetrates the object or another link even opened to its limit")]
    FingerPenetrates,
    /// Two links that no joint joins overlap deeper than [`SELF_PENETRATION_LIMIT`] in the
    /// final configuration (the depth is left out so that equal causes tally together).
    #[error("links {0:?} and {1:?} of the hand overlap by more than 0.5 mm")]
    SelfCollision(String, String),
    #[error("contact quality failed: {0}")]
    Quality(String),
}

/// A placement to finish: the matched pose, the contact point rotations are taken about, and
/// the object's outward normal there (the retreat direction).
#[derive(Debug, Clone, Copy)]
pub struct Candidate<'a> {
    pub placement: &'a HandPlacement,
    /// 0-based rank by Ds.
    pub rank: u32,
    pub pivot: Point3<f64>,
    pub retreat: Vector3<f64>,
}

/// The friction model of the build parameters for `object`: μ and cone edges from
/// `params.stability`, torque scaled by the object's largest vertex distance from its volume
/// centroid, about that centroid (as GraspIt does).
pub fn friction_model(params: &BuildParameters, object: &ObjectModel) -> FrictionModel {
    FrictionModel {
        mu: params.stability.friction,
        edges: params.stability.cone_edges,
        torque_scale: object.max_radius.max(1e-9),
        centre: object.centroid,
    }
}

/// Contacts as the (point, outward normal) pairs the wrench hull takes.
pub fn contact_pairs(contacts: &[Contact]) -> Vec<(Point3<f64>, Vector3<f64>)> {
    contacts
        .iter()
        .map(|c| (Point3::from(c.point), Vector3::from(c.normal)))
        .collect()
}

/// One placement → one grasp (stable or not), or the reason it has none, with the wrench hull
/// within `budget`.
pub fn final_configuration(
    hand: &impl ArticulatedHand,
    structure: &HandStructure,
    object: &ObjectModel,
    preshape: (&str, &[f64]),
    candidate: &Candidate<'_>,
    params: &BuildParameters,
    budget: &MemoryBudget,
) -> Result<Grasp, Rejection> {
    let adj = &params.adjustment;
    let pose = candidate
        .placement
        .pose
        .to_isometry()
        .ok_or(Rejection::InvalidPose)?;
    let hood = palm_neighbourhood(adj, &candidate.retreat);
    let start = PalmStart {
        pose,
        pivot: candidate.pivot,
        joints: preshape.1,
    };
    let palm = adjust_palm(hand, structure, object, &start, &hood, adj)
        .ok_or(Rejection::NoPenetrationFreePose)?;
    let at = HandAtObject {
        hand,
        structure,
        object,
        params: adj,
    };
    let pose = centre_parallel_jaws(&at, &palm.pose, preshape.1);
    let fingers = adjust_fingers(hand, structure, object, &pose, preshape.1, adj);
    let all = vec![true; structure.palm_links.len()];
    let tol = free_threshold(adj);
    if fingers.penetrating()
        || links_penetration(hand, object, &pose, &fingers.joints, &all, tol) > tol
    {
        return Err(Rejection::FingerPenetrates);
    }
    // The finger adjustment keeps every link it moves within half the tolerance of the other
    // links, so for a validated hand this holds by construction; it is checked on the whole
    // hand anyway because it is a promise about every grasp returned (design.md, "Truth"),
    // not about one stage.
    if let Some(o) = hand_self_overlap(hand, structure, &fingers.joints) {
        if o.depth > SELF_PENETRATION_LIMIT {
            let name = |l: u16| {
                hand.model()
                    .links
                    .get(usize::from(l))
                    .map_or_else(|| format!("#{l}"), |l| l.name.clone())
            };
            return Err(Rejection::SelfCollision(name(o.links.0), name(o.links.1)));
        }
    }
    let bodies: Vec<_> = hand
        .root_bodies(&fingers.joints)
        .into_iter()
        .map(|b| b.moved(&pose))
        .collect();
    let st = &params.stability;
    let contacts = hand_contacts(
        object,
        &bodies,
        st.contact_distance,
        st.contacts_per_link as usize,
    );
    let q = grasp_quality_within(
        &contact_pairs(&contacts),
        &friction_model(params, object),
        QualityMetric::L1,
        budget,
    )
    .map_err(|e| Rejection::Quality(e.to_string()))?;
    Ok(Grasp {
        preshape: preshape.0.to_string(),
        placement_rank: candidate.rank,
        sample: candidate.placement.sample,
        pose: Pose::from_isometry(&pose),
        joints: fingers.joints,
        dissimilarity: candidate.placement.dissimilarity,
        epsilon: q.epsilon,
        stable: q.stable,
        contacts,
        bodies: bodies
            .iter()
            .map(|b| BodyPose {
                link: b.link,
                pose: Pose::from_isometry(&b.pose),
                semi_axes: b.shape.semi_axes,
                exponents: b.shape.exponents,
            })
            .collect(),
    })
}

/// Outcome of a penetration-free final configuration that touches nothing within the contact
/// distance.
pub const NO_CONTACTS: &str = "penetration-free but no contacts (the hand touches nothing)";
/// Outcome of a penetration-free final configuration whose contacts are not force-closure.
pub const NOT_FORCE_CLOSURE: &str =
    "penetration-free but ε ≤ 1e-3 (the stability floor): contacts not force-closure";

/// The final configurations of many candidates.
#[derive(Debug, Clone, PartialEq)]
pub struct Finalized {
    /// Penetration-free grasps in rank order (`graspdb_schema::grasp::quality_order`).
    pub grasps: Vec<Grasp>,
    /// Candidates tried.
    pub tried: usize,
    /// Human-readable reasons, one line per cause with its count (always filled; the first
    /// line says why there is no stable grasp when there is none).
    pub reasons: Vec<String>,
}

/// Runs [`final_configuration`] on every candidate (in parallel) and tallies the
/// outcomes.
pub fn finalize_placements<H: ArticulatedHand + Sync>(
    hand: &H,
    structure: &HandStructure,
    object: &ObjectModel,
    preshape: (&str, &[f64]),
    candidates: &[Candidate<'_>],
    params: &BuildParameters,
    budget: &MemoryBudget,
) -> Finalized {
    let results: Vec<Result<Grasp, Rejection>> = candidates
        .par_iter()
        .map(|c| final_configuration(hand, structure, object, preshape, c, params, budget))
        .collect();
    let mut grasps = Vec::new();
    let mut tally: std::collections::BTreeMap<String, usize> = Default::default();
    for r in results {
        match r {
            Ok(g) => grasps.push(g),
            Err(e) => *tally.entry(e.to_string()).or_default() += 1,
        }
    }
    let unstable = grasps.iter().filter(|g| !g.stable).count();
    let stable = grasps.len() - unstable;
    let no_contacts = grasps
        .iter()
        .filter(|g| !g.stable && g.contacts.is_empty())
        .count();
    // The one rank order (stable, ε, Ds), so `plan`'s ranks are `query`'s.
    graspdb_schema::grasp::rank_grasps(&mut grasps);
    if no_contacts > 0 {
        *tally.entry(NO_CONTACTS.to_string()).or_default() += no_contacts;
    }
    if unstable > no_contacts {
        *tally.entry(NOT_FORCE_CLOSURE.to_string()).or_default() += unstable - no_contacts;
    }
    let mut reasons = Vec::new();
    if candidates.is_empty() {
        reasons.push("no stable grasp: matching produced no placement to finish".to_string());
    } else if stable == 0 {
        // The most frequent outcome is the headline (ties: the first in text order).
        let main = tally
            .iter()
            .rev()
            .max_by_key(|(_, n)| **n)
            .map(|(r, _)| r.clone())
            .unwrap_or_else(|| NOT_FORCE_CLOSURE.to_string());
        reasons.push(format!("no stable grasp: {main}"));
    }
    // Most frequent first.
    let mut lines: Vec<(&String, &usize)> = tally.iter().collect();
    lines.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
    for (r, n) in lines {
        reasons.push(format!("{n} of {} placements: {r}", candidates.len()));
    }
    Finalized {
        grasps,
        tried: candidates.len(),
        reasons,
    }
}

// ---- whole-object flow (needs hand, geodesic, matching on main) ----

/// Everything `plan` needs of one object and one preshape.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanResult {
    /// Ranked placements: matching's (all survivors of both filters, by Ds), or for a
    /// parallel jaw its antipodal ones (by antipodal angle, [`jaw_grip`]).
    pub placements: Vec<HandPlacement>,
    /// Penetration-free grasps of the top candidates, in rank order (stable, ε, Ds).
    pub grasps: Vec<Grasp>,
    /// Why there is no stable grasp (first line) and how each candidate ended.
    pub reasons: Vec<String>,
    /// Seconds per stage and the candidate count (`load` is the caller's: 0 here).
    pub timings: StageTimings,
}

/// Stages of [`plan_object`] that can fail outright (a bad hand or preshape, a mesh the
/// descriptors cannot use). Per-candidate failures are reasons, not errors.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    #[error("hand: {0}")]
    Hand(#[from] crate::hand::HandError),
    #[error("hand patch of preshape {preshape:?}: {reason}")]
    HandPatch { preshape: String, reason: String },
    #[error("matching: {0}")]
    Matching(#[from] crate::matching::MatchError),
    #[error("collision model: {0}")]
    Collision(#[from] crate::collision::CollisionError),
    #[error(transparent)]
    Structure(#[from] crate::adjustment::StructureError),
    /// An allocation the input drives would exceed the memory budget (nothing of its size was
    /// allocated).
    #[error(transparent)]
    Budget(#[from] BudgetError),
}

/// Checks the largest wrench hull a grasp of a hand with `links` links can need: contacts are
/// clustered to at most `contacts_per_link` per link, each with `cone_edges` primitive
/// wrenches, so no hull of this plan has more than links × contacts_per_link × cone_edges
/// points ([`crate::stability::hull_bytes`] grows with the points). Checked once, before any
/// candidate runs, so a plan over budget fails as a whole rather than one rejection per
/// candidate.
pub fn check_hull(
    links: usize,
    params: &BuildParameters,
    budget: &MemoryBudget,
) -> Result<(), BudgetError> {
    let st = &params.stability;
    let contacts = links.saturating_mul(st.contacts_per_link as usize);
    let points = contacts.saturating_mul(st.cone_edges as usize);
    budget.check(Site::Hull, hull_bytes(points), || {
        format!(
            "up to {contacts} contacts ({links} links × {} per link) × {} cone edges = {points} \
             wrench points",
            st.contacts_per_link, st.cone_edges
        )
    })
}

/// The object's smallest width: its extent along the principal axis of least spread.
pub fn object_min_width(mesh: &crate::mesh::SurfaceMesh) -> f64 {
    let n = mesh.positions.len();
    if n == 0 {
        return 0.0;
    }
    let mean = mesh
        .positions
        .iter()
        .fold(Vector3::zeros(), |a, p| a + p.coords)
        / n as f64;
    let mut cov = nalgebra::Matrix3::zeros();
    for p in &mesh.positions {
        let d = p.coords - mean;
        cov += d * d.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(cov);
    let mut widths = [0.0f64; 3];
    for (k, w) in widths.iter_mut().enumerate() {
        let axis = eig.eigenvectors.column(k).into_owned();
        let (lo, hi) =
            mesh.positions
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    let t = (p.coords - mean).dot(&axis);
                    (lo.min(t), hi.max(t))
                });
        *w = hi - lo;
    }
    widths.iter().copied().fold(f64::INFINITY, f64::min)
}

/// The largest span of the hand opened fully (every finger joint at its opening limit): the
/// diameter of its bodies' bounding sphere about the hand's centre, an upper bound on any
/// aperture.
pub fn hand_span(hand: &impl ArticulatedHand, structure: &HandStructure, joints: &[f64]) -> f64 {
    let bodies = hand.root_bodies(&structure.opened(hand, joints));
    let mut best: f64 = 0.0;
    for a in &bodies {
        for b in &bodies {
            let d = (a.pose.translation.vector - b.pose.translation.vector).norm()
                + a.shape.bounding_radius()
                + b.shape.bounding_radius();
            best = best.max(d);
        }
    }
    best
}

/// The placements of one preshape (joint values `joints`) on an object, best first: for a
/// parallel jaw ([`jaw_grip`]) its antipodal placements, for any other hand the survivors of
/// matching its hand patch, by Ds.
fn place(
    input: &Described<'_>,
    object: &ObjectModel,
    structure: &HandStructure,
    joints: &[f64],
    params: &BuildParameters,
) -> Result<Vec<HandPlacement>, PlanError> {
    Ok(match jaw_grip(input.kin, structure, joints) {
        Some(grip) => crate::matching::antipodal::antipodal_placements(
            object,
            input.descriptors,
            &grip,
            params.stability.friction,
        ),
        None => {
            crate::matching::match_object(input.hand_patch, input.descriptors, &params.matching)?
                .placements
        }
    })
}

/// One object and one preshape, described: what [`plan_with_descriptors`] finishes and
/// [`plan_placements`] places (the batch build reuses stored object descriptors and hand
/// patches).
#[derive(Debug, Clone, Copy)]
pub struct Described<'a> {
    pub mesh: &'a crate::mesh::SurfaceMesh,
    /// The object's patch descriptors ([`describe_object`]); placements index them.
    pub descriptors: &'a [graspdb_schema::PatchDescriptor],
    /// The preshape's hand patch ([`describe_hand_patch`]).
    pub hand_patch: &'a graspdb_schema::PatchDescriptor,
    pub kin: &'a crate::hand::kinematics::HandKinematics,
    pub preshape: &'a str,
}

/// The placements `plan` finishes for one preshape, without finishing them (`render
/// --placements`): what [`plan_with_descriptors`] ranks.
pub fn plan_placements(
    input: &Described<'_>,
    params: &BuildParameters,
    budget: &MemoryBudget,
) -> Result<Vec<HandPlacement>, PlanError> {
    let joints = input.kin.preshape(input.preshape)?;
    let structure = HandStructure::new(input.kin.model())?;
    let object = ObjectModel::within(input.mesh, params.adjustment.surface_spacing, budget)?;
    place(input, &object, &structure, &joints, params)
}

/// The grip of a hand whose one finger is a parallel jaw (`adjustment::parallel_jaw`): such a
/// hand is placed on antipodal point pairs (`matching::antipodal`) instead of by matching its
/// hand patch. `None` for any other hand.
pub fn jaw_grip(
    kin: &crate::hand::kinematics::HandKinematics,
    structure: &HandStructure,
    joints: &[f64],
) -> Option<crate::adjustment::parallel_jaw::JawGrip> {
    let [jaw] = ParallelJaw::find(kin, structure, joints).try_into().ok()?;
    if structure.fingers.len() != 1 {
        return None;
    }
    let (anchor, _) = crate::hand::contact_zone::anchor(kin, joints);
    jaw.grip(kin, structure, joints, &anchor)
}

/// Descriptor parameters from the build's geodesic parameters (objects and hand alike).
fn descriptor_params(params: &BuildParameters) -> crate::descriptor::patch::DescriptorParams {
    crate::descriptor::patch::DescriptorParams {
        radius: params.geodesic.radius,
        circles: usize::from(params.geodesic.circles),
        points: usize::from(params.geodesic.points),
    }
}

/// The object half of the descriptors: `sampling.samples` vertices spread over the surface,
/// each described by its geodesic circles (paper §IV-A to §IV-C). Patches that cannot be
/// described (a degenerate neighbourhood) are left out; the returned list is what
/// `HandPlacement::sample` indexes. The sampling, fast marching and descriptors are checked
/// against `budget` ([`crate::descriptor::patch::describe_bytes`]) before any of them runs.
pub fn describe_object(
    mesh: &crate::mesh::SurfaceMesh,
    params: &BuildParameters,
    budget: &MemoryBudget,
) -> Result<Vec<graspdb_schema::PatchDescriptor>, BudgetError> {
    let dp = descriptor_params(params);
    let samples = params.sampling.samples as usize;
    crate::descriptor::patch::check_describe(mesh, samples, &dp, budget)?;
    let samples = crate::mesh::sampling::sample_vertices(mesh, samples, params.sampling.seed);
    let topo = crate::geodesic::MeshTopology::new(mesh);
    Ok(
        crate::descriptor::patch::describe_samples_with(mesh, &topo, &samples, &dp, false)
            .into_iter()
            .filter_map(Result::ok)
            .collect(),
    )
}

/// The hand patch of one preshape (paper §IV-B): the contact-zone patch of the preshape's hand
/// mesh, with normals negated (`matching::hand_patch`). Returns the descriptor and the hand
/// mesh it was computed on. The hand mesh is checked against `budget` before its grid is
/// allocated.
pub fn describe_hand_patch(
    kin: &crate::hand::kinematics::HandKinematics,
    preshape: &str,
    params: &BuildParameters,
    budget: &MemoryBudget,
) -> Result<(graspdb_schema::PatchDescriptor, crate::hand::HandMesh), PlanError> {
    let patch = crate::matching::hand_patch::hand_patch_within(
        kin,
        preshape,
        &params.hand_mesh,
        &params.geodesic,
        budget,
    )
    .map_err(|e| PlanError::HandPatch {
        preshape: preshape.to_string(),
        reason: e.to_string(),
    })?;
    Ok((patch.descriptor, patch.mesh))
}

/// The whole per-object flow for one preshape: hand patch, object descriptors, matching, then
/// the final configuration of the top `matching.top_candidates` placements, every
/// input-driven allocation within `budget`.
pub fn plan_object(
    mesh: &crate::mesh::SurfaceMesh,
    kin: &crate::hand::kinematics::HandKinematics,
    preshape: &str,
    params: &BuildParameters,
    budget: &MemoryBudget,
) -> Result<PlanResult, PlanError> {
    let t = Instant::now();
    let (hand_descriptor, _) = describe_hand_patch(kin, preshape, params, budget)?;
    let hand_patch = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let descriptors = describe_object(mesh, params, budget)?;
    let described = t.elapsed().as_secs_f64();
    let input = Described {
        mesh,
        descriptors: &descriptors,
        hand_patch: &hand_descriptor,
        kin,
        preshape,
    };
    let mut plan = plan_with_descriptors(&input, params, budget)?;
    plan.timings.hand_patch = hand_patch;
    plan.timings.descriptors = described;
    Ok(plan)
}

/// [`plan_object`] from descriptors computed earlier ([`Described`]): placement, then the
/// final configuration of the top
/// candidates, with the reasons when no stable grasp exists. The object's surface points and
/// the largest wrench hull a grasp can have ([`check_hull`]) are checked against `budget`
/// before anything of their size is allocated.
pub fn plan_with_descriptors(
    input: &Described<'_>,
    params: &BuildParameters,
    budget: &MemoryBudget,
) -> Result<PlanResult, PlanError> {
    let &Described {
        mesh,
        descriptors,
        kin,
        preshape,
        ..
    } = input;
    let joints = kin.preshape(preshape)?;
    check_hull(kin.model().links.len(), params, budget)?;
    // One palm neighbourhood per candidate in flight (one per rayon worker).
    let workers = rayon::current_num_threads() as u64;
    budget.check(
        Site::PalmSamples,
        crate::adjustment::palm::palm_neighbourhood_bytes(&params.adjustment)
            .saturating_mul(workers),
        || {
            format!(
                "{} samples per candidate, {workers} candidates at once",
                params.adjustment.palm_samples
            )
        },
    )?;
    let t = Instant::now();
    let structure = HandStructure::new(kin.model())?;
    let object = ObjectModel::within(mesh, params.adjustment.surface_spacing, budget)?;
    let placements = place(input, &object, &structure, &joints, params)?;
    let matching = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let top = (params.matching.top_candidates as usize).min(placements.len());
    let candidates: Vec<Candidate<'_>> = placements[..top]
        .iter()
        .enumerate()
        .filter_map(|(rank, p)| {
            let d = descriptors.get(p.sample as usize)?;
            Some(Candidate {
                placement: p,
                rank: rank as u32,
                pivot: Point3::from(d.position),
                retreat: Vector3::from(d.frame[2]),
            })
        })
        .collect();
    let mut done = finalize_placements(
        kin,
        &structure,
        &object,
        (preshape, &joints),
        &candidates,
        params,
        budget,
    );
    if !done.grasps.iter().any(|g| g.stable) {
        let width = object_min_width(mesh);
        let span = hand_span(kin, &structure, &joints);
        if width > span {
            done.reasons.insert(
                0,
                format!(
                    "no stable grasp: hand cannot open wide enough (the object's smallest width \
                     {width:.3} m exceeds the open hand's largest span {span:.3} m)"
                ),
            );
        }
    }
    let timings = StageTimings {
        matching,
        final_configuration: t.elapsed().as_secs_f64(),
        candidates: candidates.len(),
        ..StageTimings::default()
    };
    Ok(PlanResult {
        placements,
        grasps: done.grasps,
        reasons: done.reasons,
        timings,
    })
}
