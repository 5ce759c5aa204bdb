//! Files every layer writes or reads back: atomic writes (a temporary sibling renamed into
//! place, so a failed write never leaves a partial or clobbered file) and the labelled CSV
//! tables of the training cache (label cells, a sample index, a time, then the values; Rust's
//! shortest round-trip floats, so the bytes are deterministic).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::{DMatrix, UnitQuaternion};

use crate::pose::{Pose, quaternion_from_xyzw, quaternion_to_xyzw};

/// A file that could not be written; nothing was left at its path.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct WriteError {
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

/// Writes `contents` to `path` through a temporary sibling and a rename.
pub fn write_atomically(path: &Path, contents: &[u8]) -> Result<(), WriteError> {
    write_all_atomically(&[(path, contents)])
}

/// Writes every file of `files` (path, contents) as one result: all the temporary siblings
/// first, then the renames, so a write that fails (a full disk) leaves every path as it was —
/// never some files of the new result beside others of an old one.
pub fn write_all_atomically(files: &[(&Path, &[u8])]) -> Result<(), WriteError> {
    let mut written: Vec<(PathBuf, &Path)> = Vec::with_capacity(files.len());
    let remove_all = |written: &[(PathBuf, &Path)]| {
        for (temporary, _) in written {
            let _ = std::fs::remove_file(temporary);
        }
    };
    for &(path, contents) in files {
        let io_error = |source| WriteError {
            path: path.to_owned(),
            source,
        };
        let Some(file_name) = path.file_name() else {
            remove_all(&written);
            return Err(io_error(std::io::Error::other("not a file path")));
        };
        let mut temporary_name = std::ffi::OsString::from(".");
        temporary_name.push(file_name);
        temporary_name.push(format!(".tmp{}", std::process::id()));
        let temporary = path.with_file_name(temporary_name);
        if let Err(e) = std::fs::write(&temporary, contents) {
            let _ = std::fs::remove_file(&temporary);
            remove_all(&written);
            return Err(io_error(e));
        }
        written.push((temporary, path));
    }
    for (i, (temporary, path)) in written.iter().enumerate() {
        if let Err(source) = std::fs::rename(temporary, path) {
            remove_all(&written[i..]);
            return Err(WriteError {
                path: path.to_path_buf(),
                source,
            });
        }
    }
    Ok(())
}

/// Bytes an unprivileged process may still write on the file system that holds `dir`
/// (`statvfs`: available blocks times the fragment size); `None` on a platform without it.
pub fn available_bytes(dir: &Path) -> std::io::Result<Option<u64>> {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        let path = std::ffi::CString::new(dir.as_os_str().as_bytes())
            .map_err(|_| std::io::Error::other("a path with a NUL byte"))?;
        let mut stats = std::mem::MaybeUninit::<libc::statvfs>::uninit();
        // SAFETY: `path` is a NUL-terminated string and `stats` is a writable statvfs that the
        // call fills when it returns 0.
        let status = unsafe { libc::statvfs(path.as_ptr(), stats.as_mut_ptr()) };
        if status != 0 {
            return Err(std::io::Error::last_os_error());
        }
        // SAFETY: the call returned 0, so it initialized `stats`.
        let stats = unsafe { stats.assume_init() };
        #[allow(clippy::unnecessary_cast)] // the field types differ between platforms
        Ok(Some(
            (stats.f_bavail as u64).saturating_mul(stats.f_frsize as u64),
        ))
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        Ok(None)
    }
}

/// A labelled CSV that does not read back.
#[derive(Debug, thiserror::Error)]
pub enum LabelledCsvError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: line {line}: {reason}", path.display())]
    Line {
        path: PathBuf,
        line: usize,
        reason: String,
    },
}

/// One demonstration of a labelled CSV: its label cells and its `T × values` rows.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledRows {
    pub labels: Vec<String>,
    pub values: DMatrix<f64>,
}

/// Reads `path`: header `header` exactly, then rows of `labels` label cells, the sample index,
/// the time and `header.len() − labels − 2` numbers; the quaternions whose first column (within
/// the values) is in `quaternions` must be unit (`x, y, z, w`). Rows of one demonstration are
/// consecutive, their sample index counting from 0.
pub fn read_labelled_csv(
    path: &Path,
    header: &str,
    labels: usize,
    quaternions: &[usize],
) -> Result<Vec<LabelledRows>, LabelledCsvError> {
    let text = std::fs::read_to_string(path).map_err(|source| LabelledCsvError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_labelled_csv(&text, path, header, labels, quaternions)
}

/// [`read_labelled_csv`] on text; `path` only names the source in errors.
pub fn parse_labelled_csv(
    text: &str,
    path: &Path,
    header: &str,
    labels: usize,
    quaternions: &[usize],
) -> Result<Vec<LabelledRows>, LabelledCsvError> {
    let fail = |line: usize, reason: String| LabelledCsvError::Line {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, first)) if first.trim() == header => {}
        _ => return Err(fail(1, format!("expected the header `{header}`"))),
    }
    let columns = header.split(',').count();
    let width = columns - labels - 2;
    let mut out: Vec<(Vec<String>, Vec<f64>)> = Vec::new();
    for (index, raw) in lines {
        let line = index + 1;
        if raw.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = raw.split(',').map(str::trim).collect();
        if cells.len() != columns {
            return Err(fail(
                line,
                format!("{} columns, expected {columns}", cells.len()),
            ));
        }
        let sample: usize = cells[labels]
            .parse()
            .map_err(|_| fail(line, format!("sample {:?} is not an index", cells[labels])))?;
        let mut values = Vec::with_capacity(width);
        for (c, cell) in cells[labels + 2..].iter().enumerate() {
            match cell.parse::<f64>() {
                Ok(v) if v.is_finite() => values.push(v),
                _ => {
                    return Err(fail(
                        line,
                        format!("column {}: {cell:?} is not a finite number", labels + 3 + c),
                    ));
                }
            }
        }
        for &q in quaternions {
            quaternion_from_xyzw([values[q], values[q + 1], values[q + 2], values[q + 3]])
                .map_err(|e| fail(line, format!("column {}: {e}", labels + 3 + q)))?;
        }
        let row_labels: Vec<String> = cells[..labels].iter().map(|s| s.to_string()).collect();
        let same = out.last().is_some_and(|(l, _)| *l == row_labels);
        if sample == 0 && !same {
            out.push((row_labels, values));
        } else if same && out.last().is_some_and(|(_, v)| v.len() / width == sample) {
            if let Some((_, v)) = out.last_mut() {
                v.extend(values);
            }
        } else {
            return Err(fail(
                line,
                format!("sample {sample} out of order (each demonstration counts from 0)"),
            ));
        }
    }
    Ok(out
        .into_iter()
        .map(|(labels, v)| LabelledRows {
            labels,
            values: DMatrix::from_row_slice(v.len() / width, width, &v),
        })
        .collect())
}

/// Appends `,x,y,z,qx,qy,qz,qw` of `pose` to a labelled CSV row.
pub fn push_pose_cells(line: &mut String, pose: &Pose) {
    let t = pose.translation.vector;
    let _ = write!(line, ",{},{},{}", t.x, t.y, t.z);
    push_orientation_cells(line, &pose.rotation);
}

/// Appends `,qx,qy,qz,qw` of `q` to a labelled CSV row.
pub fn push_orientation_cells(line: &mut String, q: &UnitQuaternion<f64>) {
    let [x, y, z, w] = quaternion_to_xyzw(q);
    let _ = write!(line, ",{x},{y},{z},{w}");
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "task,demo,sample,time_s,a,qx,qy,qz,qw";

    /// A result whose third file cannot be written leaves the first two as they were (old
    /// bytes, no new file) and no temporary behind.
    #[test]
    fn a_result_is_written_whole_or_not_at_all() {
        let dir = tempfile::tempdir().expect("temporary directory");
        let (a, b) = (dir.path().join("a.md"), dir.path().join("b.csv"));
        std::fs::write(&a, "old").expect("write");
        let unwritable = dir.path().join("missing/c.json");
        let e =
            write_all_atomically(&[(&a, b"new"), (&b, b"new"), (&unwritable, b"new")]).unwrap_err();
        assert_eq!(e.path, unwritable);
        assert_eq!(std::fs::read_to_string(&a).expect("a"), "old");
        assert!(!b.exists());
        let left: Vec<_> = std::fs::read_dir(dir.path()).expect("dir").collect();
        assert_eq!(left.len(), 1, "{left:?}");
        write_all_atomically(&[(&a, b"new"), (&b, b"new")]).expect("written");
        assert_eq!(std::fs::read_to_string(&b).expect("b"), "new");
    }

    #[test]
    fn demonstrations_are_grouped_and_checked() {
        let text = format!("{HEADER}\nx,0,0,0,1,0,0,0,1\nx,0,1,0.1,2,0,0,0,1\nx,1,0,0,3,0,0,0,1\n");
        let rows = parse_labelled_csv(&text, Path::new("f.csv"), HEADER, 2, &[1]).expect("ok");
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].labels, ["x", "0"]);
        assert_eq!(rows[0].values.nrows(), 2);
        assert_eq!(rows[0].values[(1, 0)], 2.0);
        let skipped = format!("{HEADER}\nx,0,0,0,1,0,0,0,1\nx,0,2,0.1,2,0,0,0,1\n");
        let e = parse_labelled_csv(&skipped, Path::new("f.csv"), HEADER, 2, &[1]).unwrap_err();
        assert!(e.to_string().contains("f.csv: line 3"), "{e}");
        let bad_q = format!("{HEADER}\nx,0,0,0,1,0,0,0,0\n");
        let e = parse_labelled_csv(&bad_q, Path::new("f.csv"), HEADER, 2, &[1]).unwrap_err();
        assert!(e.to_string().contains("line 2: column 6"), "{e}");
    }

    #[test]
    fn a_failed_write_leaves_nothing() {
        let dir = std::env::temp_dir().join(format!("teleassist-files-{}", std::process::id()));
        let missing = dir.join("no-such-dir").join("out.txt");
        let e = write_atomically(&missing, b"x").unwrap_err();
        assert!(e.to_string().contains("out.txt"), "{e}");
        assert!(!missing.exists());
    }
}
