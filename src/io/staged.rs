//! An output directory written all at once: a command writes its files into a staging directory
//! next to the target and [`StagedDir::commit`] moves them in when every file is written. A command
//! that fails half-way (a bad input found late, a full disk) leaves no partial output: dropping the
//! stage without a commit removes it and every directory it had to create.
//!
//! When the target does not exist the whole stage is renamed onto it (one `rename(2)`); otherwise each
//! file is renamed over its namesake in the target (each file is then either old or new, never torn).
//! The stage is `.{target name}.{process id}.stage` in the target's parent directory, on the same file
//! system as the target.

use std::io;
use std::path::{Path, PathBuf};

/// A staging directory for the files of `target` (see the module docs).
#[derive(Debug)]
pub struct StagedDir {
    target: PathBuf,
    stage: PathBuf,
    /// Ancestors of the target created for the stage, innermost first (removed on drop).
    created: Vec<PathBuf>,
    committed: bool,
}

impl StagedDir {
    /// Creates the stage of `target`. Fails when `target` exists and is not a directory, or its parent
    /// cannot be created.
    pub fn new(target: &Path) -> io::Result<Self> {
        if target.exists() && !target.is_dir() {
            return Err(io::Error::new(
                io::ErrorKind::AlreadyExists,
                format!("{}: exists and is not a directory", target.display()),
            ));
        }
        let name = target.file_name().ok_or_else(|| {
            io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("{}: not a directory name", target.display()),
            )
        })?;
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let mut created = Vec::new();
        let mut p = parent.as_path();
        while !p.exists() {
            created.push(p.to_path_buf());
            match p.parent() {
                Some(q) if !q.as_os_str().is_empty() => p = q,
                _ => break,
            }
        }
        let cleanup = |created: &[PathBuf]| {
            for d in created {
                let _ = std::fs::remove_dir(d);
            }
        };
        if let Err(e) = std::fs::create_dir_all(&parent) {
            cleanup(&created);
            return Err(e);
        }
        let stage = parent.join(format!(
            ".{}.{}.stage",
            name.to_string_lossy(),
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&stage);
        if let Err(e) = std::fs::create_dir(&stage) {
            cleanup(&created);
            return Err(e);
        }
        Ok(Self {
            target: target.to_path_buf(),
            stage,
            created,
            committed: false,
        })
    }

    /// The directory to write the files into.
    pub fn path(&self) -> &Path {
        &self.stage
    }

    /// The final directory.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Moves the staged files into the target.
    pub fn commit(mut self) -> io::Result<()> {
        if !self.target.exists() {
            std::fs::rename(&self.stage, &self.target)?;
        } else {
            for e in std::fs::read_dir(&self.stage)? {
                let e = e?;
                std::fs::rename(e.path(), self.target.join(e.file_name()))?;
            }
            std::fs::remove_dir(&self.stage)?;
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.stage);
            for d in &self.created {
                let _ = std::fs::remove_dir(d);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_uncommitted_stage_leaves_nothing_and_a_commit_moves_everything() {
        let base = std::env::temp_dir().join(format!("ldpm-staged-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        let target = base.join("a/b/out");
        {
            let s = StagedDir::new(&target).unwrap();
            std::fs::write(s.path().join("x.txt"), "x").unwrap();
        }
        assert!(!base.exists(), "the created parents are removed too");
        let s = StagedDir::new(&target).unwrap();
        std::fs::write(s.path().join("x.txt"), "x").unwrap();
        s.commit().unwrap();
        assert_eq!(std::fs::read_to_string(target.join("x.txt")).unwrap(), "x");
        // Into an existing directory: files replaced one by one, others kept.
        std::fs::write(target.join("keep.txt"), "k").unwrap();
        let s = StagedDir::new(&target).unwrap();
        std::fs::write(s.path().join("x.txt"), "y").unwrap();
        s.commit().unwrap();
        assert_eq!(std::fs::read_to_string(target.join("x.txt")).unwrap(), "y");
        assert!(target.join("keep.txt").exists());
        let names: Vec<_> = std::fs::read_dir(target.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "no stage left: {names:?}");
        std::fs::write(base.join("file"), "").unwrap();
        assert!(StagedDir::new(&base.join("file")).is_err());
        let _ = std::fs::remove_dir_all(&base);
    }
}
