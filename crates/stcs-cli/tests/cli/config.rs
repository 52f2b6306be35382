//! Presets and configs.

use super::common::*;

#[test]
fn presets_lists_every_preset() {
    let t = tempfile::tempdir().unwrap();
    let out = ok(t.path(), &["presets"]);
    for p in [
        "mountain-car",
        "mountain-car-mlp",
        "grid-0.05",
        "grid-0.05-mlp",
        "grid-0.005",
        "grid-0.005-mlp",
        "robot",
        "robot-mlp",
        "smoke",
    ] {
        assert!(
            out.lines().any(|l| l.split_whitespace().next() == Some(p)),
            "{p} missing: {out}"
        );
    }
}

#[test]
fn show_config_prints_a_loadable_full_config() {
    let t = tempfile::tempdir().unwrap();
    let text = ok(
        t.path(),
        &["show-config", "grid-0.005", "--set", "engine.beta=0.3"],
    );
    for key in [
        "population = 20000",
        "t_drop = 200",
        "step = 0.005",
        "beta = 0.3",
        "[engine.init]",
        "[engine.net]",
        "metrics_interval = 50",
    ] {
        assert!(text.contains(key), "`{key}` missing:\n{text}");
    }
    std::fs::write(t.path().join("mine.toml"), &text).unwrap();
    assert_eq!(ok(t.path(), &["show-config", "mine.toml"]), text);
}

#[test]
fn robot_preset_has_six_hidden_at_half_connectivity() {
    let t = tempfile::tempdir().unwrap();
    let text = ok(t.path(), &["show-config", "robot"]);
    assert!(
        text.contains("hidden = 6") && text.contains("connection_prob = 0.5"),
        "{text}"
    );
}

#[test]
fn optimal_prints_grid_optimum() {
    let t = tempfile::tempdir().unwrap();
    let out = ok(t.path(), &["optimal", "grid-0.05"]);
    assert!(
        out.contains("optimal agent steps") && out.contains("optimal macro steps"),
        "{out}"
    );
}

/// A reader that goes away (`stcs optimal grid-0.05 | head -1`) ends the
/// program quietly, with success, and no panic.
#[test]
fn a_closed_stdout_is_not_a_panic() {
    use std::process::{Command, Stdio};
    let t = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_stcs"))
        .args(["optimal", "grid-0.05"])
        .current_dir(t.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // the reader is gone before anything is written
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{:?}: {err}", out.status);
    assert!(!err.contains("panicked"), "{err}");
}

/// The grid's goal judged on the observation: `optimal` reports the Monte
/// Carlo bound, below the true goal's exact optimum.
#[test]
fn optimal_with_the_goal_on_the_observation_is_a_bound() {
    let t = tempfile::tempdir().unwrap();
    let args = ["optimal", "grid-0.005", "--set"];
    let set = |v: &str| format!("environment.goal_on={v}");
    let out = ok(
        t.path(),
        &[&args[..], &[set("\"observation\"").as_str()]].concat(),
    );
    assert!(out.contains("goal on the observation"), "{out}");
    assert!(out.contains("optimal macro steps: 1.37"), "{out}");
    let exact = ok(
        t.path(),
        &[&args[..], &[set("\"position\"").as_str()]].concat(),
    );
    assert!(exact.contains("optimal macro steps: 1.407"), "{exact}");
}

/// The grid's noise on the position: `optimal` reports the Monte Carlo bound.
#[test]
fn optimal_under_position_noise_is_a_bound() {
    let t = tempfile::tempdir().unwrap();
    let out = ok(
        t.path(),
        &[
            "optimal",
            "grid-0.05",
            "--set",
            "environment.noise_on=\"position\"",
        ],
    );
    assert!(out.contains("upper bound on the optimum"), "{out}");
    fails(
        t.path(),
        &[
            "optimal",
            "grid-0.05",
            "--set",
            "environment.noise_on=\"both\"",
        ],
        "`environment.noise_on`: unknown variant `both`",
    );
}

#[test]
fn trace_prints_csv() {
    let t = tempfile::tempdir().unwrap();
    let out = ok(
        t.path(),
        &[
            "trace",
            "grid",
            "--set",
            "noise=0",
            "--start",
            "0.5,0.5",
            "--actions",
            "0,1,0",
        ],
    );
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "step,action,x,y,reward,done");
    assert_eq!(lines.len(), 5, "{out}");
    assert!(
        lines[1].starts_with("0,,0.5,0.5") && lines[2].starts_with("1,0,"),
        "{out}"
    );
}
