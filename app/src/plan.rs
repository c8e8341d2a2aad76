//! One object without a store: the whole pipeline (`plan`) or matching only (`match`), with
//! the object and hand from [`crate::input`]. Each returns a report struct that the CLI
//! prints; new figures (per-stage timings, ...) go into the report.

use crate::input::{self, LoadOptions, LoadedHand, LoadedObject};
use graspdb_builder::descriptor::patch::{check_describe, describe_samples_within};
use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::matching::hand_patch::descriptor_params;
use graspdb_builder::matching::{match_object, MatchOutcome};
use graspdb_builder::mesh::sampling::sample_vertices;
use graspdb_builder::pipeline::{describe_hand_patch, plan_object, PlanResult};
use graspdb_schema::{BuildParameters, PatchDescriptor};
use std::path::Path;

/// Why a single-object run failed (every message names the file, hand or preshape).
#[derive(Debug, thiserror::Error)]
pub enum PlanFailure {
    #[error(transparent)]
    Input(#[from] input::InputError),
    #[error(transparent)]
    UnknownPreshape(#[from] input::UnknownPreshape),
    #[error("hand {origin}: {reason}")]
    Hand { origin: String, reason: String },
    #[error("{file}: {reason}")]
    Pipeline { file: String, reason: String },
}

/// The object and hand of a single-object run.
pub struct Inputs {
    pub object: LoadedObject,
    pub hand: LoadedHand,
    pub kinematics: HandKinematics,
}

/// Loads the mesh and the hand (a `--hand` spec), and checks the preshape.
pub fn inputs(
    mesh: &Path,
    load: &LoadOptions,
    hand: &str,
    preshape: Option<&str>,
) -> Result<Inputs, PlanFailure> {
    let object = input::load_object(mesh, load)?;
    let hand = input::load_hand(hand)?;
    if let Some(p) = preshape {
        input::check_preshape(&hand.model, p)?;
    }
    let kinematics = HandKinematics::new(&hand.model).map_err(|e| PlanFailure::Hand {
        origin: hand.origin.clone(),
        reason: e.to_string(),
    })?;
    Ok(Inputs {
        object,
        hand,
        kinematics,
    })
}

/// What `plan` computed for one object and preshape.
pub struct PlanReport {
    pub inputs: Inputs,
    pub preshape: String,
    /// Placements (by Ds), grasps in rank order, and the reasons when none is stable.
    pub result: PlanResult,
    /// How many top placements went through the final configuration.
    pub candidates: usize,
}

/// The whole pipeline for one object and one preshape (paper §IV–V).
pub fn plan(
    mesh: &Path,
    load: &LoadOptions,
    hand: &str,
    preshape: &str,
    params: &BuildParameters,
) -> Result<PlanReport, PlanFailure> {
    let started = std::time::Instant::now();
    let inputs = inputs(mesh, load, hand, Some(preshape))?;
    let load_seconds = started.elapsed().as_secs_f64();
    let mut result = plan_object(
        &inputs.object.prepared.mesh,
        &inputs.kinematics,
        preshape,
        params,
        &load.budget,
    )
    .map_err(|e| PlanFailure::Pipeline {
        file: mesh.display().to_string(),
        reason: e.to_string(),
    })?;
    result.timings.load = load_seconds;
    let candidates = result
        .placements
        .len()
        .min(params.matching.top_candidates as usize);
    Ok(PlanReport {
        inputs,
        preshape: preshape.to_string(),
        result,
        candidates,
    })
}

/// What `match` computed: the object's descriptors and the ranked placements (by Ds).
pub struct MatchReport {
    pub inputs: Inputs,
    pub preshape: String,
    pub descriptors: Vec<PatchDescriptor>,
    /// Sampled vertices whose patch could not be described.
    pub undescribed: usize,
    pub outcome: MatchOutcome,
}

/// Surface matching only (paper §IV, Fig. 6): object descriptors, hand patch, filters, Ds.
pub fn match_placements(
    mesh: &Path,
    load: &LoadOptions,
    hand: &str,
    preshape: &str,
    params: &BuildParameters,
) -> Result<MatchReport, PlanFailure> {
    let inputs = inputs(mesh, load, hand, Some(preshape))?;
    let pipeline = |reason: String| PlanFailure::Pipeline {
        file: mesh.display().to_string(),
        reason,
    };
    let (hand_descriptor, _) =
        describe_hand_patch(&inputs.kinematics, preshape, params, &load.budget)
            .map_err(|e| pipeline(e.to_string()))?;
    let object = &inputs.object.prepared.mesh;
    let dp = descriptor_params(&params.geodesic);
    // Before the sampler: it and the descriptors are sized by the mesh and --samples.
    check_describe(object, params.sampling.samples as usize, &dp, &load.budget)
        .map_err(|e| pipeline(e.to_string()))?;
    let samples = sample_vertices(
        object,
        params.sampling.samples as usize,
        params.sampling.seed,
    );
    let described = describe_samples_within(object, &samples, &dp, &load.budget)
        .map_err(|e| pipeline(e.to_string()))?;
    let mut descriptors = Vec::with_capacity(samples.len());
    let mut undescribed = 0;
    for d in described {
        match d {
            Ok(d) => descriptors.push(d),
            Err(e) => {
                undescribed += 1;
                // The error names the vertex itself ("... around vertex 8 ...").
                tracing::warn!("{}: patch not described: {e}", mesh.display());
            }
        }
    }
    let outcome = match_object(&hand_descriptor, &descriptors, &params.matching)
        .map_err(|e| pipeline(e.to_string()))?;
    Ok(MatchReport {
        inputs,
        preshape: preshape.to_string(),
        descriptors,
        undescribed,
        outcome,
    })
}
