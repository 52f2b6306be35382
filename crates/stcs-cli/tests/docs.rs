//! The documentation against the code: every relative link in README.md and
//! docs/ resolves, docs/GUIDE.md lists every config key, subcommand and
//! metrics column the code has, and every command of README.md and
//! docs/GUIDE.md that finishes in seconds runs and succeeds.

use stcs_cli::config::{load, Overrides, Source, PRESETS};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// Every markdown file of README.md and docs/, recursively.
fn markdown_files() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p);
            }
        }
    }
    let mut out = vec![root().join("README.md")];
    walk(&root().join("docs"), &mut out);
    out
}

/// The targets of `[text](target)` and `![alt](target)` links, outside code.
fn link_targets(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_fence = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_fence = !in_fence;
            continue;
        }
        if in_fence {
            continue;
        }
        // Drop inline code spans, which may hold brackets.
        let plain: String = line
            .split('`')
            .enumerate()
            .filter(|(i, _)| i % 2 == 0)
            .map(|(_, s)| s)
            .collect::<Vec<_>>()
            .join(" ");
        let mut rest = plain.as_str();
        while let Some(i) = rest.find("](") {
            let after = &rest[i + 2..];
            let Some(end) = after.find(')') else { break };
            out.push(after[..end].trim().to_string());
            rest = &after[end..];
        }
    }
    out
}

#[test]
fn every_relative_link_resolves() {
    let mut checked = 0;
    let mut broken = Vec::new();
    for file in markdown_files() {
        let text = std::fs::read_to_string(&file).unwrap();
        for target in link_targets(&text) {
            if target.contains("://") || target.starts_with("mailto:") || target.starts_with('#') {
                continue;
            }
            let path = target.split('#').next().unwrap();
            let resolved = file.parent().unwrap().join(path);
            checked += 1;
            if !resolved.exists() {
                broken.push(format!("{}: {target}", file.display()));
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
    assert!(checked > 50, "only {checked} links found");
}

#[test]
fn no_doc_cites_a_file_outside_the_repository() {
    for file in markdown_files() {
        let text = std::fs::read_to_string(&file).unwrap();
        for needle in ["PAPER_GAPS", "research/", "DESIGN.md"] {
            assert!(
                !text.contains(needle),
                "{} cites `{needle}`",
                file.display()
            );
        }
    }
}

#[test]
fn every_metrics_header_in_the_docs_is_what_metrics_csv_writes() {
    let header = stcs_cli::output::metrics_csv(&[]);
    let header = header.lines().next().unwrap();
    let guide = read("docs/GUIDE.md");
    assert!(
        guide.lines().any(|l| l.trim() == header),
        "docs/GUIDE.md lacks the metrics header {header}"
    );
    for column in header.split(',') {
        assert!(
            guide.contains(&format!("| `{column}` |")),
            "docs/GUIDE.md does not describe the column `{column}`"
        );
    }
    for file in markdown_files() {
        for line in std::fs::read_to_string(&file).unwrap().lines() {
            let l = line.trim().trim_matches('`');
            if l.starts_with("trial,exploit_macro_steps") {
                assert_eq!(l, header, "{}", file.display());
            }
        }
    }
}

/// Dotted keys of a TOML table.
fn keys(t: &toml::Table, prefix: &str, out: &mut BTreeSet<String>) {
    for (k, v) in t {
        let key = format!("{prefix}{k}");
        match v {
            toml::Value::Table(inner) => keys(inner, &format!("{key}."), out),
            _ => {
                out.insert(key);
            }
        }
    }
}

#[test]
fn the_guide_lists_every_config_key_of_every_preset() {
    let guide = read("docs/GUIDE.md");
    let mut all = BTreeSet::new();
    for (name, _, _) in PRESETS {
        let c = load(&Source::resolve(name).unwrap(), &Overrides::default()).unwrap();
        let t: toml::Table = toml::from_str(&c.to_toml().unwrap()).unwrap();
        keys(&t, "", &mut all);
    }
    let missing: Vec<_> = all
        .iter()
        .filter(|k| !guide.contains(&format!("`{k}`")))
        .collect();
    assert!(missing.is_empty(), "not in docs/GUIDE.md: {missing:?}");
}

fn stcs(dir: &Path, args: &[String]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_stcs"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("cannot start the stcs binary")
}

#[test]
fn the_guide_has_a_section_per_subcommand() {
    let out = stcs(&root(), &["--help".into()]);
    let help = String::from_utf8(out.stdout).unwrap();
    let commands: Vec<&str> = help
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .collect();
    assert!(commands.len() >= 8, "{help}");
    let guide = read("docs/GUIDE.md");
    for c in commands {
        let heading = format!("### `stcs {c}`");
        assert!(
            guide.lines().any(|l| l.starts_with(&heading)),
            "docs/GUIDE.md has no `{heading}` section"
        );
    }
}

/// The `stcs` commands inside the fenced code blocks of a markdown text
/// (`cargo run --release -p stcs-cli --` and `target/release/stcs` count as
/// `stcs`), comments and
/// line continuations removed, split into words.
fn commands(text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut in_fence = false;
    let mut pending = String::new();
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_fence = !in_fence;
            continue;
        }
        if !in_fence {
            continue;
        }
        let code = line.split(" #").next().unwrap().trim();
        if let Some(head) = code.strip_suffix('\\') {
            pending.push_str(head);
            pending.push(' ');
            continue;
        }
        let full = std::mem::take(&mut pending) + code;
        let full = full.trim();
        let rest = full
            .strip_prefix("cargo run --release -p stcs-cli -- ")
            .or_else(|| full.strip_prefix("target/release/stcs "))
            .or_else(|| full.strip_prefix("stcs "));
        if let Some(rest) = rest {
            out.push(
                rest.split_whitespace()
                    .map(|w| w.trim_matches(|c| c == '"' || c == '\'').to_string())
                    .collect(),
            );
        }
    }
    out
}

/// Whether a documented command finishes in seconds: listing and printing
/// configs, optima and traces, the smoke run, sweep and Slurm scripts, and
/// reports, replays, sweep reports and classifier pictures of a run an
/// earlier command in the same page made.
fn is_quick(words: &[String], dir: &Path) -> bool {
    match words.first().map(String::as_str) {
        Some("presets" | "show-config" | "optimal" | "trace" | "--help") => true,
        Some("run" | "slurm") => words.get(1).is_some_and(|p| p == "smoke"),
        Some("sweep") => match words.get(1).map(String::as_str) {
            Some("smoke") => true,
            Some("report" | "resume") => words.get(2).is_some_and(|d| dir.join(d).is_dir()),
            _ => false,
        },
        Some("show-classifier") => words.get(1).is_some_and(|d| dir.join(d).is_dir()),
        Some("report" | "replay" | "resume") => words.get(1).is_some_and(|d| dir.join(d).is_dir()),
        _ => false,
    }
}

/// Copy the files of `from` into `to`, subdirectories (`literal/`) too.
fn copy_configs(from: &Path, to: &Path) {
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let dest = to.join(p.file_name().unwrap());
        if p.is_dir() {
            std::fs::create_dir(&dest).unwrap();
            copy_configs(&p, &dest);
        } else {
            std::fs::copy(&p, dest).unwrap();
        }
    }
}

/// Run a page's quick commands in order in one fresh directory (holding a
/// copy of `configs/`); `> FILE` writes stdout to FILE. Returns the
/// subcommands run.
fn run_page(rel: &str) -> Vec<String> {
    let tmp = tempfile::tempdir().unwrap();
    let configs = tmp.path().join("configs");
    std::fs::create_dir(&configs).unwrap();
    copy_configs(&root().join("configs"), &configs);
    let mut ran = Vec::new();
    for mut words in commands(&read(rel)) {
        if !is_quick(&words, tmp.path()) {
            continue;
        }
        let redirect = words.iter().position(|w| w == ">").map(|i| {
            let file = words.get(i + 1).cloned().expect("a file after >");
            words.truncate(i);
            file
        });
        let out = stcs(tmp.path(), &words);
        assert!(
            out.status.success(),
            "{rel}: `stcs {}` failed: {}",
            words.join(" "),
            String::from_utf8_lossy(&out.stderr)
        );
        if let Some(file) = redirect {
            std::fs::write(tmp.path().join(file), &out.stdout).unwrap();
        }
        ran.push(words[0].clone());
    }
    ran
}

#[test]
fn the_readme_quickstart_runs() {
    let ran = run_page("README.md");
    for c in ["run", "report", "replay"] {
        assert!(
            ran.iter().any(|r| r == c),
            "README.md ran no `{c}`: {ran:?}"
        );
    }
}

#[test]
fn the_guides_quick_commands_run() {
    let ran = run_page("docs/GUIDE.md");
    for c in [
        "presets",
        "show-config",
        "optimal",
        "trace",
        "run",
        "report",
        "replay",
        "resume",
    ] {
        assert!(ran.iter().any(|r| r == c), "GUIDE.md ran no `{c}`: {ran:?}");
    }
}

/// Every `mean ± sd` of the README's summary table is in the claim table of
/// docs/RESULTS.md, so the two stay in step.
#[test]
fn the_readme_summary_quotes_the_claim_table() {
    let readme = read("README.md");
    let results = read("docs/RESULTS.md");
    let table: Vec<&str> = readme
        .lines()
        .skip_while(|l| !l.starts_with("## Does it reproduce"))
        .skip(1)
        .take_while(|l| !l.starts_with("## "))
        .filter(|l| l.starts_with('|'))
        .collect();
    assert!(table.len() >= 6, "no summary table in README.md");
    let mut quoted = 0;
    for line in table {
        let words: Vec<&str> = line.split_whitespace().collect();
        for (i, w) in words.iter().enumerate() {
            if *w == "±" && i > 0 && i + 1 < words.len() {
                let pair = format!(
                    "{} ± {}",
                    words[i - 1],
                    words[i + 1].trim_end_matches([',', ';', ')'])
                );
                assert!(
                    results.contains(&pair),
                    "README.md quotes `{pair}`, which docs/RESULTS.md does not have"
                );
                quoted += 1;
            }
        }
    }
    assert!(quoted >= 4, "only {quoted} values in the README's table");
}
