//! Checkpoints of a run: everything needed to continue it so that it computes exactly what the
//! uninterrupted run computes (`ldpm run --resume DIR`).
//!
//! A checkpoint is one file, `DIR/checkpoint.bin`, replaced atomically ([`crate::io::atomic`]): a
//! run killed at any moment leaves the previous checkpoint or the new one, never a mix. It is
//! written every `[output] checkpoint_every` converged increments (explicit: output rows; default
//! [`DEFAULT_EVERY`]; 0 = never by count), at least every `checkpoint_seconds` of wall time
//! (default [`DEFAULT_SECONDS`]; checked at the same points), once before the first increment
//! (increment 0: the scene and its hash, so a run killed before its first checkpoint can still be
//! resumed — from the start), and when a run is interrupted by a signal.
//!
//! Contents (named sections of `f64` words, bytes or text):
//! - the crate version, the scene's TOML text with every override applied (what a resume without a
//!   scene argument runs), its source name, and the **scene hash**: FNV-1a (64 bit) of the
//!   *expanded* scene ([`Scene::expanded`], presets written out) as TOML, with the checkpoint
//!   cadence keys cleared — so a resume may change how often it checkpoints, and nothing else;
//! - the rows of `response.csv` and the index of the last VTU step that belong to the state;
//! - static runs: the committed solver state ([`crate::solve::SolverState`]: $u$, $\lambda$, the carried
//!   residual, the next step size, the last increment's $\Delta u$ and $\Delta\lambda$ for the sign rule,
//!   measures, peak load), the stepper's own state (step-size references, constraint mode:
//!   [`crate::solve::Stepper::state_words`]), the committed facet histories and branch flags
//!   ([`crate::material::Words`]), the loading segment (unloading–reloading cycles) and its
//!   direction, counters (iterations, cut-backs), and the facet fields of the outputs (their
//!   dissipated energy is integrated between increments);
//! - explicit runs: the central-difference state ([`crate::dynamics::CentralDifference::state_words`]:
//!   step index, the three displacement levels, internal forces, committed histories, energy
//!   accumulators), the output counters and the facet fields.
//!
//! Words are stored as the little-endian bits of each `f64`, so every value (non-finite ones
//! included) comes back bit for bit. The file ends with an FNV-1a checksum of everything before
//! it; a file that fails it, or any other check, is refused with the reason.
//!
//! Layout: `LDPMCKPT`, format number (u32), then sections — name length (u16), name, kind (u8:
//! 0 words, 1 bytes), payload length (u64, in words or bytes), payload — then `END.` and the
//! checksum (u64).

use super::RunError;
use crate::scene::Scene;
use std::path::{Path, PathBuf};

/// Converged increments (explicit: output rows) between checkpoints by default.
pub const DEFAULT_EVERY: usize = 20;
/// Wall seconds between checkpoints by default.
pub const DEFAULT_SECONDS: f64 = 300.0;
/// The checkpoint file in a run's output directory.
pub const FILE: &str = "checkpoint.bin";

const MAGIC: &[u8; 8] = b"LDPMCKPT";
/// 2: the explicit state holds the committed histories only (the trial buffer is scratch).
const FORMAT: u32 = 2;
const END: &[u8; 4] = b"END.";

/// Why a checkpoint cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not a usable checkpoint: {reason}")]
    Corrupt { path: PathBuf, reason: String },
    #[error("{path}: section `{section}`: {reason}")]
    Section {
        path: PathBuf,
        section: String,
        reason: String,
    },
    #[error(
        "{path}: the checkpoint was written by ldpm {found}, this is ldpm {expected}: resume it with \
         that version, or start the run again"
    )]
    Version {
        path: PathBuf,
        found: String,
        expected: String,
    },
    #[error(
        "{path}: the scene differs from the one the run was started with (scene hash {found}, \
         checkpoint {expected}): resume with the same scene and overrides (only \
         output.checkpoint_every and output.checkpoint_seconds may change), or start a new run"
    )]
    SceneChanged {
        path: PathBuf,
        found: String,
        expected: String,
    },
    #[error("{path}: a {found} checkpoint, but the scene runs the {expected} solver")]
    Kind {
        path: PathBuf,
        found: String,
        expected: String,
    },
}

#[derive(Clone, Debug, PartialEq)]
enum Payload {
    Words(Vec<f64>),
    Bytes(Vec<u8>),
}

/// A checkpoint in memory: named sections.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Checkpoint {
    sections: Vec<(String, Payload)>,
    path: PathBuf,
}

/// FNV-1a, 64 bit.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The scene hash (see the module docs), as 16 hex digits.
pub fn scene_hash(scene: &Scene) -> String {
    let mut s = scene.clone();
    s.output.checkpoint_every = None;
    s.output.checkpoint_seconds = None;
    let text = match s.expanded() {
        Ok(e) => e.to_toml(),
        Err(_) => s.to_toml(),
    };
    format!("{:016x}", fnv1a(text.as_bytes()))
}

/// The path of the checkpoint in `dir`.
pub fn path_in(dir: &Path) -> PathBuf {
    dir.join(FILE)
}

impl Checkpoint {
    /// An empty checkpoint.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds (or replaces) a section of words.
    pub fn put_words(&mut self, name: &str, w: Vec<f64>) {
        self.put(name, Payload::Words(w));
    }

    /// Adds (or replaces) a text section.
    pub fn put_text(&mut self, name: &str, t: &str) {
        self.put(name, Payload::Bytes(t.as_bytes().to_vec()));
    }

    fn put(&mut self, name: &str, p: Payload) {
        match self.sections.iter_mut().find(|(n, _)| n == name) {
            Some(s) => s.1 = p,
            None => self.sections.push((name.to_string(), p)),
        }
    }

    fn err(&self, section: &str, reason: impl Into<String>) -> CheckpointError {
        CheckpointError::Section {
            path: self.path.clone(),
            section: section.into(),
            reason: reason.into(),
        }
    }

    /// The words of section `name`.
    pub fn words(&self, name: &str) -> Result<&[f64], CheckpointError> {
        match self.sections.iter().find(|(n, _)| n == name) {
            Some((_, Payload::Words(w))) => Ok(w),
            Some(_) => Err(self.err(name, "holds bytes, not words")),
            None => Err(self.err(name, "missing")),
        }
    }

    /// The words of section `name`, which must hold exactly `n`.
    pub fn words_n(&self, name: &str, n: usize) -> Result<&[f64], CheckpointError> {
        let w = self.words(name)?;
        if w.len() != n {
            return Err(self.err(name, format!("{} words, expected {n}", w.len())));
        }
        Ok(w)
    }

    /// The text of section `name`.
    pub fn text(&self, name: &str) -> Result<&str, CheckpointError> {
        match self.sections.iter().find(|(n, _)| n == name) {
            Some((_, Payload::Bytes(b))) => {
                std::str::from_utf8(b).map_err(|_| self.err(name, "not UTF-8 text"))
            }
            Some(_) => Err(self.err(name, "holds words, not text")),
            None => Err(self.err(name, "missing")),
        }
    }

    /// A word that must be a count (a non-negative integer below 2^53).
    pub fn count(&self, section: &str, index: usize) -> Result<usize, CheckpointError> {
        let w = self.words(section)?;
        let x = *w
            .get(index)
            .ok_or_else(|| self.err(section, format!("no word {index}")))?;
        to_count(x).ok_or_else(|| self.err(section, format!("word {index} = {x} is not a count")))
    }

    /// The rows of `response.csv` that belong to the state (word 0 of `counters`; static runs:
    /// the converged increments): 0 for the checkpoint written before the first increment,
    /// from which a resume starts the run again.
    pub fn rows(&self) -> Result<usize, CheckpointError> {
        self.count("counters", 0)
    }

    /// The file this checkpoint was read from (empty for one built in memory).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The encoded file.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&FORMAT.to_le_bytes());
        for (name, p) in &self.sections {
            b.extend_from_slice(&(name.len() as u16).to_le_bytes());
            b.extend_from_slice(name.as_bytes());
            match p {
                Payload::Words(w) => {
                    b.push(0);
                    b.extend_from_slice(&(w.len() as u64).to_le_bytes());
                    b.reserve(8 * w.len());
                    for x in w {
                        b.extend_from_slice(&x.to_bits().to_le_bytes());
                    }
                }
                Payload::Bytes(d) => {
                    b.push(1);
                    b.extend_from_slice(&(d.len() as u64).to_le_bytes());
                    b.extend_from_slice(d);
                }
            }
        }
        b.extend_from_slice(END);
        let h = fnv1a(&b);
        b.extend_from_slice(&h.to_le_bytes());
        b
    }

    /// Decodes a file's bytes (`path` names it in errors).
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self, CheckpointError> {
        let bad = |reason: &str| CheckpointError::Corrupt {
            path: path.to_path_buf(),
            reason: reason.to_string(),
        };
        if bytes.len() < MAGIC.len() + 4 + END.len() + 8 || &bytes[..8] != MAGIC {
            return Err(bad("no checkpoint header"));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        if fnv1a(body) != u64::from_le_bytes(sum.try_into().expect("8 bytes")) {
            return Err(bad("checksum mismatch (damaged file)"));
        }
        let format = u32::from_le_bytes(body[8..12].try_into().expect("4 bytes"));
        if format != FORMAT {
            return Err(bad(&format!("format {format}, this build reads {FORMAT}")));
        }
        let end = body.len() - END.len();
        if &body[end..] != END {
            return Err(bad("no end marker"));
        }
        let mut c = Checkpoint {
            sections: Vec::new(),
            path: path.to_path_buf(),
        };
        let mut at = 12;
        let take = |at: &mut usize, n: usize| -> Result<&[u8], CheckpointError> {
            let s = body
                .get(*at..at.saturating_add(n))
                .filter(|_| *at + n <= end)
                .ok_or_else(|| bad("truncated section"))?;
            *at += n;
            Ok(s)
        };
        while at < end {
            let n = u16::from_le_bytes(take(&mut at, 2)?.try_into().expect("2 bytes")) as usize;
            let name = std::str::from_utf8(take(&mut at, n)?)
                .map_err(|_| bad("section name is not UTF-8"))?
                .to_string();
            let kind = take(&mut at, 1)?[0];
            let len = u64::from_le_bytes(take(&mut at, 8)?.try_into().expect("8 bytes"));
            let len = usize::try_from(len).map_err(|_| bad("section too long"))?;
            let payload = match kind {
                0 => {
                    let raw = take(&mut at, len.checked_mul(8).ok_or_else(|| bad("too long"))?)?;
                    Payload::Words(
                        raw.chunks_exact(8)
                            .map(|x| f64::from_bits(u64::from_le_bytes(x.try_into().expect("8"))))
                            .collect(),
                    )
                }
                1 => Payload::Bytes(take(&mut at, len)?.to_vec()),
                k => return Err(bad(&format!("section `{name}` of unknown kind {k}"))),
            };
            c.sections.push((name, payload));
        }
        Ok(c)
    }

    /// Writes `dir/checkpoint.bin` atomically.
    pub fn write(&self, dir: &Path) -> Result<(), RunError> {
        let path = path_in(dir);
        crate::io::atomic::write_atomic(&path, &self.to_bytes()).map_err(super::io_err(&path))
    }

    /// Reads `dir/checkpoint.bin`.
    pub fn read(dir: &Path) -> Result<Self, CheckpointError> {
        let path = path_in(dir);
        let bytes = std::fs::read(&path).map_err(|source| CheckpointError::Io {
            path: path.clone(),
            source,
        })?;
        Self::from_bytes(&bytes, &path)
    }

    /// The checkpoint's crate version, scene text, source and hash, in that order.
    pub fn scene(&self) -> Result<(&str, &str, &str, &str), CheckpointError> {
        Ok((
            self.text("version")?,
            self.text("scene")?,
            self.text("source")?,
            self.text("scene_hash")?,
        ))
    }

    /// Checks that this checkpoint was written by this version for `scene` (same hash).
    pub fn check_scene(&self, scene: &Scene) -> Result<(), CheckpointError> {
        let (version, _, _, hash) = self.scene()?;
        let expected = env!("CARGO_PKG_VERSION");
        if version != expected {
            return Err(CheckpointError::Version {
                path: self.path.clone(),
                found: version.into(),
                expected: expected.into(),
            });
        }
        let found = scene_hash(scene);
        if found != hash {
            return Err(CheckpointError::SceneChanged {
                path: self.path.clone(),
                found,
                expected: hash.into(),
            });
        }
        Ok(())
    }
}

/// The sections every checkpoint starts with.
pub(crate) fn header(setup: &crate::scene::build::Setup, kind: &str) -> Checkpoint {
    let mut c = Checkpoint::new();
    c.put_text("version", env!("CARGO_PKG_VERSION"));
    c.put_text("kind", kind);
    c.put_text("scene", &setup.scene.to_toml());
    c.put_text("source", &setup.source);
    c.put_text("scene_hash", &scene_hash(&setup.scene));
    c
}

/// `x` as a count, if it is one.
pub fn to_count(x: f64) -> Option<usize> {
    (x >= 0.0 && x.fract() == 0.0 && x < 9.007_199_254_740_992e15).then_some(x as usize)
}

/// When the next checkpoint is due: every `every` increments and after `seconds` of wall time.
#[derive(Clone, Debug)]
pub(crate) struct Cadence {
    every: usize,
    seconds: f64,
    last: std::time::Instant,
}

impl Cadence {
    pub fn new(o: &crate::scene::tables::OutputTable) -> Self {
        Self {
            every: o.checkpoint_every.unwrap_or(DEFAULT_EVERY),
            seconds: o.checkpoint_seconds.unwrap_or(DEFAULT_SECONDS),
            last: std::time::Instant::now(),
        }
    }

    /// Whether a checkpoint is due after increment (or row) `k`; restarts the clock when it is.
    pub fn due(&mut self, k: usize) -> bool {
        let by_count = self.every > 0 && k % self.every == 0;
        let by_time = self.last.elapsed().as_secs_f64() >= self.seconds;
        if by_count || by_time {
            self.last = std::time::Instant::now();
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sections_round_trip_and_damage_is_detected() {
        let mut c = Checkpoint::new();
        c.put_text("version", "0.1.0");
        c.put_words("u", vec![1.0, -0.0, f64::NAN, f64::INFINITY, 1e-310]);
        let b = c.to_bytes();
        let back = Checkpoint::from_bytes(&b, Path::new("x")).unwrap();
        assert_eq!(back.text("version").unwrap(), "0.1.0");
        let w = back.words("u").unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(w), bits(c.words("u").unwrap()));
        // one flipped bit anywhere fails the checksum
        for i in [0, 9, 20, b.len() - 9, b.len() - 1] {
            let mut d = b.clone();
            d[i] ^= 4;
            assert!(
                Checkpoint::from_bytes(&d, Path::new("x")).is_err(),
                "byte {i}"
            );
        }
        // a truncated file is refused
        assert!(Checkpoint::from_bytes(&b[..b.len() - 3], Path::new("x")).is_err());
        assert!(back.words("missing").is_err());
    }

    #[test]
    fn counts_are_integers() {
        assert_eq!(to_count(3.0), Some(3));
        assert_eq!(to_count(-1.0), None);
        assert_eq!(to_count(2.5), None);
        assert_eq!(to_count(f64::NAN), None);
    }
}
