//! The robot task through the CLI: config errors, trace, optimum, a tiny run.

use super::common::*;

/// A robot run small enough for debug builds: a few trials, a tiny population
/// and short trials.
pub const TINY_ROBOT: &[&str] = &[
    "--trials",
    "6",
    "--repeats",
    "2",
    "--set",
    "engine.population=40",
    "--set",
    "engine.max_macro_steps=4",
    "--set",
    "engine.t_drop=30",
    "--set",
    "metrics_interval=2",
    "--set",
    "snapshots=[1,4,6]",
];

#[test]
fn robot_config_errors_name_the_dotted_key() {
    let t = tempfile::tempdir().unwrap();
    let line = fails(
        t.path(),
        &["run", "robot", "--set", "environment.ir_noise=0.9"],
        "environment.ir_noise",
    );
    assert!(line.contains("[0, 0.5]"), "{line}");
    fails(
        t.path(),
        &["run", "robot", "--set", "environment.goal_min_sum=1.0"],
        "environment.box_half_size",
    );
    fails(
        t.path(),
        &["run", "robot", "--set", "environment.wheels=3"],
        "wheels",
    );
    fails(
        t.path(),
        &["run", "robot", "--set", "snapshots=[0, 5]"],
        "snapshots",
    );
    assert!(!t.path().join("runs").exists());
}

#[test]
fn robot_trace_prints_pose_csv() {
    let t = tempfile::tempdir().unwrap();
    let args = [
        "trace",
        "robot",
        "--set",
        "slip_noise=0",
        "--start",
        "-0.8,-0.8,0.785",
        "--actions",
        "0,0,1,2",
    ];
    let out = ok(t.path(), &args);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "step,action,x,y,heading,reward,done");
    assert_eq!(lines.len(), 6, "{out}");
    assert!(lines[1].starts_with("0,,-0.8,-0.8,0.785,0,false"), "{out}");
    let row: Vec<f64> = lines[2]
        .split(',')
        .skip(2)
        .take(3)
        .map(|v| v.parse().unwrap())
        .collect();
    // Forward at 10 rad/s for 64 ms moves 4.8 mm along the heading.
    let moved = (row[0] + 0.8).hypot(row[1] + 0.8);
    assert!((moved - 0.0048).abs() < 1e-4, "{out}");
    assert_eq!(ok(t.path(), &args), out, "traces are deterministic");
    fails(
        t.path(),
        &["trace", "robot", "--start", "0,0,0", "--actions", "0"],
        "overlaps the box",
    );
    fails(
        t.path(),
        &["trace", "robot", "--start", "-0.8,-0.8,0", "--actions", "3"],
        "action 3",
    );
}

#[test]
fn robot_optimum() {
    let t = tempfile::tempdir().unwrap();
    let out = ok(t.path(), &["optimal", "robot"]);
    assert!(out.contains("t_drop: 300"), "{out}");
    let agent: f64 = out
        .lines()
        .find_map(|l| l.strip_prefix("optimal agent steps: "))
        .unwrap()
        .parse()
        .unwrap();
    assert!((600.0..700.0).contains(&agent), "{out}");
    assert!(!out.contains("static start"), "{out}");
}

#[test]
fn tiny_robot_run_has_no_static_columns() {
    let t = tempfile::tempdir().unwrap();
    let mut args = vec!["run", "robot", "--quiet", "--out", "r"];
    args.extend_from_slice(TINY_ROBOT);
    ok(t.path(), &args);
    let r = t.path().join("r");
    for k in 0..2 {
        let csv = std::fs::read_to_string(r.join(format!("repeat-{k}/metrics.csv"))).unwrap();
        assert_eq!(csv.lines().count(), 1 + 3, "{csv}");
        for line in csv.lines().skip(1) {
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!((cells[3], cells[4]), ("", ""), "static columns: {line}");
        }
        for s in [1, 4, 6] {
            assert!(r.join(format!("repeat-{k}/snapshot-{s}.json")).is_file());
        }
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(r.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["repeats_finished"], 2);
    assert!(summary["repeats"][0]["stability_trial"].is_null());
    assert!(summary["optimum"]["macro_steps"].is_number());
    let mlp = ["run", "robot-mlp", "--quiet", "--out", "m"];
    let mut args = mlp.to_vec();
    args.extend_from_slice(TINY_ROBOT);
    ok(t.path(), &args);
    ok(t.path(), &["report", "r", "m"]);
    assert!(r.join("report/macro-steps.png").is_file());
}
