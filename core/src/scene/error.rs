//! Scene errors with file, line and column.

use std::fmt;

/// An invalid scene: where and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneError {
    pub file: String,
    /// 1-based line and column; 0 when the error has no position (e.g. a `--set`).
    pub line: usize,
    pub column: usize,
    pub message: String,
}

impl std::error::Error for SceneError {}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line > 0 {
            write!(f, "{}:{}:{}: {}", self.file, self.line, self.column, self.message)
        } else {
            write!(f, "{}: {}", self.file, self.message)
        }
    }
}

impl SceneError {
    pub(crate) fn from_toml(e: &toml::de::Error, file: &str, text: &str) -> Self {
        let offset = e.span().map(|s| s.start).unwrap_or(0);
        Self::at(file, text, offset, e.message().trim().to_string())
    }

    pub(crate) fn at(file: &str, text: &str, offset: usize, message: String) -> Self {
        let before = &text[..offset.min(text.len())];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map(|l| l.chars().count()).unwrap_or(0) + 1;
        Self { file: file.to_string(), line, column, message }
    }

    /// An error about the file as a whole (no line to point at).
    pub fn unlocated(file: &str, message: String) -> Self {
        Self { file: file.to_string(), line: 0, column: 0, message }
    }
}
