//! Placeholder: the shared constructive genome is being written (issue 2).
#![allow(missing_docs)]
use serde::{Deserialize, Serialize};

/// Placeholder.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Genome;

/// Placeholder.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum NeuronKind {
    /// Excitatory.
    Excitatory,
    /// Inhibitory.
    Inhibitory,
}
