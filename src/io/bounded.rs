//! Input files read whole, with a bound on what a file can make the program allocate.
//!
//! Every reader of the crate (scenes, parameter files, strain paths, node/tet CSV, Chrono Workbench
//! tables, Matrix Market) reads its file through [`read_to_string`] with a byte limit for its kind
//! ([`Limit`]):
//! - a regular file longer than the limit is refused from its metadata, before any byte is read;
//! - anything else that can be opened (a character device such as `/dev/zero`, a FIFO) is read
//!   through a window of `min(limit, STREAM_LIMIT)` bytes plus one; a stream that goes on past it is
//!   refused without reading more;
//! - a directory is refused by name.
//!
//! Structures parsed from a file are then bounded by its length: a row costs at least one byte, so a
//! count announced by a header (the Matrix Market size line, a table's row count) is checked against
//! the number of bytes that are left before anything is reserved from it.

use std::io::Read;
use std::path::Path;

/// Largest stream (non-regular file) read, bytes: 16 MiB.
pub const STREAM_LIMIT: u64 = 16 << 20;

/// File kinds and their byte limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Limit {
    /// Scene and parameter files (TOML): 16 MiB, three orders of magnitude above the largest shipped
    /// scene; what a scene holds (tables, arrays of cycles) is bounded by it.
    Scene,
    /// A strain path of `ldpm material`: 256 MiB (about 5 million increments of three strains).
    Path,
    /// Mesh and matrix files (node/tet CSV, Workbench tables, Matrix Market): 8 GiB, above the
    /// tables of a mesh of ten million tets.
    Mesh,
}

impl Limit {
    /// The limit in bytes.
    pub fn bytes(self) -> u64 {
        match self {
            Limit::Scene => 16 << 20,
            Limit::Path => 256 << 20,
            Limit::Mesh => 8 << 30,
        }
    }
}

/// Why a file cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("{0}")]
    Io(#[from] std::io::Error),
    #[error("is a directory, not a file")]
    Directory,
    #[error("{size} bytes: larger than the limit of {limit} bytes for this kind of file")]
    TooLarge { size: u64, limit: u64 },
    #[error("not a regular file, and more than {limit} bytes long (read stops there)")]
    EndlessStream { limit: u64 },
    #[error("not UTF-8 text (byte {offset})")]
    NotText { offset: usize },
}

impl From<ReadError> for std::io::Error {
    /// An I/O error as it was, any other refusal as an error of kind `Other` with its message.
    fn from(e: ReadError) -> Self {
        match e {
            ReadError::Io(e) => e,
            other => std::io::Error::other(other.to_string()),
        }
    }
}

/// Reads `path` whole as UTF-8 text, refusing a file larger than `limit` (see the module docs).
pub fn read_to_string(path: &Path, limit: Limit) -> Result<String, ReadError> {
    let bytes = read(path, limit)?;
    String::from_utf8(bytes).map_err(|e| ReadError::NotText {
        offset: e.utf8_error().valid_up_to(),
    })
}

/// Reads `path` whole as bytes, refusing a file larger than `limit` (see the module docs).
pub fn read(path: &Path, limit: Limit) -> Result<Vec<u8>, ReadError> {
    let meta = std::fs::metadata(path)?;
    if meta.is_dir() {
        return Err(ReadError::Directory);
    }
    let limit = limit.bytes();
    let window = if meta.is_file() {
        if meta.len() > limit {
            return Err(ReadError::TooLarge {
                size: meta.len(),
                limit,
            });
        }
        limit
    } else {
        limit.min(STREAM_LIMIT)
    };
    let f = std::fs::File::open(path)?;
    let mut buf = Vec::with_capacity(if meta.is_file() {
        meta.len() as usize
    } else {
        0
    });
    f.take(window + 1).read_to_end(&mut buf)?;
    if buf.len() as u64 > window {
        return Err(if meta.is_file() {
            // The file grew while it was read.
            ReadError::TooLarge {
                size: buf.len() as u64,
                limit,
            }
        } else {
            ReadError::EndlessStream { limit: window }
        });
    }
    Ok(buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dev_zero_and_directories_are_refused() {
        let z = Path::new("/dev/zero");
        if z.exists() {
            match read(z, Limit::Mesh) {
                Err(ReadError::EndlessStream { limit }) => assert_eq!(limit, STREAM_LIMIT),
                other => panic!("{other:?}"),
            }
        }
        assert!(matches!(
            read(&std::env::temp_dir(), Limit::Scene),
            Err(ReadError::Directory)
        ));
    }
}
