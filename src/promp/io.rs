//! Files: demonstration CSV (read), model JSON (save and load with validation), trajectory CSV
//! (write). Every error names the file and the line, column or field; files are written to a
//! temporary sibling and renamed, so a failed write never leaves a partial or clobbered file.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::basis::Basis;
use super::error::{DataError, PrompError};
use super::model::ProMP;
use super::pose::{BodyPartSet, PoseProMP, ValueLayout};
use crate::files::write_atomically;
use crate::pose::{quaternion_from_xyzw, quaternion_to_xyzw};

/// Column layout of a demonstration file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DemoLayout {
    /// Every column is one dimension.
    Plain,
    /// `x, y, z, qx, qy, qz, qw`.
    Pose,
    /// IHMC's 14 columns (`qx, qy, qz, qw, x, y, z` of the left hand, then of the right),
    /// taking the left hand.
    IhmcLeft,
    /// The same, taking the right hand.
    IhmcRight,
}

impl DemoLayout {
    /// Columns per row, if fixed by the layout.
    pub fn file_columns(&self) -> Option<usize> {
        match self {
            Self::Plain => None,
            Self::Pose => Some(7),
            Self::IhmcLeft | Self::IhmcRight => Some(14),
        }
    }

    /// The value layout of the samples read with this file layout (`plain_dims` columns for
    /// [`DemoLayout::Plain`]).
    pub fn value_layout(&self, plain_dims: usize) -> ValueLayout {
        match self {
            Self::Plain => ValueLayout::Plain { dims: plain_dims },
            _ => ValueLayout::Pose,
        }
    }

    /// For each value of the pose layout (`x, y, z, qx, qy, qz, qw`), its file column.
    fn pose_columns(&self) -> Option<[usize; 7]> {
        match self {
            Self::Plain => None,
            Self::Pose => Some([0, 1, 2, 3, 4, 5, 6]),
            Self::IhmcLeft => Some([4, 5, 6, 0, 1, 2, 3]),
            Self::IhmcRight => Some([11, 12, 13, 7, 8, 9, 10]),
        }
    }
}

impl FromStr for DemoLayout {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "plain" => Ok(Self::Plain),
            "pose" => Ok(Self::Pose),
            "ihmc-left" => Ok(Self::IhmcLeft),
            "ihmc-right" => Ok(Self::IhmcRight),
            _ => Err(format!(
                "unknown layout {s:?}; expected plain, pose, ihmc-left or ihmc-right"
            )),
        }
    }
}

impl fmt::Display for DemoLayout {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Plain => "plain",
            Self::Pose => "pose",
            Self::IhmcLeft => "ihmc-left",
            Self::IhmcRight => "ihmc-right",
        })
    }
}

/// One demonstration read from a file: `values` is `T × value_width` in the value layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    /// The file it was read from.
    pub path: PathBuf,
    /// `T × value_width` samples.
    pub values: DMatrix<f64>,
}

/// Reads one demonstration (at least 2 rows).
pub fn read_demonstration_csv(path: &Path, layout: DemoLayout) -> Result<DMatrix<f64>, DataError> {
    read_samples_csv(path, layout, 2)
}

/// Reads observations (at least 1 row) in a demonstration layout.
pub fn read_observations_csv(path: &Path, layout: DemoLayout) -> Result<DMatrix<f64>, DataError> {
    read_samples_csv(path, layout, 1)
}

fn read_samples_csv(
    path: &Path,
    layout: DemoLayout,
    min_rows: usize,
) -> Result<DMatrix<f64>, DataError> {
    let text = std::fs::read_to_string(path).map_err(|source| DataError::Io {
        path: path.to_owned(),
        source,
    })?;
    parse_samples_csv(&text, path, layout, min_rows)
}

/// Parses sample rows from CSV text; `path` only names the source in errors. At least
/// `min_rows` rows are required (2 for a demonstration, 1 for observations).
pub fn parse_samples_csv(
    text: &str,
    path: &Path,
    layout: DemoLayout,
    min_rows: usize,
) -> Result<DMatrix<f64>, DataError> {
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut expected = layout.file_columns();
    let mut first_content_line = true;
    for (index, raw) in text.lines().enumerate() {
        let line = index + 1;
        let trimmed = raw.trim();
        if trimmed.is_empty() {
            continue;
        }
        let cells: Vec<&str> = trimmed.split(',').map(str::trim).collect();
        // The first non-blank line is a header when none of its cells is a number.
        if first_content_line {
            first_content_line = false;
            if cells.iter().all(|c| c.parse::<f64>().is_err()) {
                if expected.is_none() {
                    expected = Some(cells.len());
                }
                check_columns(path, line, expected, cells.len())?;
                continue;
            }
        }
        check_columns(path, line, expected, cells.len())?;
        expected = Some(cells.len());
        let mut row = Vec::with_capacity(cells.len());
        for (c, cell) in cells.iter().enumerate() {
            let value: f64 = cell.parse().map_err(|_| DataError::NonNumeric {
                path: path.to_owned(),
                line,
                column: c + 1,
                cell: (*cell).to_owned(),
            })?;
            if !value.is_finite() {
                return Err(DataError::NonFinite {
                    path: path.to_owned(),
                    line,
                    column: c + 1,
                });
            }
            row.push(value);
        }
        if let Some(columns) = layout.pose_columns() {
            let q = [3, 4, 5, 6].map(|k| row[columns[k]]);
            quaternion_from_xyzw(q).map_err(|source| DataError::Quaternion {
                path: path.to_owned(),
                line,
                column: columns[3] + 1,
                source,
            })?;
            row = columns.iter().map(|&c| row[c]).collect();
        }
        rows.push(row);
    }
    if rows.len() < min_rows {
        return Err(DataError::TooFewRows {
            path: path.to_owned(),
            rows: rows.len(),
        });
    }
    let width = rows.first().map_or(0, Vec::len);
    Ok(DMatrix::from_fn(rows.len(), width, |t, c| rows[t][c]))
}

fn check_columns(
    path: &Path,
    line: usize,
    expected: Option<usize>,
    got: usize,
) -> Result<(), DataError> {
    match expected {
        Some(e) if e != got => Err(DataError::ColumnCount {
            path: path.to_owned(),
            line,
            expected: e,
            got,
        }),
        _ => Ok(()),
    }
}

/// Reads demonstrations from files and directories (every `*.csv` directly inside, in name
/// order). All must share one column count.
pub fn read_demonstrations(
    inputs: &[PathBuf],
    layout: DemoLayout,
) -> Result<Vec<Demonstration>, DataError> {
    let mut files = Vec::new();
    for input in inputs {
        if input.is_dir() {
            let entries = std::fs::read_dir(input).map_err(|source| DataError::Io {
                path: input.clone(),
                source,
            })?;
            let mut found: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "csv"))
                .collect();
            if found.is_empty() {
                return Err(DataError::NoDemonstrations {
                    path: input.clone(),
                });
            }
            found.sort();
            files.extend(found);
        } else {
            files.push(input.clone());
        }
    }
    if files.is_empty() {
        return Err(DataError::NoDemonstrations {
            path: PathBuf::from("(no --demos given)"),
        });
    }
    let mut demonstrations: Vec<Demonstration> = Vec::with_capacity(files.len());
    for path in files {
        let values = read_demonstration_csv(&path, layout)?;
        if let Some(first) = demonstrations.first()
            && first.values.ncols() != values.ncols()
        {
            return Err(DataError::MismatchedLayouts {
                path,
                first: first.path.clone(),
                expected: first.values.ncols(),
                got: values.ncols(),
            });
        }
        demonstrations.push(Demonstration { path, values });
    }
    Ok(demonstrations)
}

/// A model as stored in a file, with the demonstration layout it was trained from (used to
/// read observation files in the same layout).
#[derive(Debug, Clone, PartialEq)]
pub struct SavedModel {
    /// File layout of the training demonstrations.
    pub demo_layout: DemoLayout,
    /// The model.
    pub model: PoseProMP,
}

const MODEL_FORMAT: &str = "teleassist-promp";
const SET_FORMAT: &str = "teleassist-promp-set";
/// Version written. Version 2 added the optional `weight_covariance_factor`; version 1
/// files (no factor) still load, as dense models.
const FORMAT_VERSION: u32 = 2;
const OLDEST_FORMAT_VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    format: String,
    version: u32,
    demo_layout: DemoLayout,
    layout: ValueLayout,
    /// `[x, y, z, w]` of the log map's reference orientation.
    reference_xyzw: [f64; 4],
    basis: Basis,
    dims: usize,
    mean_length: usize,
    sample_period: f64,
    mean_weights: Vec<f64>,
    weight_covariance: Vec<Vec<f64>>,
    /// Rows of `U` (`n·m × r`) with `weight_covariance = U Uᵀ`, when the model has one
    /// (see [`ProMP::weight_covariance_factor`]); checked against `weight_covariance` on load.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    weight_covariance_factor: Option<Vec<Vec<f64>>>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SetFile {
    format: String,
    version: u32,
    parts: BTreeMap<String, ModelFile>,
}

impl ModelFile {
    fn from_model(saved: &SavedModel) -> Self {
        let promp = saved.model.promp();
        let cov = promp.weight_covariance();
        Self {
            format: MODEL_FORMAT.into(),
            version: FORMAT_VERSION,
            demo_layout: saved.demo_layout,
            layout: saved.model.layout(),
            reference_xyzw: quaternion_to_xyzw(saved.model.reference()),
            basis: promp.basis().clone(),
            dims: promp.dims(),
            mean_length: promp.mean_length(),
            sample_period: promp.sample_period(),
            mean_weights: promp.mean_weights().iter().copied().collect(),
            weight_covariance: rows_of(cov),
            weight_covariance_factor: promp.weight_covariance_factor().map(rows_of),
        }
    }

    fn into_model(self, path: &Path, field_prefix: &str) -> Result<SavedModel, DataError> {
        let field_error = |field: &str, reason: String| DataError::ModelField {
            path: path.to_owned(),
            field: format!("{field_prefix}{field}"),
            reason,
        };
        if !(OLDEST_FORMAT_VERSION..=FORMAT_VERSION).contains(&self.version) {
            return Err(field_error(
                "version",
                format!(
                    "{} is not supported (expected {OLDEST_FORMAT_VERSION} to {FORMAT_VERSION})",
                    self.version
                ),
            ));
        }
        if self.version < 2 && self.weight_covariance_factor.is_some() {
            return Err(field_error(
                "weight_covariance_factor",
                format!("not part of version {} files", self.version),
            ));
        }
        let reference = quaternion_from_xyzw(self.reference_xyzw)
            .map_err(|e| field_error("reference_xyzw", e.to_string()))?;
        let basis = Basis::new(
            self.basis.count(),
            self.basis.width(),
            self.basis.first_centre(),
            self.basis.last_centre(),
        )
        .map_err(|e| field_error("basis", e.to_string()))?;
        if let ValueLayout::Plain { dims: 0 } = self.layout {
            return Err(field_error(
                "layout",
                "plain layout with 0 dimensions".into(),
            ));
        }
        if self.dims != self.layout.learned_dims() {
            return Err(field_error(
                "dims",
                format!(
                    "{} does not match the layout, which is learned in {} dimensions",
                    self.dims,
                    self.layout.learned_dims()
                ),
            ));
        }
        if let Some((i, row)) = self
            .weight_covariance
            .iter()
            .enumerate()
            .find(|(_, r)| r.len() != self.weight_covariance.len())
        {
            return Err(field_error(
                "weight_covariance",
                format!(
                    "row {i} has {} entries; the matrix must be square ({} rows)",
                    row.len(),
                    self.weight_covariance.len()
                ),
            ));
        }
        let n = self.weight_covariance.len();
        let covariance = DMatrix::from_fn(n, n, |i, j| self.weight_covariance[i][j]);
        let promp = ProMP::from_weight_distribution(
            basis,
            self.dims,
            DVector::from_vec(self.mean_weights),
            covariance,
            self.mean_length,
            self.sample_period,
        )
        .map_err(|e| match e {
            PrompError::InvalidModel { field, reason } => field_error(&field, reason),
            other => field_error("model", other.to_string()),
        })?;
        let promp = match self.weight_covariance_factor {
            None => promp,
            Some(rows) => {
                let columns = rows.first().map_or(0, Vec::len);
                if let Some((i, row)) = rows.iter().enumerate().find(|(_, r)| r.len() != columns) {
                    return Err(field_error(
                        "weight_covariance_factor",
                        format!("row {i} has {} entries; row 0 has {columns}", row.len()),
                    ));
                }
                let factor = DMatrix::from_fn(rows.len(), columns, |i, j| rows[i][j]);
                promp
                    .with_weight_covariance_factor(factor)
                    .map_err(|e| match e {
                        PrompError::InvalidModel { field, reason } => field_error(&field, reason),
                        other => field_error("weight_covariance_factor", other.to_string()),
                    })?
            }
        };
        let model = PoseProMP::from_parts(self.layout, reference, promp)
            .map_err(|e| field_error("dims", e.to_string()))?;
        Ok(SavedModel {
            demo_layout: self.demo_layout,
            model,
        })
    }
}

/// The rows of `matrix`, for JSON.
fn rows_of(matrix: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..matrix.nrows())
        .map(|i| matrix.row(i).iter().copied().collect())
        .collect()
}

/// Saves a model as JSON.
pub fn save_model(path: &Path, saved: &SavedModel) -> Result<(), DataError> {
    let json = serde_json::to_string_pretty(&ModelFile::from_model(saved)).map_err(|source| {
        DataError::ModelJson {
            path: path.to_owned(),
            source,
        }
    })?;
    Ok(write_atomically(path, json.as_bytes())?)
}

/// Loads and validates a model file.
pub fn load_model(path: &Path) -> Result<SavedModel, DataError> {
    let text = std::fs::read_to_string(path).map_err(|source| DataError::Io {
        path: path.to_owned(),
        source,
    })?;
    parse_model(&text, path)
}

/// Parses and validates model JSON text; `path` only names the source in errors.
pub fn parse_model(text: &str, path: &Path) -> Result<SavedModel, DataError> {
    let file: ModelFile = serde_json::from_str(text).map_err(|source| DataError::ModelJson {
        path: path.to_owned(),
        source,
    })?;
    if file.format != MODEL_FORMAT {
        return Err(DataError::ModelField {
            path: path.to_owned(),
            field: "format".into(),
            reason: format!("{:?}, expected {MODEL_FORMAT:?}", file.format),
        });
    }
    file.into_model(path, "")
}

/// Saves a body-part set (all parts trained from `demo_layout` files) as one JSON file.
pub fn save_body_part_set(
    path: &Path,
    set: &BodyPartSet,
    demo_layout: DemoLayout,
) -> Result<(), DataError> {
    let file = SetFile {
        format: SET_FORMAT.into(),
        version: FORMAT_VERSION,
        parts: set
            .parts
            .iter()
            .map(|(name, model)| {
                let saved = SavedModel {
                    demo_layout,
                    model: model.clone(),
                };
                (name.clone(), ModelFile::from_model(&saved))
            })
            .collect(),
    };
    let json = serde_json::to_string_pretty(&file).map_err(|source| DataError::ModelJson {
        path: path.to_owned(),
        source,
    })?;
    Ok(write_atomically(path, json.as_bytes())?)
}

/// Loads and validates a body-part set file.
pub fn load_body_part_set(path: &Path) -> Result<BodyPartSet, DataError> {
    let text = std::fs::read_to_string(path).map_err(|source| DataError::Io {
        path: path.to_owned(),
        source,
    })?;
    let file: SetFile = serde_json::from_str(&text).map_err(|source| DataError::ModelJson {
        path: path.to_owned(),
        source,
    })?;
    if file.format != SET_FORMAT {
        return Err(DataError::ModelField {
            path: path.to_owned(),
            field: "format".into(),
            reason: format!("{:?}, expected {SET_FORMAT:?}", file.format),
        });
    }
    let mut parts = BTreeMap::new();
    for (name, part) in file.parts {
        let saved = part.into_model(path, &format!("parts.{name}."))?;
        parts.insert(name, saved.model);
    }
    Ok(BodyPartSet { parts })
}

/// The `condition` command's trajectory CSV: header, then per phase `z`, the mean values in
/// the layout and one standard deviation per learned coordinate (Rust's shortest round-trip
/// float format, so the bytes are deterministic).
pub fn trajectory_csv(model: &PoseProMP, phases: &[f64]) -> String {
    let layout = model.layout();
    let mut header = vec!["z".to_string()];
    header.extend(layout.value_names());
    header.extend(
        layout
            .learned_names()
            .into_iter()
            .map(|n| format!("std_{n}")),
    );
    let mean = model.mean_values(phases);
    let std = model.std_learned(phases);
    let mut out = header.join(",");
    out.push('\n');
    for (t, z) in phases.iter().enumerate() {
        out.push_str(&z.to_string());
        for v in mean.row(t).iter().chain(std.row(t).iter()) {
            out.push(',');
            out.push_str(&v.to_string());
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ihmc_layouts_pick_one_hand_and_reorder_to_pose() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ihmc.csv");
        // left: q = (0, 0, 0, 1), p = (1, 2, 3); right: q = (0, 0, 1, 0), p = (4, 5, 6).
        let row = "0,0,0,1,1,2,3,0,0,1,0,4,5,6\n";
        std::fs::write(&path, row.repeat(2)).unwrap();
        let left = read_demonstration_csv(&path, DemoLayout::IhmcLeft).unwrap();
        assert_eq!(
            left.row(0).iter().copied().collect::<Vec<_>>(),
            [1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0]
        );
        let right = read_demonstration_csv(&path, DemoLayout::IhmcRight).unwrap();
        assert_eq!(
            right.row(1).iter().copied().collect::<Vec<_>>(),
            [4.0, 5.0, 6.0, 0.0, 0.0, 1.0, 0.0]
        );
    }

    #[test]
    fn header_line_is_optional_and_blank_lines_are_skipped() {
        let dir = tempfile::tempdir().unwrap();
        let with = dir.path().join("with.csv");
        let without = dir.path().join("without.csv");
        std::fs::write(&with, "a,b\n1,2\n\n3,4\n").unwrap();
        std::fs::write(&without, "1,2\n3,4\n").unwrap();
        assert_eq!(
            read_demonstration_csv(&with, DemoLayout::Plain).unwrap(),
            read_demonstration_csv(&without, DemoLayout::Plain).unwrap()
        );
    }
}
