//! Writing a job's files: each file goes to a uniquely named temporary file
//! in the target directory and is renamed into place, so a reader never sees
//! a partial file.

use super::Error;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

/// Named files to write into one directory.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct OutputSet {
    /// `(file name, contents)` in writing order.
    pub files: Vec<(String, Vec<u8>)>,
}

fn io(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

impl OutputSet {
    /// Adds a file.
    pub fn add(&mut self, name: &str, contents: impl Into<Vec<u8>>) {
        self.files.push((name.to_string(), contents.into()));
    }

    /// The file names, for messages (`{a, b, c}`).
    pub fn names(&self) -> String {
        let names: Vec<&str> = self.files.iter().map(|(n, _)| n.as_str()).collect();
        format!("{{{}}}", names.join(", "))
    }

    /// Checks, before any work, that `dir` is a directory or can be created.
    pub fn check_target(dir: &Path) -> Result<(), Error> {
        if dir.exists() && !dir.is_dir() {
            return Err(io(dir, "exists and is not a directory"));
        }
        Ok(())
    }

    /// Writes every file into `dir` (created if needed).
    pub fn write_to(&self, dir: &Path) -> Result<(), Error> {
        Self::check_target(dir)?;
        std::fs::create_dir_all(dir).map_err(|e| io(dir, format!("cannot create: {e}")))?;
        static UNIQUE: AtomicU64 = AtomicU64::new(0);
        for (name, contents) in &self.files {
            let path = dir.join(name);
            let tmp = dir.join(format!(
                ".{name}.{}.{}.tmp",
                std::process::id(),
                UNIQUE.fetch_add(1, Ordering::Relaxed)
            ));
            let written = std::fs::write(&tmp, contents)
                .map_err(|e| io(&path, format!("cannot write: {e}")))
                .and_then(|()| {
                    std::fs::rename(&tmp, &path)
                        .map_err(|e| io(&path, format!("cannot write: {e}")))
                });
            if written.is_err() {
                let _ = std::fs::remove_file(&tmp);
            }
            written?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_whole_files_and_refuses_a_file_as_target() {
        let dir = std::env::temp_dir().join(format!("arslrm-out-{}", std::process::id()));
        let mut set = OutputSet::default();
        set.add("a.txt", "alpha");
        set.add("b.txt", vec![1u8, 2, 3]);
        set.write_to(&dir).unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("a.txt")).unwrap(), "alpha");
        assert_eq!(std::fs::read(dir.join("b.txt")).unwrap(), vec![1, 2, 3]);
        let leftovers = std::fs::read_dir(&dir)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .ends_with(".tmp")
            })
            .count();
        assert_eq!(leftovers, 0);
        assert_eq!(set.names(), "{a.txt, b.txt}");
        let file = dir.join("a.txt");
        assert!(matches!(set.write_to(&file), Err(Error::Io { .. })));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
