//! `stcs replay`: pictures of learned paths from snapshots.

use super::common::*;
use super::robot::TINY_ROBOT;
use std::path::Path;

fn nonempty(p: &Path, min: u64) {
    let len = std::fs::metadata(p).map(|m| m.len()).unwrap_or(0);
    assert!(len > min, "{} missing or small ({len} bytes)", p.display());
}

/// A one-repeat smoke run of `trials` trials into `out`, with snapshots at
/// the trials of the TOML list `snapshots`.
fn smoke_run(dir: &Path, out: &str, trials: &str, snapshots: &str) {
    let snapshots = format!("snapshots={snapshots}");
    ok(
        dir,
        &[
            "run",
            "smoke",
            "--quiet",
            "--out",
            out,
            "--trials",
            trials,
            "--repeats",
            "1",
            "--set",
            &snapshots,
        ],
    );
}

#[test]
fn replay_after_a_tiny_robot_run() {
    let t = tempfile::tempdir().unwrap();
    let mut args = vec!["run", "robot", "--quiet", "--out", "r"];
    args.extend_from_slice(TINY_ROBOT);
    ok(t.path(), &args);
    let out = ok(t.path(), &["replay", "r"]);
    assert_eq!(out.lines().count(), 3, "{out}");
    assert!(
        out.lines().next().unwrap().starts_with("trial 1: ") && out.contains("agent steps"),
        "{out}"
    );
    for ext in ["svg", "png"] {
        nonempty(&t.path().join(format!("r/replay/repeat-0.{ext}")), 1000);
    }
    let svg = std::fs::read_to_string(t.path().join("r/replay/repeat-0.svg")).unwrap();
    assert!(svg.contains("trial 6:") && svg.contains("light"), "titles");
    // Replays only read: the snapshots and checkpoint are unchanged, and a
    // second replay draws the same picture.
    let snap = std::fs::read(t.path().join("r/repeat-1/snapshot-4.json")).unwrap();
    // Trials 4 and 6 of repeat 1 to `out`; returns stdout.
    let replay_4_6 = |out: &str| {
        ok(
            t.path(),
            &[
                "replay", "r", "--repeat", "1", "--trials", "4,6", "--out", out,
            ],
        )
    };
    replay_4_6("pics/one.svg");
    assert_eq!(
        std::fs::read(t.path().join("r/repeat-1/snapshot-4.json")).unwrap(),
        snap
    );
    nonempty(&t.path().join("pics/one.svg"), 1000);
    nonempty(&t.path().join("pics/one.png"), 1000);
    let again = replay_4_6("pics/two.png");
    assert_eq!(
        std::fs::read(t.path().join("pics/one.svg")).unwrap(),
        std::fs::read(t.path().join("pics/two.svg")).unwrap()
    );
    assert_eq!(again.lines().count(), 2);
}

#[test]
fn replay_after_a_tiny_grid_run_includes_the_checkpoint() {
    let t = tempfile::tempdir().unwrap();
    smoke_run(t.path(), "g", "20", "[2,10]");
    let out = ok(t.path(), &["replay", "g", "--out", "gdir"]);
    let firsts: Vec<&str> = out.lines().map(|l| l.split(':').next().unwrap()).collect();
    assert_eq!(firsts, ["trial 2", "trial 10", "trial 20 (ckpt)"], "{out}");
    nonempty(&t.path().join("gdir/repeat-0.svg"), 1000);
    nonempty(&t.path().join("gdir/repeat-0.png"), 1000);
}

#[test]
fn replay_errors_are_one_line() {
    let t = tempfile::tempdir().unwrap();
    smoke_run(t.path(), "g", "10", "[2]");
    let line = fails(t.path(), &["replay", "g", "--trials", "2,7"], "trial 7");
    assert!(line.contains("available: 2, 10 (checkpoint)"), "{line}");
    assert!(!t.path().join("g/replay").exists(), "nothing half-written");
    fails(t.path(), &["replay", "g", "--repeat", "3"], "--repeat 3");
    fails(t.path(), &["replay", "nowhere"], "not a run directory");
    fails(t.path(), &["replay", "g", "--out", "x.jpg"], ".jpg");
    ok(
        t.path(),
        &[
            "run",
            "mountain-car",
            "--quiet",
            "--out",
            "mc",
            "--trials",
            "2",
            "--repeats",
            "1",
            "--set",
            "engine.population=20",
            "--set",
            "engine.max_macro_steps=3",
        ],
    );
    fails(t.path(), &["replay", "mc"], "mountain-car");
}
