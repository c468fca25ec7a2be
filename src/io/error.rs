//! What can go wrong with a file: every error names the file and what was being done to it.

use std::path::{Path, PathBuf};

type Result<T, E = FileError> = std::result::Result<T, E>;

/// A file that could not be written or read back.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    #[error("cannot {action} {}: {source}", path.display())]
    Io {
        action: &'static str,
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot {action} {}: {source}", path.display())]
    Csv {
        action: &'static str,
        path: PathBuf,
        source: csv::Error,
    },
    #[error("{}: {source}", path.display())]
    Json {
        path: PathBuf,
        source: serde_json::Error,
    },
    #[error("{}: {message}", path.display())]
    Malformed { path: PathBuf, message: String },
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// Text could not be formatted (never, for text written into a String).
    #[error("cannot format text: {0}")]
    Format(#[from] std::fmt::Error),
}

impl FileError {
    pub fn io(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> FileError {
        let path = path.to_path_buf();
        move |source| FileError::Io {
            action,
            path,
            source,
        }
    }

    pub fn csv(action: &'static str, path: &Path) -> impl FnOnce(csv::Error) -> FileError {
        let path = path.to_path_buf();
        move |source| FileError::Csv {
            action,
            path,
            source,
        }
    }

    pub fn json(path: &Path) -> impl FnOnce(serde_json::Error) -> FileError {
        let path = path.to_path_buf();
        move |source| FileError::Json { path, source }
    }

    pub fn malformed(path: &Path, message: impl std::fmt::Display) -> FileError {
        FileError::Malformed {
            path: path.to_path_buf(),
            message: message.to_string(),
        }
    }
}

/// A picture that plotters could not draw.
#[derive(Debug, thiserror::Error)]
#[error("plotting failed: {0}")]
pub struct PlotError(pub String);

/// A CSV file being written, whose every error names it.
pub struct CsvOut {
    writer: csv::Writer<std::fs::File>,
    path: PathBuf,
}

impl CsvOut {
    pub fn create(path: &Path) -> Result<Self> {
        Ok(Self {
            writer: csv::Writer::from_path(path).map_err(FileError::csv("write", path))?,
            path: path.to_path_buf(),
        })
    }

    /// One record of fields.
    pub fn row<I>(&mut self, fields: I) -> Result<()>
    where
        I: IntoIterator,
        I::Item: AsRef<[u8]>,
    {
        self.writer
            .write_record(fields)
            .map_err(FileError::csv("write", &self.path))
    }

    /// One record from a struct (its field names head the file).
    pub fn serialize<S: serde::Serialize>(&mut self, record: S) -> Result<()> {
        self.writer
            .serialize(record)
            .map_err(FileError::csv("write", &self.path))
    }

    /// Flushes the file to disk.
    pub fn finish(mut self) -> Result<()> {
        self.writer
            .flush()
            .map_err(FileError::io("write", &self.path))
    }
}

/// Every record of a CSV file with a header line.
pub fn read_csv(path: &Path) -> Result<Vec<csv::StringRecord>> {
    let mut reader = csv::Reader::from_path(path).map_err(FileError::csv("read", path))?;
    reader
        .records()
        .collect::<Result<_, _>>()
        .map_err(FileError::csv("read", path))
}

/// Column `k` (from 0) of a record of `path`, parsed; the error names the line and column.
pub fn column<T>(record: &csv::StringRecord, k: usize, path: &Path) -> Result<T>
where
    T: std::str::FromStr,
    T::Err: std::fmt::Display,
{
    let line = record.position().map_or(0, |p| p.line());
    let text = record
        .get(k)
        .ok_or_else(|| FileError::malformed(path, format!("line {line}: no column {}", k + 1)))?;
    text.parse().map_err(|e| {
        FileError::malformed(
            path,
            format!("line {line}, column {}: `{text}`: {e}", k + 1),
        )
    })
}
