//! Integration tests: the built `stcs` binary in temporary directories.

mod cli {
    pub mod bad_input;
    pub mod common;
    pub mod config;
    pub mod paper;
    pub mod replay;
    pub mod robot;
    pub mod run;
    pub mod sweep;
}
