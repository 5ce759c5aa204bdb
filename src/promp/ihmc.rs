//! ProMPs learned by IHMC's C++ `promp` library, read from its JSON files (`weights`,
//! `covariance`, `stdBasisFunction`, `numSamples`, `dims`): the reference distributions of
//! real teleoperated motions (the LeftPunch chest and forearm models) that our demonstrator
//! is fitted to.
//!
//! The library's basis is ours under the `ihmc` preset but with the file's own variance:
//! `m = weights / dims` normalized Gaussians of variance `stdBasisFunction`, centres evenly
//! spaced over `[−2h, 1 + 2h]`; weights are dimension-major, as ours. The files carry no
//! sample period; the caller gives the one it assumes.

use std::path::Path;

use nalgebra::{DMatrix, DVector};
use serde::Deserialize;

use super::basis::Basis;
use super::error::{DataError, PrompError};
use super::model::ProMP;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct IhmcFile {
    weights: Vec<f64>,
    covariance: Vec<Vec<f64>>,
    #[serde(rename = "stdBasisFunction")]
    std_basis_function: f64,
    #[serde(rename = "numSamples")]
    num_samples: usize,
    dims: usize,
}

/// Reads and validates an IHMC ProMP JSON file; `sample_period` s between its samples.
pub fn read_ihmc_promp(path: &Path, sample_period: f64) -> Result<ProMP, DataError> {
    let text = std::fs::read_to_string(path).map_err(|source| DataError::Io {
        path: path.to_owned(),
        source,
    })?;
    parse_ihmc_promp(&text, path, sample_period)
}

/// Parses IHMC ProMP JSON text; `path` only names the source in errors.
pub fn parse_ihmc_promp(text: &str, path: &Path, sample_period: f64) -> Result<ProMP, DataError> {
    let file: IhmcFile = serde_json::from_str(text).map_err(|source| DataError::ModelJson {
        path: path.to_owned(),
        source,
    })?;
    let field_error = |field: &str, reason: String| DataError::ModelField {
        path: path.to_owned(),
        field: field.into(),
        reason,
    };
    if file.dims == 0 {
        return Err(field_error("dims", "must be at least 1".into()));
    }
    let size = file.weights.len();
    if size == 0 || !size.is_multiple_of(file.dims) {
        return Err(field_error(
            "weights",
            format!(
                "{size} entries, expected a positive multiple of dims = {}",
                file.dims
            ),
        ));
    }
    if let Some(i) = file.weights.iter().position(|w| !w.is_finite()) {
        return Err(field_error("weights", format!("entry {i} is not finite")));
    }
    if file.num_samples < 2 {
        return Err(field_error(
            "numSamples",
            format!("{}, expected at least 2", file.num_samples),
        ));
    }
    if file.covariance.len() != size {
        return Err(field_error(
            "covariance",
            format!(
                "{} rows, expected one per weight ({size})",
                file.covariance.len()
            ),
        ));
    }
    if let Some((r, row)) = file
        .covariance
        .iter()
        .enumerate()
        .find(|(_, row)| row.len() != size)
    {
        return Err(field_error(
            "covariance",
            format!("row {r} has {} entries, expected {size}", row.len()),
        ));
    }
    let h = file.std_basis_function;
    let basis = Basis::new(size / file.dims, h, -2.0 * h, 1.0 + 2.0 * h).map_err(|e| {
        field_error(
            "stdBasisFunction",
            match e {
                PrompError::InvalidBasis { reason } => reason,
                other => other.to_string(),
            },
        )
    })?;
    let covariance = DMatrix::from_fn(size, size, |r, c| file.covariance[r][c]);
    ProMP::from_weight_distribution(
        basis,
        file.dims,
        DVector::from_vec(file.weights),
        covariance,
        file.num_samples,
        sample_period,
    )
    .map_err(|e| match e {
        PrompError::InvalidModel { field, reason } => field_error(
            match field.as_str() {
                "weight_covariance" => "covariance",
                "mean_weights" => "weights",
                "sample_period" => "sample period (given, not in the file)",
                other => other,
            },
            reason,
        ),
        other => DataError::Promp {
            path: path.to_owned(),
            source: other,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(weights: &str, covariance: &str, extra: &str) -> String {
        format!(
            r#"{{"weights": {weights}, "covariance": {covariance}, "stdBasisFunction": 0.25,
            "numSamples": 10, "dims": 1{extra}}}"#
        )
    }

    #[test]
    fn a_valid_file_gives_its_distribution() {
        let text = file("[1.0, 2.0]", "[[0.5, 0.1], [0.1, 0.4]]", "");
        let promp = parse_ihmc_promp(&text, Path::new("x.json"), 0.1).expect("valid");
        assert_eq!(promp.basis().count(), 2);
        assert_eq!(promp.basis().width(), 0.25);
        assert_eq!(promp.basis().first_centre(), -0.5);
        assert_eq!(promp.mean_length(), 10);
        assert_eq!(promp.mean_weights().as_slice(), &[1.0, 2.0]);
        assert_eq!(promp.weight_covariance()[(0, 1)], 0.1);
    }

    #[test]
    fn errors_name_the_file_and_the_field() {
        let cases = [
            (file("[1.0, 2.0]", "[[0.5, 0.1]]", ""), "`covariance`"),
            (file("[1.0, 2.0]", "[[0.5], [0.1, 0.4]]", ""), "row 0"),
            (file("[]", "[]", ""), "`weights`"),
            (
                file("[1.0, 2.0]", "[[0.5, 0.1], [0.1, -0.4]]", ""),
                "`covariance`",
            ),
            (
                r#"{"weights": [1.0], "covariance": [[1.0]], "stdBasisFunction": -1,
                "numSamples": 10, "dims": 1}"#
                    .to_string(),
                "`stdBasisFunction`",
            ),
            (
                file("[1.0, 2.0]", "[[0.5, 0.1], [0.1, 0.4]]", r#", "x": 1"#),
                "unknown field",
            ),
        ];
        for (text, expected) in cases {
            let message = parse_ihmc_promp(&text, Path::new("chest.json"), 0.1)
                .expect_err(&text)
                .to_string();
            assert!(message.starts_with("chest.json"), "{message}");
            assert!(message.contains(expected), "{message} lacks {expected}");
        }
    }
}
