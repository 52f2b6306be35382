//! Integration tests: the built `stcs` binary in temporary directories.

mod cli {
    pub mod actions;
    pub mod bad_input;
    pub mod common;
    pub mod config;
    pub mod custom;
    pub mod interrupt;
    pub mod merge;
    pub mod paper;
    pub mod replay;
    pub mod robot;
    pub mod run;
    pub mod slurm;
    pub mod sweep;
}
