//! Reading back the demonstration CSVs that `train-tasks` caches ([`super::training`]):
//! `punch-demonstrations.csv` and `door-demonstrations.csv`, so the studies and figures use the
//! cached models with the demonstrations they were learned from instead of recording again.
//!
//! Both files have label columns, a sample index counting from 0 within each demonstration,
//! a time, then the values. Rows of one demonstration are consecutive.

use std::path::{Path, PathBuf};

use nalgebra::DMatrix;

use crate::pose::quaternion_from_xyzw;

/// A cached CSV that does not read back.
#[derive(Debug, thiserror::Error)]
pub enum CacheError {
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

/// One demonstration of a cached file: its label cells and its `T × values` rows.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledRows {
    pub labels: Vec<String>,
    pub values: DMatrix<f64>,
}

/// Reads `path`: header `header` exactly, then rows of `labels` label cells, the sample index,
/// the time and `header.len() − labels − 2` numbers; the quaternions whose first column (within
/// the values) is in `quaternions` must be unit (`x, y, z, w`).
pub fn read_labelled_csv(
    path: &Path,
    header: &str,
    labels: usize,
    quaternions: &[usize],
) -> Result<Vec<LabelledRows>, CacheError> {
    let text = std::fs::read_to_string(path).map_err(|source| CacheError::Io {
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
) -> Result<Vec<LabelledRows>, CacheError> {
    let fail = |line: usize, reason: String| CacheError::Line {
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

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "task,demo,sample,time_s,a,qx,qy,qz,qw";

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
}
