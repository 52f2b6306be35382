//! `engine.net.action_bits`: runs with another number of action output
//! bits, and the runs it refuses.

use super::common::{fails, ok, read, run_args};

/// Three action bits on the grid world (four actions, decoded from
/// outputs 1 and 2; output 3 is ignored): the run, its population, its
/// picture and its replay work. One bit is too few for four actions.
#[test]
fn three_bits_run_and_one_bit_is_refused() {
    let t = tempfile::tempdir().unwrap();
    ok(
        t.path(),
        &run_args("three", &["--set", "engine.net.action_bits=3"]),
    );
    let pop = read(&t.path().join("three/repeat-0/population.json"));
    assert!(
        pop.contains("\"action_bits\": 3"),
        "no action_bits in the population"
    );
    assert!(read(&t.path().join("three/config.toml")).contains("action_bits = 3"));
    ok(t.path(), &["show-classifier", "three"]);
    assert!(t
        .path()
        .join("three/classifier/repeat-0-rank-1.png")
        .is_file());
    ok(t.path(), &["replay", "three"]);
    fails(
        t.path(),
        &run_args("one", &["--set", "engine.net.action_bits=1"]),
        "engine.net.action_bits = 1 names at most 2 actions, but the environment has 4: set \
         engine.net.action_bits to at least 2",
    );
    fails(
        t.path(),
        &run_args("nine", &["--set", "engine.net.action_bits=9"]),
        "engine.net.action_bits",
    );
}

/// A checkpoint whose networks have three action bits does not resume
/// under a config edited to two: the error names the key.
#[test]
fn a_population_of_another_bit_count_is_refused() {
    let t = tempfile::tempdir().unwrap();
    fails(
        t.path(),
        &run_args(
            "part",
            &[
                "--set",
                "engine.net.action_bits=3",
                "--stop-after-trials",
                "37",
            ],
        ),
        "stcs resume",
    );
    let config = t.path().join("part/config.toml");
    let text = read(&config).replace("action_bits = 3", "action_bits = 2");
    std::fs::write(&config, text).unwrap();
    fails(
        t.path(),
        &["resume", "part", "--quiet", "--accept-config-change"],
        "classifier 0 has a network with 3 action output bits, but engine.net.action_bits = 2",
    );
    fails(
        t.path(),
        &["show-classifier", "part"],
        "has a network with 3 action output bits, but the run's engine.net.action_bits = 2",
    );
}
