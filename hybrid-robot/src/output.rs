//! Writing a run's files: `summary.json`, `trace.json`, `trace.csv` and the
//! three figures, as one all-or-nothing group.
//!
//! [`write_run`] first renders every file in memory (a serialisation or
//! drawing error touches nothing on disk), then writes each to a temporary
//! name in the output directory (`.NAME.tmp.PID.N`, flushed to disk), then
//! renames them into place one by one. An existing file of the same name is
//! first moved aside to a backup name and deleted only once every rename has
//! succeeded. If any step fails, everything this call did is undone: its
//! temporary files are removed, the files it had renamed into place are
//! removed and the backups are moved back, and the directories it created
//! are removed again, so the directory is left as it was before the call.
//! (A failure while undoing is reported with the error.)
//!
//! `trace.csv` has one row per [`PeriodRecord`](crate::controller::report::PeriodRecord) of the trace, with the
//! header [`CSV_HEADER`]: `period` and `jump` are the hybrid time `(t, j)`,
//! `mode` is `q1` ... `q6`, `target` the 1-based target being tracked (0
//! once the path is done), `theta1_rad` ... `theta4_rad` the joint values,
//! `x_mm, y_mm, z_mm` the end effector as the camera saw it, `target_*_mm`
//! the current target and `error_mm` the norm `|x_tar - x_cur|` (eq. 5).
//! Numbers are written in Rust's shortest round-trip form (`1.5`, `1e-7`,
//! `NaN`).

use crate::controller::KfMode;
use crate::controller::report::{BendRecord, RunReport, Summary, TraceRecord};
use crate::figures::{self, FigureError};
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use thiserror::Error;

/// File name of the summary.
pub const SUMMARY_JSON: &str = "summary.json";
/// File name of the hybrid execution.
pub const TRACE_JSON: &str = "trace.json";
/// File name of the per-period table.
pub const TRACE_CSV: &str = "trace.csv";

/// The header row of `trace.csv`.
pub const CSV_HEADER: &str = "period,jump,mode,target,theta1_rad,theta2_rad,theta3_rad,theta4_rad,\
x_mm,y_mm,z_mm,target_x_mm,target_y_mm,target_z_mm,error_mm";

/// Writing the files failed; nothing of this call is left on disk.
#[derive(Debug, Error)]
pub enum OutputError {
    /// A JSON document could not be produced.
    #[error("cannot serialise {what}: {source}")]
    Serialise {
        /// Which file.
        what: &'static str,
        /// What serde said.
        source: serde_json::Error,
    },
    /// A figure could not be drawn.
    #[error(transparent)]
    Figure(#[from] FigureError),
    /// A file or directory could not be written.
    #[error("cannot write {}: {source}{}", path.display(), undo_note(.undo))]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// What the system said.
        source: io::Error,
        /// What could not be undone, if anything.
        undo: Vec<String>,
    },
    /// The output path exists and is not a regular file.
    #[error("cannot write {}: it exists and is not a regular file", path.display())]
    NotAFile {
        /// The path.
        path: PathBuf,
    },
}

fn undo_note(undo: &[String]) -> String {
    if undo.is_empty() {
        String::new()
    } else {
        format!(" (and could not undo: {})", undo.join("; "))
    }
}

/// What [`write_run`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Written {
    /// The output directory.
    pub dir: PathBuf,
    /// Every file written, in order.
    pub files: Vec<PathBuf>,
}

/// `trace.csv`: the header and one row per step of `trace`.
pub fn trace_csv(trace: &TraceRecord) -> String {
    let mut out = String::with_capacity(64 + trace.steps.len() * 160);
    out.push_str(CSV_HEADER);
    out.push('\n');
    for s in &trace.steps {
        let mut cells: Vec<String> = vec![
            s.period.to_string(),
            s.jump.to_string(),
            s.mode.id().to_string(),
            s.target.to_string(),
        ];
        cells.extend(s.joints.iter().map(|v| format!("{v:?}")));
        cells.extend(s.end_effector.iter().map(|v| format!("{v:?}")));
        cells.extend(s.target_position.iter().map(|v| format!("{v:?}")));
        cells.push(format!("{:?}", s.error_mm));
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

/// `summary.json` as written (pretty JSON and a final newline); `run --json`
/// prints exactly these bytes.
pub fn summary_json(summary: &Summary) -> Result<Vec<u8>, OutputError> {
    use erased::Json;
    summary.pretty().map_err(|source| OutputError::Serialise {
        what: SUMMARY_JSON,
        source,
    })
}

/// Every file of a run, rendered in memory: `(file name, contents)`.
pub fn render_run(report: &RunReport) -> Result<Vec<(&'static str, Vec<u8>)>, OutputError> {
    let json = |what: &'static str, v: &dyn erased::Json| {
        v.pretty()
            .map_err(|source| OutputError::Serialise { what, source })
    };
    let mut files = vec![
        (SUMMARY_JSON, summary_json(&report.summary)?),
        (TRACE_JSON, json(TRACE_JSON, &report.trace)?),
        (TRACE_CSV, trace_csv(&report.trace).into_bytes()),
    ];
    let figs = figures::render(report)?;
    for (name, svg) in figs.files() {
        files.push((name, svg.as_bytes().to_vec()));
    }
    Ok(files)
}

mod erased {
    /// Object-safe pretty JSON.
    pub trait Json {
        fn pretty(&self) -> Result<Vec<u8>, serde_json::Error>;
    }
    impl<T: serde::Serialize> Json for T {
        fn pretty(&self) -> Result<Vec<u8>, serde_json::Error> {
            let mut v = serde_json::to_vec_pretty(self)?;
            v.push(b'\n');
            Ok(v)
        }
    }
}

/// Writes every file of `report` into `dir` (created if needed), all or
/// nothing (see the module docs).
pub fn write_run(dir: &Path, report: &RunReport) -> Result<Written, OutputError> {
    let files = render_run(report)?;
    let borrowed: Vec<(&str, &[u8])> = files.iter().map(|(n, c)| (*n, c.as_slice())).collect();
    write_files(dir, &borrowed)
}

/// Writes `files` (`(name, contents)`) into `dir`, all or nothing (see the
/// module docs). Names must be plain file names.
pub fn write_files(dir: &Path, files: &[(&str, &[u8])]) -> Result<Written, OutputError> {
    write_files_with(dir, files, &|_| Ok(()))
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

fn side_name(dir: &Path, name: &str, kind: &str) -> PathBuf {
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    dir.join(format!(".{name}.{kind}.{}.{n}", std::process::id()))
}

/// The undo log of one call.
#[derive(Default)]
struct Undo {
    created_dirs: Vec<PathBuf>,
    temps: Vec<PathBuf>,
    placed: Vec<PathBuf>,
    backups: Vec<(PathBuf, PathBuf)>,
}

impl Undo {
    /// Undoes everything, newest first; returns what could not be undone.
    fn roll_back(self) -> Vec<String> {
        let mut failed = Vec::new();
        let mut note = |what: String, r: io::Result<()>| {
            if let Err(e) = r {
                failed.push(format!("{what}: {e}"));
            }
        };
        for t in &self.temps {
            note(format!("remove {}", t.display()), fs::remove_file(t));
        }
        for p in self.placed.iter().rev() {
            note(format!("remove {}", p.display()), fs::remove_file(p));
        }
        for (backup, original) in self.backups.iter().rev() {
            note(
                format!("restore {}", original.display()),
                fs::rename(backup, original),
            );
        }
        for d in self.created_dirs.iter().rev() {
            note(format!("remove {}", d.display()), fs::remove_dir(d));
        }
        failed
    }
}

/// [`write_files`] with a hook called before each rename (index of the
/// file), so tests can make the commit fail part-way.
fn write_files_with(
    dir: &Path,
    files: &[(&str, &[u8])],
    before_rename: &dyn Fn(usize) -> io::Result<()>,
) -> Result<Written, OutputError> {
    let mut undo = Undo::default();
    let fail = |undo: Undo, path: &Path, source: io::Error| OutputError::Io {
        path: path.to_path_buf(),
        source,
        undo: undo.roll_back(),
    };
    for (name, _) in files {
        if name.is_empty() || name.contains(['/', '\\']) || *name == "." || *name == ".." {
            return Err(OutputError::NotAFile {
                path: dir.join(name),
            });
        }
        let target = dir.join(name);
        if let Ok(meta) = fs::symlink_metadata(&target)
            && !meta.is_file()
        {
            return Err(OutputError::NotAFile { path: target });
        }
    }
    // create the directory and its missing ancestors, remembering each
    let mut missing = Vec::new();
    let mut cursor = Some(dir);
    while let Some(d) = cursor {
        if d.as_os_str().is_empty() || d.exists() {
            break;
        }
        missing.push(d.to_path_buf());
        cursor = d.parent();
    }
    for d in missing.into_iter().rev() {
        if let Err(e) = fs::create_dir(&d) {
            return Err(fail(undo, &d, e));
        }
        undo.created_dirs.push(d);
    }
    // write every temporary file
    for (name, contents) in files {
        let temp = side_name(dir, name, "tmp");
        let written = fs::File::create_new(&temp).and_then(|mut f| {
            undo.temps.push(temp.clone());
            f.write_all(contents)?;
            f.sync_all()
        });
        if let Err(e) = written {
            return Err(fail(undo, &temp, e));
        }
    }
    // move them into place, old files aside
    let temps = std::mem::take(&mut undo.temps);
    let mut out = Vec::with_capacity(files.len());
    for (i, ((name, _), temp)) in files.iter().zip(temps.iter()).enumerate() {
        let target = dir.join(name);
        let mut step = || -> io::Result<()> {
            before_rename(i)?;
            if target.exists() {
                let backup = side_name(dir, name, "old");
                fs::rename(&target, &backup)?;
                undo.backups.push((backup, target.clone()));
            }
            fs::rename(temp, &target)
        };
        if let Err(e) = step() {
            undo.temps = temps[i..].to_vec();
            return Err(fail(undo, &target, e));
        }
        undo.placed.push(target.clone());
        out.push(target);
    }
    for (backup, _) in &undo.backups {
        // the new files are in place; an old copy that cannot be removed is
        // only clutter, not a failure of the write
        let _ = fs::remove_file(backup);
    }
    Ok(Written {
        dir: dir.to_path_buf(),
        files: out,
    })
}

/// Each bend as `target 1 (Q2, L1 500.0 -> 354.5 mm)`, comma-separated, a
/// run of alike bends once with its count.
pub fn bends_text<'a>(bends: impl IntoIterator<Item = &'a BendRecord>) -> String {
    counted_runs(bends.into_iter().map(|b| {
        format!(
            "target {} ({:?}, L1 {:.1} -> {:.1} mm)",
            b.target, b.cause, b.l1_before_mm, b.l1_after_mm
        )
    }))
}

/// `texts` comma-separated, each run of equal consecutive texts written once
/// with its count (`1 Q1 x3`): a run of the paper as printed may bend
/// thousands of times alike. Empty for no text.
pub fn counted_runs(texts: impl IntoIterator<Item = String>) -> String {
    let mut groups: Vec<(String, usize)> = Vec::new();
    for text in texts {
        match groups.last_mut() {
            Some((t, n)) if *t == text => *n += 1,
            _ => groups.push((text, 1)),
        }
    }
    groups
        .into_iter()
        .map(|(t, n)| if n > 1 { format!("{t} x{n}") } else { t })
        .collect::<Vec<_>>()
        .join(", ")
}

/// A short human summary of a run (what `run` prints without `--json`).
pub fn human_summary(summary: &Summary, written: Option<&Written>) -> String {
    let mut s = String::new();
    let mode_words = match summary.final_mode {
        KfMode::Q5 => "task accomplished",
        KfMode::Q6 => "path infeasible",
        _ => "stopped before a terminal mode",
    };
    s.push_str(&format!("scenario    {}\n", summary.scenario));
    s.push_str(&format!("controller  {}\n", summary.controller_mode));
    s.push_str(&format!(
        "final mode  {} ({mode_words}): {}\n",
        summary.final_mode, summary.termination
    ));
    if let Some(t) = summary.infeasible_target {
        let reason = summary
            .infeasible_reason
            .as_deref()
            .unwrap_or("no reason given");
        s.push_str(&format!("infeasible  target {t}: {reason}\n"));
    }
    s.push_str(&format!(
        "targets     {} of {} reached (largest error at reach {:.3} mm)\n",
        summary.targets_reached, summary.targets_total, summary.max_error_at_reach_mm
    ));
    s.push_str(&format!(
        "effort      {} control periods, {} probe moves, {} Jacobian estimations\n",
        summary.control_periods, summary.probe_moves, summary.jacobian_estimations
    ));
    s.push_str(&format!(
        "booked      at least {} control periods and {} probe moves from the run's own motion (a bookkeeping check)\n",
        summary.lower_bound_control_periods, summary.lower_bound_probe_moves
    ));
    let made = BendRecord::made(&summary.bends).count();
    if made == 0 {
        s.push_str("bends       none\n");
    } else {
        s.push_str(&format!(
            "bends       {made}: {}\n",
            bends_text(BendRecord::made(&summary.bends))
        ));
    }
    let not_made: Vec<String> = summary
        .bends
        .iter()
        .filter(|b| !b.made)
        .map(|b| {
            format!(
                "target {} ({:?}, L1 {:.1} mm)",
                b.target, b.cause, b.l1_before_mm
            )
        })
        .collect();
    if !not_made.is_empty() {
        s.push_str(&format!(
            "not bent    {}: {} (eq. 23 gives the current L1)\n",
            not_made.len(),
            counted_runs(not_made)
        ));
    }
    s.push_str(&format!("wall time   {:.1} ms\n", summary.wall_time_ms));
    if let Some(w) = written {
        let names: Vec<String> = w
            .files
            .iter()
            .filter_map(|f| f.file_name().map(|n| n.to_string_lossy().into_owned()))
            .collect();
        s.push_str(&format!(
            "output      {} ({})\n",
            w.dir.display(),
            names.join(", ")
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn listing(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .map(|r| {
                r.filter_map(|e| e.ok())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        v.sort();
        v
    }

    #[test]
    fn a_failure_part_way_restores_the_directory_as_it_was() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("run");
        fs::create_dir(&dir).unwrap();
        fs::write(dir.join("a.txt"), b"old a").unwrap();
        fs::write(dir.join("keep.txt"), b"unrelated").unwrap();
        let files: [(&str, &[u8]); 3] = [
            ("a.txt", b"new a"),
            ("b.txt", b"new b"),
            ("c.txt", b"new c"),
        ];
        let err = write_files_with(&dir, &files, &|i| {
            if i == 2 {
                Err(io::Error::other("injected"))
            } else {
                Ok(())
            }
        })
        .unwrap_err();
        assert!(err.to_string().contains("injected"), "{err}");
        assert_eq!(listing(&dir), vec!["a.txt", "keep.txt"]);
        assert_eq!(fs::read(dir.join("a.txt")).unwrap(), b"old a");
    }

    #[test]
    fn a_failure_removes_the_directories_it_created() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("out").join("deep");
        let files: [(&str, &[u8]); 2] = [("a.txt", b"a"), ("b.txt", b"b")];
        let err = write_files_with(&dir, &files, &|i| {
            if i == 1 {
                Err(io::Error::other("injected"))
            } else {
                Ok(())
            }
        });
        assert!(err.is_err());
        assert!(!tmp.path().join("out").exists());
    }

    #[test]
    fn success_replaces_old_files_and_leaves_no_side_files() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("run");
        fs::create_dir(&dir).unwrap();
        fs::write(dir.join("a.txt"), b"old").unwrap();
        let files: [(&str, &[u8]); 2] = [("a.txt", b"new a"), ("b.txt", b"new b")];
        let w = write_files(&dir, &files).unwrap();
        assert_eq!(w.files, vec![dir.join("a.txt"), dir.join("b.txt")]);
        assert_eq!(listing(&dir), vec!["a.txt", "b.txt"]);
        assert_eq!(fs::read(dir.join("a.txt")).unwrap(), b"new a");
    }

    #[test]
    fn a_directory_in_the_way_is_refused_before_anything_is_written() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("run");
        fs::create_dir_all(dir.join("b.txt")).unwrap();
        let files: [(&str, &[u8]); 2] = [("a.txt", b"a"), ("b.txt", b"b")];
        let err = write_files(&dir, &files).unwrap_err();
        assert!(matches!(err, OutputError::NotAFile { .. }));
        assert_eq!(listing(&dir), vec!["b.txt"]);
    }
}
