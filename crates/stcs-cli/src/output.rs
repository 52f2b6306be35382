//! Files: atomic writes, the metrics CSV, run-directory names.

use anyhow::{anyhow, bail, Context, Result};
use stcs::experiment::{MetricsRow, METRICS_COLUMNS};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Write `bytes` to `path` atomically: a temporary file with a unique
/// random name in the same directory, flushed, then renamed over `path`.
/// Concurrent writers (threads, processes, or array tasks on other nodes
/// sharing the directory) never share a temporary file; each rename is
/// atomic, so a reader sees a whole old or a whole new file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_beside(path).with_context(|| format!("cannot write {}", path.display()))?;
    (|| {
        let mut f = tmp.as_file();
        f.write_all(bytes)?;
        f.sync_all()?;
        tmp.persist(path).map_err(|e| e.error)?;
        Ok::<_, std::io::Error>(())
    })()
    .with_context(|| format!("cannot write {}", path.display()))
}

/// Create `path` with `bytes` if it does not exist, atomically and without
/// ever replacing it: of several concurrent writers exactly one creates the
/// file, whole. Returns `None` if this call created it, or the text found
/// at `path` if it already existed (the caller compares).
pub fn write_once(path: &Path, bytes: &[u8]) -> Result<Option<String>> {
    let existing = || {
        fs::read_to_string(path)
            .map(Some)
            .with_context(|| format!("cannot read {}", path.display()))
    };
    if path.exists() {
        return existing();
    }
    let tmp = temp_beside(path).with_context(|| format!("cannot write {}", path.display()))?;
    let written = (|| {
        let mut f = tmp.as_file();
        f.write_all(bytes)?;
        f.sync_all()
    })();
    written.with_context(|| format!("cannot write {}", path.display()))?;
    match tmp.persist_noclobber(path) {
        Ok(_) => Ok(None),
        Err(e) if e.error.kind() == std::io::ErrorKind::AlreadyExists => existing(),
        Err(e) => Err(e.error).with_context(|| format!("cannot write {}", path.display())),
    }
}

/// A new, uniquely named hidden temporary file in `path`'s directory
/// (`.<name>.<random>.tmp`; removed if dropped before it is persisted).
fn temp_beside(path: &Path) -> Result<tempfile::NamedTempFile> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .ok_or_else(|| anyhow!("{} is not a file path", path.display()))?;
    Ok(temp_file_in(
        dir,
        &format!(".{}.", name.to_string_lossy()),
        ".tmp",
    )?)
}

/// A new temporary file `<prefix><random><suffix>` in `dir`, created with
/// the permissions of an ordinary new file (0666 less the umask, not the
/// 0600 of a private temporary file), since it is renamed into place.
pub(crate) fn temp_file_in(
    dir: &Path,
    prefix: &str,
    suffix: &str,
) -> std::io::Result<tempfile::NamedTempFile> {
    let mut b = tempfile::Builder::new();
    b.prefix(prefix).suffix(suffix);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        b.permissions(fs::Permissions::from_mode(0o666));
    }
    b.tempfile_in(dir)
}

/// Create a directory (and parents), failing clearly if a file is in the way.
pub fn create_dir(dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        bail!(
            "output path {} exists and is not a directory",
            dir.display()
        );
    }
    fs::create_dir_all(dir).with_context(|| format!("cannot create directory {}", dir.display()))
}

fn opt(v: Option<f64>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

/// The metrics CSV text for `rows` (header first).
pub fn metrics_csv(rows: &[MetricsRow]) -> String {
    let mut s = METRICS_COLUMNS.join(",");
    s.push('\n');
    for r in rows {
        let fields = [
            r.trial.to_string(),
            r.exploit_macro_steps.to_string(),
            r.exploit_agent_steps.to_string(),
            opt(r.static_macro_steps),
            opt(r.static_agent_steps),
            r.macroclassifiers.to_string(),
            r.numerosity.to_string(),
            r.hidden_neurons.to_string(),
            r.connected_hidden_neurons.to_string(),
            r.connectivity.to_string(),
            r.mu.to_string(),
            r.tau.to_string(),
            r.psi.to_string(),
            r.omega.to_string(),
            r.mean_error.to_string(),
            r.action_switches.to_string(),
            r.covering_failures.to_string(),
            r.empty_match_sets.to_string(),
            format!("{:.3}", r.elapsed_s),
        ];
        s.push_str(&fields.join(","));
        s.push('\n');
    }
    s
}

/// Read a metrics CSV back: the rows, each cell at the index of its column
/// in [`METRICS_COLUMNS`] (`None` for an empty cell, and for a column the file
/// does not have: files written before a column was added still read).
pub fn read_metrics(path: &Path) -> Result<Vec<Vec<Option<f64>>>> {
    let text =
        fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("");
    // For each column of the file, its index in METRICS_COLUMNS.
    let slots: Vec<usize> = header
        .split(',')
        .map(|name| {
            METRICS_COLUMNS
                .iter()
                .position(|&c| c == name)
                .ok_or_else(|| {
                    anyhow!(
                        "{}: unknown column `{name}` in the header (known: {})",
                        path.display(),
                        METRICS_COLUMNS.join(",")
                    )
                })
        })
        .collect::<Result<_>>()?;
    if slots.first() != Some(&0) {
        bail!("{}: the header must start with `trial`", path.display());
    }
    lines
        .enumerate()
        .map(|(i, line)| {
            let mut row = vec![None; METRICS_COLUMNS.len()];
            for (&slot, cell) in slots.iter().zip(line.split(',')) {
                if !cell.is_empty() {
                    row[slot] = Some(cell.parse::<f64>().map_err(|_| {
                        anyhow!(
                            "{} line {}: `{cell}` is not a number",
                            path.display(),
                            i + 2
                        )
                    })?);
                }
            }
            Ok(row)
        })
        .collect()
}

/// `runs/<name>-<UTC timestamp>`.
pub fn default_run_dir(name: &str) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    PathBuf::from("runs").join(format!("{name}-{}", utc_timestamp(secs)))
}

/// `YYYYMMDDTHHMMSSZ` for seconds since the Unix epoch (civil-from-days,
/// proleptic Gregorian).
pub fn utc_timestamp(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}T{:02}{:02}{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Many threads writing one file: every read sees one whole version,
    /// and no temporary file is left behind.
    #[test]
    fn concurrent_atomic_writes_never_tear() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("summary.json");
        std::thread::scope(|s| {
            for t in 0..8u8 {
                let path = &path;
                s.spawn(move || {
                    for _ in 0..50 {
                        write_atomic(path, &vec![b'a' + t; 4096]).unwrap();
                        let got = fs::read(path).unwrap();
                        assert_eq!(got.len(), 4096);
                        assert!(got.iter().all(|&b| b == got[0]), "torn file");
                    }
                });
            }
        });
        let names: Vec<_> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("summary.json")]);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // The mode of an ordinary new file (under this umask).
            let plain = dir.path().join("plain");
            fs::write(&plain, b"x").unwrap();
            let mode = |p: &Path| fs::metadata(p).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode(&path), mode(&plain));
            fs::remove_file(&plain).unwrap();
        }
    }

    /// Of concurrent `write_once` calls exactly one creates the file; the
    /// others get its text back.
    #[test]
    fn write_once_creates_exactly_once() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("config.toml");
        let created: usize = std::thread::scope(|s| {
            let handles: Vec<_> = (0..8u8)
                .map(|t| {
                    let path = &path;
                    s.spawn(move || write_once(path, &[b'0' + t; 100]).unwrap())
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap())
                .filter(|r| r.is_none())
                .count()
        });
        assert_eq!(created, 1);
        let text = fs::read_to_string(&path).unwrap();
        assert_eq!(write_once(&path, b"other").unwrap(), Some(text));
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn timestamps() {
        assert_eq!(utc_timestamp(0), "19700101T000000Z");
        assert_eq!(utc_timestamp(951_782_400), "20000229T000000Z");
        assert_eq!(utc_timestamp(1_700_000_000), "20231114T221320Z");
    }

    /// A file from before the covering columns existed reads, with those
    /// cells empty; an unknown column is an error naming it.
    #[test]
    fn metrics_read_by_column_name() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("metrics.csv");
        let old = "trial,exploit_macro_steps,exploit_agent_steps,static_macro_steps,\
                   static_agent_steps,macroclassifiers,numerosity,hidden_neurons,\
                   connected_hidden_neurons,connectivity,mu,tau,psi,omega,mean_error,\
                   action_switches,elapsed_s\n50,12.5,300,,,10,20,1,1,0.5,0.1,0.1,0.1,0.1,3,4,1.25\n";
        fs::write(&path, old).unwrap();
        let rows = read_metrics(&path).unwrap();
        let col = |name| METRICS_COLUMNS.iter().position(|&c| c == name).unwrap();
        assert_eq!(rows[0][col("exploit_macro_steps")], Some(12.5));
        assert_eq!(rows[0][col("static_macro_steps")], None);
        assert_eq!(rows[0][col("covering_failures")], None);
        assert_eq!(rows[0][col("elapsed_s")], Some(1.25));
        fs::write(&path, "trial,exploit_macro_steps,bogus\n1,2,3\n").unwrap();
        let e = read_metrics(&path).unwrap_err().to_string();
        assert!(e.contains("unknown column `bogus`"), "{e}");
    }
}
