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
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (file, path, message) = (one_line(&self.file), one_line(&self.path), one_line(&self.message));
        if path.is_empty() {
            write!(f, "{file}: {message}")
        } else {
            write!(f, "{file}: at `{path}`: {message}")
        }
    }
}

/// Messages quote names from the model file, which may hold control characters; escaping
/// them keeps every message on one line.
fn one_line(s: &str) -> String {
    s.chars().flat_map(|c| if c.is_control() { c.escape_default().collect::<Vec<_>>() } else { vec![c] }).collect()
}

impl std::error::Error for Error {}

/// The result of every fallible stage.
pub type Result<T, E = Error> = std::result::Result<T, E>;
