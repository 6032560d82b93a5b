//! Which pass of which evaluation a hitch message belongs to. Two questions, two enums:
//! the evaluation (the step's stages, or the evaluation at the committed state that an
//! `Observe` asks for, which shares the step number) and the pass within it (the passes
//! of integrator stage k, or the closing forward pass with the last accelerations).

use serde::{Deserialize, Serialize};

/// The evaluation a hitch message belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Evaluation {
    /// The stages of the step named by the envelope's step number.
    Step,
    /// The evaluation at the committed state that an `Observe` asks for.
    Observe,
}

/// The pass within an evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Phase {
    /// The forward and backward passes of integrator stage k (0 = first).
    Stage(u8),
    /// The closing forward pass: the last stage's accelerations down the train.
    Closing,
}

/// Where a hitch message stands in a step: evaluation and pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Stage {
    pub evaluation: Evaluation,
    pub phase: Phase,
}

impl Stage {
    pub fn new(evaluation: Evaluation, phase: Phase) -> Self {
        Self { evaluation, phase }
    }
}
