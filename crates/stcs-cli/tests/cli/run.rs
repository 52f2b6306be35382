//! Runs, determinism, resume, merging and reports.

use super::common::*;
use std::path::Path;

const HEADER: &str = "trial,exploit_macro_steps,exploit_agent_steps,static_macro_steps,static_agent_steps,macroclassifiers,numerosity,hidden_neurons,connected_hidden_neurons,connectivity,mu,tau,psi,omega,mean_error,action_switches,covering_failures,empty_match_sets,elapsed_s";

fn same_results(dir: &Path, a: &str, b: &str, repeats: &[u64]) {
    for k in repeats {
        let ma = metrics_without_elapsed(&dir.join(format!("{a}/repeat-{k}/metrics.csv")));
        let mb = metrics_without_elapsed(&dir.join(format!("{b}/repeat-{k}/metrics.csv")));
        assert_eq!(ma, mb, "repeat {k} metrics differ");
        let pa = std::fs::read(dir.join(format!("{a}/repeat-{k}/population.json"))).unwrap();
        let pb = std::fs::read(dir.join(format!("{b}/repeat-{k}/population.json"))).unwrap();
        assert!(pa == pb, "repeat {k} populations differ");
    }
}

#[test]
fn smoke_end_to_end() {
    let t = tempfile::tempdir().unwrap();
    run(t.path(), "r", &[]);
    let r = t.path().join("r");
    assert!(r.join("config.toml").is_file());
    for k in 0..2 {
        let csv = std::fs::read_to_string(r.join(format!("repeat-{k}/metrics.csv"))).unwrap();
        assert_eq!(csv.lines().next().unwrap(), HEADER);
        assert_eq!(csv.lines().count(), 1 + 4, "{csv}");
        assert!(r.join(format!("repeat-{k}/checkpoint.json")).is_file());
        let pop: serde_json::Value = serde_json::from_slice(
            &std::fs::read(r.join(format!("repeat-{k}/population.json"))).unwrap(),
        )
        .unwrap();
        assert!(pop.is_object() || pop.is_array());
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(r.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["repeats_finished"], 2);
    assert!(summary["across_repeats"]["exploit_macro_steps"]["mean"].is_number());
    // The default run directory is runs/<preset>-<timestamp>.
    ok(t.path(), &["run", "smoke", "--quiet", "--trials", "4"]);
    let runs: Vec<_> = std::fs::read_dir(t.path().join("runs")).unwrap().collect();
    assert_eq!(runs.len(), 1);
    assert!(runs[0]
        .as_ref()
        .unwrap()
        .file_name()
        .to_string_lossy()
        .starts_with("smoke-"));
}

#[test]
fn same_seed_same_results_whatever_the_threads() {
    let t = tempfile::tempdir().unwrap();
    run(t.path(), "a", &["--threads", "1"]);
    run(t.path(), "b", &["--threads", "2"]);
    run(t.path(), "c", &["--threads", "2"]);
    same_results(t.path(), "a", "b", &[0, 1]);
    same_results(t.path(), "b", "c", &[0, 1]);
    run(t.path(), "d", &["--seed", "8"]);
    let a = metrics_without_elapsed(&t.path().join("a/repeat-0/metrics.csv"));
    let d = metrics_without_elapsed(&t.path().join("d/repeat-0/metrics.csv"));
    assert_ne!(a, d, "another seed gave the same run");
}

/// The hidden `--stop-after-trials N` flag stops every repeat after trial N
/// exactly as Ctrl-C does (checkpoint at the trial boundary, non-zero exit
/// with a resume hint); `resume` then finishes the run.
#[test]
fn stop_and_resume_is_bit_identical() {
    let t = tempfile::tempdir().unwrap();
    run(t.path(), "full", &[]);
    let line = fails(
        t.path(),
        &run_args("part", &["--stop-after-trials", "37"]),
        "stcs resume",
    );
    assert!(line.contains("part"), "{line}");
    assert!(!t.path().join("part/repeat-0/population.json").exists());
    // The checkpoint carries the phase times so far, and the resumed
    // result adds the second sitting's to them: no phase goes down.
    let json =
        |p: &str| -> serde_json::Value { serde_json::from_str(&read(&t.path().join(p))).unwrap() };
    let before = json("part/repeat-0/checkpoint.json")["phase_seconds"].clone();
    let phase = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
    assert!(phase(&before, "match_set") > 0.0, "{before}");
    ok(t.path(), &["resume", "part", "--quiet"]);
    same_results(t.path(), "full", "part", &[0, 1]);
    let after = json("part/repeat-0/result.json")["phase_seconds"].clone();
    for k in [
        "match_set",
        "action_set",
        "update",
        "ga",
        "deletion",
        "environment",
    ] {
        assert!(
            phase(&after, k) >= phase(&before, k),
            "{k}: {before} then {after}"
        );
    }
    // Resuming a finished run changes nothing.
    ok(t.path(), &["resume", "part", "--quiet"]);
    same_results(t.path(), "full", "part", &[0, 1]);
}

/// `resume --trials` extends a finished run; the result is the run that
/// was started with that many trials, config included.
#[test]
fn extending_a_finished_run_equals_a_longer_run() {
    let t = tempfile::tempdir().unwrap();
    run(t.path(), "full", &[]);
    run(t.path(), "short", &["--trials", "50"]);
    fails(
        t.path(),
        &["resume", "short", "--trials", "40"],
        "--trials 40 is out of range",
    );
    ok(t.path(), &["resume", "short", "--trials", "100", "--quiet"]);
    same_results(t.path(), "full", "short", &[0, 1]);
    let config = |d: &str| std::fs::read_to_string(t.path().join(d).join("config.toml")).unwrap();
    assert_eq!(config("full"), config("short"));
    for k in 0..2 {
        let snap = format!("short/repeat-{k}/snapshot-100.json");
        assert!(t.path().join(snap).is_file());
    }
    // A run whose last metrics window is partial cannot be extended exactly.
    run(t.path(), "odd", &["--trials", "30"]);
    fails(
        t.path(),
        &["resume", "odd", "--trials", "100"],
        "not a multiple of metrics_interval 25",
    );
    assert!(t.path().join("odd/repeat-0/result.json").is_file());
}

#[test]
fn repeat_index_runs_merge_in_report() {
    let t = tempfile::tempdir().unwrap();
    run(t.path(), "full", &[]);
    run(t.path(), "split", &["--repeat-index", "1"]);
    assert!(!t.path().join("split/repeat-0").exists());
    run(t.path(), "split", &["--repeat-index", "0"]);
    same_results(t.path(), "full", "split", &[0, 1]);
    fails(
        t.path(),
        &run_args("split", &["--repeat-index", "0", "--seed", "3"]),
        "different config",
    );
    fails(
        t.path(),
        &run_args("split", &["--repeat-index", "5"]),
        "repeat-index",
    );
    ok(t.path(), &["report", "split"]);
    let md = std::fs::read_to_string(t.path().join("split/report/summary.md")).unwrap();
    assert!(md.contains("2 of 2 repeats finished"), "{md}");
    assert!(
        md.contains("| Macroclassifiers |") && md.contains("| Stability (trial) |"),
        "{md}"
    );
}

#[test]
fn report_compares_two_runs() {
    let t = tempfile::tempdir().unwrap();
    run(t.path(), "a", &[]);
    run(t.path(), "b", &["--seed", "9"]);
    ok(t.path(), &["report", "a", "b"]);
    let rep = t.path().join("a/report");
    for f in [
        "macro-steps",
        "connected-hidden-neurons",
        "connectivity",
        "rates-1",
        "rates-2",
    ] {
        for ext in ["svg", "png"] {
            let p = rep.join(format!("{f}.{ext}"));
            assert!(
                std::fs::metadata(&p)
                    .map(|m| m.len() > 100)
                    .unwrap_or(false),
                "{} missing",
                p.display()
            );
        }
    }
    let md = std::fs::read_to_string(rep.join("summary.md")).unwrap();
    assert!(
        md.contains("| Metric | System | Average | SD | n | P-value |"),
        "{md}"
    );
    assert!(md.contains("Welch"), "{md}");
}
