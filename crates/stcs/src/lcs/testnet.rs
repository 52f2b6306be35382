//! A scripted [`Network`] test double: its outputs are a script replayed
//! from the start of every trial (`reset`).

use crate::net::{Activation, InitSpec, NetParams, Network, NetworkStats, Rates};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// A network whose activations are scripted per call.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Scripted {
    /// Identity (genome equality compares it).
    pub id: u32,
    /// Activations returned by successive calls after a reset; the last one repeats.
    pub script: Vec<Activation>,
    /// Calls since the last reset (dynamic state: not serialized).
    #[serde(skip)]
    pub pos: usize,
}

/// An activation: `Some((out1, out2))` matches with those bits, `None` does not match.
pub fn act(bits: Option<(bool, bool)>) -> Activation {
    match bits {
        Some((a, b)) => Activation {
            out1: a,
            out2: b,
            dont_match: false,
            extra: 0,
        },
        None => Activation {
            out1: false,
            out2: false,
            dont_match: true,
            extra: 0,
        },
    }
}

impl Scripted {
    /// Always the same output.
    pub fn constant(id: u32, bits: Option<(bool, bool)>) -> Self {
        Self::script(id, &[bits])
    }

    /// A script of outputs.
    pub fn script(id: u32, bits: &[Option<(bool, bool)>]) -> Self {
        Self {
            id,
            script: bits.iter().map(|&b| act(b)).collect(),
            pos: 0,
        }
    }
}

impl Network for Scripted {
    const KIND: &'static str = "scripted";

    fn random<R: Rng + ?Sized>(_: usize, _: &InitSpec, _: &NetParams, rng: &mut R) -> Self {
        let bits = if rng.gen::<bool>() {
            Some((rng.gen(), rng.gen()))
        } else {
            None
        };
        Self::constant(rng.gen(), bits)
    }

    fn reset(&mut self) {
        self.pos = 0;
    }

    fn activate(&mut self, _input: &[f64], _: &NetParams) -> Activation {
        let a = self.script[self.pos.min(self.script.len() - 1)];
        self.pos += 1;
        a
    }

    fn mutate<R: Rng + ?Sized>(&mut self, _: &NetParams, rng: &mut R) {
        self.id = rng.gen();
        self.pos = 0;
    }

    fn stats(&self) -> NetworkStats {
        NetworkStats {
            hidden: 1,
            connected_hidden: 1,
            connections: 3,
            sites: 5,
        }
    }

    fn rates(&self) -> Rates {
        Rates {
            mu: 0.5,
            tau: 0.5,
            psi: 0.5,
            omega: 0.5,
        }
    }

    fn same_genome(&self, other: &Self) -> bool {
        self.id == other.id && self.script == other.script
    }

    fn n_inputs(&self) -> usize {
        2
    }

    fn action_bits(&self) -> usize {
        crate::net::ACTION_BITS
    }
}
