//! A `custom` environment: the binary refuses to build it, with one line,
//! and writes nothing.

use super::common::fails;

const CONFIG: &str = "representation = \"spiking\"\ntrials = 10\nrepeats = 1\nseed = 1\n\n[environment]\nkind = \"custom\"\nname = \"corridor\"\n";

#[test]
fn the_binary_refuses_a_custom_environment() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("corridor.toml"), CONFIG).unwrap();
    let out = tmp.path().join("out");
    let o = out.to_str().unwrap();
    fails(
        tmp.path(),
        &["run", "corridor.toml", "--out", o],
        "user environment",
    );
    assert!(!out.exists(), "nothing written");
    fails(tmp.path(), &["optimal", "corridor.toml"], "`corridor`");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("config.toml"), CONFIG).unwrap();
    fails(tmp.path(), &["resume", o], "stcs_cli::custom");
    fails(
        tmp.path(),
        &[
            "trace",
            "custom",
            "--set",
            "name=c",
            "--start",
            "0.1",
            "--actions",
            "0",
        ],
        "user environment",
    );
}

#[test]
fn a_custom_environment_needs_a_name() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(
        tmp.path().join("c.toml"),
        CONFIG.replace("\"corridor\"", "\"\""),
    )
    .unwrap();
    fails(tmp.path(), &["show-config", "c.toml"], "environment.name");
}
