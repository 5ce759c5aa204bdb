//! Reading a robot file: the URDF's text and the [`Model`] built from it (the plants build
//! their bodies from the same text).

use std::path::{Path, PathBuf};

use super::{Model, UrdfError};

/// A robot file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum RobotFileError {
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Urdf(#[from] UrdfError),
}

/// Reads and parses the URDF at `path`: the model and the file's text.
pub fn load_robot(path: &Path) -> Result<(Model, String), RobotFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| RobotFileError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let model = Model::from_urdf_str(&text)?;
    Ok((model, text))
}
