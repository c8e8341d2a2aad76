//! Where one object's seconds go: wall-clock time per pipeline stage, as `plan --json` prints
//! it (`"timings"`) and the batch build records it.

use serde::{Deserialize, Serialize};

/// Seconds (wall clock) spent in each stage of one object's plan, and how many candidates
/// went through the final configuration. A stage that did not run (a stored hand patch or
/// stored descriptors reused by the build) counts 0.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimings {
    /// Reading and cleaning the mesh file (and scaling it).
    pub load: f64,
    /// Object sampling and patch descriptors (paper §IV-A–C).
    pub descriptors: f64,
    /// The hand mesh of the preshape and its contact-zone patch (paper §IV-B).
    pub hand_patch: f64,
    /// Filters, dissimilarity and placements (paper §IV-B–D).
    pub matching: f64,
    /// Palm and finger adjustment, contacts and ε of every candidate (paper §V).
    pub final_configuration: f64,
    /// Candidates that went through the final configuration.
    pub candidates: usize,
}

impl StageTimings {
    /// The sum of the stage times.
    pub fn total(&self) -> f64 {
        self.load + self.descriptors + self.hand_patch + self.matching + self.final_configuration
    }

    /// Adds `other`'s stage times and candidates to these (several preshapes of one object).
    pub fn accumulate(&mut self, other: &StageTimings) {
        self.load += other.load;
        self.descriptors += other.descriptors;
        self.hand_patch += other.hand_patch;
        self.matching += other.matching;
        self.final_configuration += other.final_configuration;
        self.candidates += other.candidates;
    }
}
