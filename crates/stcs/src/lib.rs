//! # stcs — Spiking TCS
//!
//! An accuracy-based temporal learning classifier system (XCSF with computed
//! prediction, under the TCS drop-decision cycle and temporal reward) whose
//! classifiers are small evolved spiking neural networks, after Howard, Bull
//! & Lanzi, "A Cognitive Architecture Based on a Learning Classifier System
//! with Spiking Classifiers". The same engine runs the paper's baseline with
//! MLP classifiers.
//!
//! The building blocks:
//! - [`net`]: the classifier networks ([`net::Spiking`], [`net::Mlp`]) behind
//!   the [`net::Network`] trait;
//! - [`env`](mod@env): the [`env::Environment`] trait the tasks implement (the paper's
//!   tasks live in the `stcs-envs` crate);
//! - [`lcs`]: the XCSF machinery (classifiers, population, GA);
//! - [`tcs`]: the trial loop with the drop-decision cycle;
//! - [`experiment`]: seeded repeats and metrics;
//! - [`rng`]: the one seeded generator.
//!
//! The library does no file I/O and never prints.
//!
//! Runnable examples: `examples/custom_env.rs` defines a new environment in
//! 31 lines and learns it through [`experiment::Repeat`]
//! (`cargo run --release -p stcs --example custom_env`; docs/CUSTOM_ENV.md);
//! the crate docs of `stcs-envs`, which provides the paper's tasks, run
//! Spiking TCS on the grid world. The `stcs` binary (`stcs-cli`) runs whole
//! experiments from TOML configs.

#![deny(missing_docs)]

pub mod env;
pub mod experiment;
pub mod lcs;
pub mod net;
mod prefetch;
pub mod rng;
pub mod tcs;
