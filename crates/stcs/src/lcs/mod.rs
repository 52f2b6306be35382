//! The XCSF machinery, generic over the classifier network: macroclassifiers
//! with computed prediction, the population, covering, deletion, the niche
//! GA and GA subsumption.

pub mod classifier;
pub mod ga;
pub mod params;
pub mod population;
#[cfg(test)]
pub(crate) mod testnet;

pub use classifier::Classifier;
pub use params::{
    BootstrapDiscount, CheckedParams, Decide, EmptyMatchSet, GaClock, GoalDiscount, Niche,
    ParamError, Params, PredictionUpdate, RewardTime, TDropTimer,
};
pub use population::{Population, PopulationSummary};
