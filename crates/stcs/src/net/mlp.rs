//! Placeholder: the Mlp network is being written (issue 2).
#![allow(missing_docs, unused_variables, clippy::todo)]

use super::*;

/// Placeholder.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Mlp {
    genome: Genome,
}

impl Network for Mlp {
    const KIND: &'static str = "mlp";
    fn random<R: Rng + ?Sized>(
        n_in: usize,
        init: &InitSpec,
        params: &NetParams,
        rng: &mut R,
    ) -> Self {
        todo!()
    }
    fn reset(&mut self) {}
    fn activate(&mut self, input: &[f64], params: &NetParams) -> Activation {
        todo!()
    }
    fn mutate<R: Rng + ?Sized>(&mut self, params: &NetParams, rng: &mut R) {
        todo!()
    }
    fn stats(&self) -> NetworkStats {
        todo!()
    }
    fn rates(&self) -> Rates {
        todo!()
    }
    fn same_genome(&self, other: &Self) -> bool {
        todo!()
    }
    fn n_inputs(&self) -> usize {
        todo!()
    }
}
