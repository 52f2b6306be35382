//! Helpers shared by the test modules.

use std::path::Path;
use std::process::{Command, Output};

/// Run `stcs` with `args` in `dir`.
pub fn stcs(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stcs"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("cannot start the stcs binary")
}

/// Run and assert success; returns stdout.
pub fn ok(dir: &Path, args: &[&str]) -> String {
    let out = stcs(dir, args);
    assert!(
        out.status.success(),
        "stcs {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("stdout is UTF-8")
}

/// Run and assert a clean failure: non-zero exit, exactly one `error:` line
/// containing `needle`, no panic. Returns that line.
pub fn fails(dir: &Path, args: &[&str], needle: &str) -> String {
    let out = stcs(dir, args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "stcs {args:?} succeeded");
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error")).collect();
    assert_eq!(errors.len(), 1, "want one error line: {stderr}");
    assert!(errors[0].contains(needle), "`{needle}` not in: {stderr}");
    errors[0].to_string()
}

/// The metrics CSV without the `elapsed_s` column.
pub fn metrics_without_elapsed(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').map(|(a, _)| a).unwrap_or(l).to_string())
        .collect::<Vec<_>>()
        .join("\n")
}

/// The arguments of a quiet smoke run into `out`, then `extra`.
pub fn run_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["run", "smoke", "--quiet", "--out", out];
    args.extend_from_slice(extra);
    args
}

/// A quiet smoke run into `out`, then `extra`; asserts success.
pub fn run(dir: &Path, out: &str, extra: &[&str]) {
    ok(dir, &run_args(out, extra));
}

/// A file's text; panics naming the file.
pub fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The presets `stcs paper` runs.
pub use stcs_cli::paper::EXPERIMENTS as PAPER_PRESETS;
