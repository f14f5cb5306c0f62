//! Located errors: every problem names the model file, the JSON path and what is wrong.

use std::fmt;

/// An error in a model file.
#[derive(Clone, Debug, PartialEq)]
pub struct Error {
    /// The model file, as given to the loader (for example `models/car_2r.json`).
    pub file: String,
    /// JSON path of the offending value, like `base.drive` or `task.outputs[1].expr`;
    /// empty for the document itself.
    pub path: String,
    pub message: String,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(f, "{}: at `{}`: {}", self.file, self.path, self.message)
        }
    }
}

impl std::error::Error for Error {}

pub type Result<T, E = Error> = std::result::Result<T, E>;
