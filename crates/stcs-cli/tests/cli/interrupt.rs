//! Interruption and integrity of a run directory: SIGTERM and SIGINT
//! checkpoint and exit 143 and 130; SIGKILL at pseudo-random moments and
//! resuming ends bit-identical to an uninterrupted run; edits of
//! config.toml after a checkpoint are refused; concurrent `--repeat-index`
//! processes share one run directory safely.

use super::common::*;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn spawn(dir: &Path, args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_stcs"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cannot start the stcs binary")
}

fn signal(child: &Child, sig: &str) {
    let st = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success(), "kill {sig} failed");
}

/// result.json without its timing (`final_row.elapsed_s` and
/// `phase_seconds`).
fn result_without_elapsed(path: &Path) -> String {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("phase_seconds");
    if let Some(row) = o.get_mut("final_row").and_then(|r| r.as_object_mut()) {
        row.remove("elapsed_s");
    }
    v.to_string()
}

/// metrics.csv, population.json and result.json of each repeat agree
/// outside their timing.
fn same_outputs(a: &Path, b: &Path, repeats: &[u64]) {
    for k in repeats {
        let (ra, rb) = (a.join(format!("repeat-{k}")), b.join(format!("repeat-{k}")));
        assert_eq!(
            metrics_without_elapsed(&ra.join("metrics.csv")),
            metrics_without_elapsed(&rb.join("metrics.csv")),
            "repeat {k}: metrics differ"
        );
        let pa = std::fs::read(ra.join("population.json")).unwrap();
        let pb = std::fs::read(rb.join("population.json")).unwrap();
        assert!(pa == pb, "repeat {k}: populations differ");
        assert_eq!(
            result_without_elapsed(&ra.join("result.json")),
            result_without_elapsed(&rb.join("result.json")),
            "repeat {k}: results differ"
        );
    }
}

/// SIGTERM and then SIGINT each stop a `--repeat-index` run at a trial
/// boundary with its checkpoint written and exit codes 143 and 130; the
/// same command resumes it, and the result equals an uninterrupted run.
#[test]
fn sigterm_and_sigint_checkpoint_and_the_same_command_resumes() {
    let t = tempfile::tempdir().unwrap();
    let args = |out: &'static str| {
        vec![
            "run",
            "smoke",
            "--quiet",
            "--trials",
            "3000",
            "--repeat-index",
            "1",
            "--out",
            out,
        ]
    };
    ok(t.path(), &args("full"));
    let metrics = t.path().join("part/repeat-1/metrics.csv");
    for (sig, code, name) in [("-TERM", 143, "SIGTERM"), ("-INT", 130, "SIGINT")] {
        let mut child = spawn(t.path(), &args("part"));
        let before = std::fs::read_to_string(&metrics).unwrap_or_default();
        // Wait for a new metrics row: the trial loop runs.
        loop {
            let now = std::fs::read_to_string(&metrics).unwrap_or_default();
            if now != before || child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before the signal: make it longer"
        );
        signal(&child, sig);
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{name}: {stderr}");
        let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error")).collect();
        assert_eq!(errors.len(), 1, "{stderr}");
        assert!(
            errors[0].contains(&format!("stopped by {name}"))
                && errors[0].contains("--repeat-index 1"),
            "{stderr}"
        );
        assert!(t.path().join("part/repeat-1/checkpoint.json").is_file());
        assert!(!t.path().join("part/repeat-1/result.json").exists());
    }
    let out = stcs(t.path(), &args("part"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("repeat 1: resuming from the checkpoint at trial"),
        "{stderr}"
    );
    same_outputs(&t.path().join("full"), &t.path().join("part"), &[1]);
}

/// A tiny seeded generator for the kill points (xorshift64*).
struct Points(u64);

impl Points {
    fn next_unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// SIGKILL at seeded pseudo-random moments (before, during and after the
/// trial loop, so during checkpoint, metrics, snapshot, population, result
/// and summary writes too), resuming after each: the run ends identical
/// to an uninterrupted one outside `elapsed_s`.
#[test]
fn sigkill_at_random_moments_then_resume_is_bit_identical() {
    let t = tempfile::tempdir().unwrap();
    let args = ["run", "smoke", "--quiet", "--trials", "400"];
    let started = Instant::now();
    ok(t.path(), &[&args[..], &["--out", "full"]].concat());
    let span = started.elapsed().as_secs_f64();
    let dir = t.path().join("part");
    let mut points = Points(0x5eed_1234_abcd_0001);
    let mut kills = 0;
    for _ in 0..8 {
        let resumable = dir.join("config.toml").is_file();
        if !resumable {
            // Killed before config.toml was in place: start again.
            let _ = std::fs::remove_dir_all(&dir);
        }
        let mut child = if resumable {
            spawn(t.path(), &["resume", "part", "--quiet"])
        } else {
            spawn(t.path(), &[&args[..], &["--out", "part"]].concat())
        };
        std::thread::sleep(Duration::from_secs_f64(points.next_unit() * span));
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap();
            kills += 1;
        }
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    assert!(kills > 0, "no run was killed");
    if !dir.join("config.toml").is_file() {
        let _ = std::fs::remove_dir_all(&dir);
        ok(t.path(), &[&args[..], &["--out", "part"]].concat());
    } else {
        ok(t.path(), &["resume", "part", "--quiet"]);
    }
    same_outputs(&t.path().join("full"), &dir, &[0, 1]);
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["repeats_finished"], 2);
}

/// A kill after the last checkpoint but before the files that follow it
/// (metrics.csv's last row, population.json, result.json): resuming writes
/// them all, equal to an uninterrupted run.
#[test]
fn a_kill_after_the_last_checkpoint_resumes_to_every_file() {
    let t = tempfile::tempdir().unwrap();
    run(t.path(), "full", &[]);
    run(t.path(), "part", &[]);
    for k in 0..2 {
        let r = t.path().join(format!("part/repeat-{k}"));
        std::fs::remove_file(r.join("result.json")).unwrap();
        std::fs::remove_file(r.join("population.json")).unwrap();
        let csv = read(&r.join("metrics.csv"));
        let mut lines: Vec<&str> = csv.lines().collect();
        lines.pop();
        std::fs::write(r.join("metrics.csv"), lines.join("\n") + "\n").unwrap();
    }
    ok(t.path(), &["resume", "part", "--quiet"]);
    same_outputs(&t.path().join("full"), &t.path().join("part"), &[0, 1]);
}

/// An edit of config.toml after the checkpoints were written is refused
/// with one line naming the changed keys; `--accept-config-change`
/// continues; a reformatted but equal config.toml is no edit; a checkpoint
/// without a config record (an older stcs) resumes with a warning.
#[test]
fn resuming_after_a_config_edit_is_refused_unless_accepted() {
    let t = tempfile::tempdir().unwrap();
    run(t.path(), "full", &[]);
    let stop = ["run", "smoke", "--quiet", "--stop-after-trials", "37"];
    let out = stcs(t.path(), &[&stop[..], &["--out", "part"]].concat());
    assert_eq!(
        out.status.code(),
        Some(130),
        "a stop without a signal exits 130"
    );
    let config = t.path().join("part/config.toml");
    let text = std::fs::read_to_string(&config).unwrap();
    // Comments and reordering are no edit.
    std::fs::write(&config, format!("# a note\n{text}")).unwrap();
    let edited = text
        .replace("population = 100", "population = 150")
        .replace("seed = 7", "seed = 8");
    assert_ne!(edited, text);
    std::fs::write(&config, &edited).unwrap();
    let line = fails(
        t.path(),
        &["resume", "part", "--quiet"],
        "changed: engine.population, seed",
    );
    assert!(line.contains("--accept-config-change"), "{line}");
    fails(
        t.path(),
        &run_args("part", &["--repeat-index", "0"]),
        "different config (changed: engine.population, seed)",
    );
    std::fs::write(&config, format!("# a note\n{text}")).unwrap();
    // The record is the whole resolved config; drop it from repeat 0's
    // checkpoint as an older stcs would have written it.
    let ckpt = t.path().join("part/repeat-0/checkpoint.json");
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(&ckpt).unwrap()).unwrap();
    assert!(v["config"].as_str().unwrap().contains("population = 100"));
    v.as_object_mut().unwrap().remove("config");
    std::fs::write(&ckpt, serde_json::to_vec(&v).unwrap()).unwrap();
    let out = stcs(t.path(), &["resume", "part", "--quiet"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("warning:") && stderr.contains("has no record of its config"),
        "{stderr}"
    );
    same_outputs(&t.path().join("full"), &t.path().join("part"), &[0, 1]);

    // An accepted edit continues under the edited config.
    let out = stcs(t.path(), &[&stop[..], &["--out", "acc"]].concat());
    assert_eq!(out.status.code(), Some(130));
    let config = t.path().join("acc/config.toml");
    let text = std::fs::read_to_string(&config).unwrap();
    std::fs::write(
        &config,
        text.replace("population = 100", "population = 150"),
    )
    .unwrap();
    let out = stcs(
        t.path(),
        &["resume", "acc", "--quiet", "--accept-config-change"],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("changed: engine.population"), "{stderr}");
    assert!(t.path().join("acc/repeat-1/result.json").is_file());
}

/// Four `--repeat-index` processes started at once into one new directory:
/// config.toml is created once, nothing races, summary.json holds all four
/// repeats, and the results are those of one `stcs run`.
#[test]
fn concurrent_repeat_index_processes_share_a_run_directory() {
    let t = tempfile::tempdir().unwrap();
    ok(
        t.path(),
        &["run", "smoke", "--quiet", "--repeats", "4", "--out", "full"],
    );
    let children: Vec<Child> = (0..4)
        .map(|k| {
            let k = k.to_string();
            spawn(
                t.path(),
                &[
                    "run",
                    "smoke",
                    "--quiet",
                    "--repeats",
                    "4",
                    "--threads",
                    "1",
                    "--out",
                    "split",
                    "--repeat-index",
                    &k,
                ],
            )
        })
        .collect();
    for c in children {
        let out = c.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let split = t.path().join("split");
    same_outputs(&t.path().join("full"), &split, &[0, 1, 2, 3]);
    assert_eq!(
        std::fs::read(split.join("config.toml")).unwrap(),
        std::fs::read(t.path().join("full/config.toml")).unwrap()
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(split.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["repeats_finished"], 4);
    let stray: Vec<String> = std::fs::read_dir(&split)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(stray.is_empty(), "temporary files left: {stray:?}");
    // A repeat run alone leaves summary.json to the last finisher.
    ok(t.path(), &run_args("one", &["--repeat-index", "0"]));
    assert!(!t.path().join("one/summary.json").exists());
    ok(t.path(), &run_args("one", &["--repeat-index", "1"]));
    assert!(t.path().join("one/summary.json").is_file());
}
