//! Writing a job's files: each file goes to a uniquely named temporary file
//! in the target directory and is renamed into place, so a reader never sees
//! a partial file.
//!
//! Two jobs writing into one directory are serialised by an exclusive lock
//! on the directory itself (`flock` on Unix; elsewhere on a file
//! `.arslrm.lock` in it, which then stays). A set may name files it makes
//! stale (e.g. a `risk.json` of the plan a new `plan.json` replaces): they
//! are removed under the same lock. The temporaries being written are
//! registered, so that a process stopped by a second Ctrl-C or SIGTERM
//! removes them before it exits ([`OutputSet::abandon_temporaries`]).

use super::Error;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// Named files to write into one directory.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct OutputSet {
    /// `(file name, contents)` in writing order.
    pub files: Vec<(String, Vec<u8>)>,
    /// Files of the directory this set makes stale, removed when it is
    /// written: exact names, or `(prefix, suffix)` patterns.
    pub stale: Vec<(String, String)>,
}

/// The temporaries being written now, by every [`OutputSet::write_to`].
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn register(p: &Path) {
    if let Ok(mut t) = TEMPORARIES.lock() {
        t.push(p.to_path_buf());
    }
}

fn unregister(p: &Path) {
    if let Ok(mut t) = TEMPORARIES.lock() {
        t.retain(|q| q != p);
    }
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

    /// Names a file of the directory that this set makes stale: it is
    /// removed when the set is written (`suffix` empty: the exact name
    /// `prefix`; else every file `prefix…suffix`).
    pub fn replaces(&mut self, prefix: &str, suffix: &str) {
        self.stale.push((prefix.to_string(), suffix.to_string()));
    }

    /// Removes every temporary file being written now (by any set, in this
    /// process): what a process stopped in the middle of a write calls
    /// before it exits.
    pub fn abandon_temporaries() {
        if let Ok(mut t) = TEMPORARIES.lock() {
            for p in t.drain(..) {
                let _ = std::fs::remove_file(p);
            }
        }
    }

    /// The file names, for messages (`{a, b, c}`).
    pub fn names(&self) -> String {
        let names: Vec<&str> = self.files.iter().map(|(n, _)| n.as_str()).collect();
        format!("{{{}}}", names.join(", "))
    }

    /// Checks, before any work, that `dir` is a directory or can be created:
    /// it and every ancestor that exists is a directory (`--out file/sub`
    /// is refused here, not after the job).
    pub fn check_target(dir: &Path) -> Result<(), Error> {
        for a in dir.ancestors().filter(|a| !a.as_os_str().is_empty()) {
            match std::fs::metadata(a) {
                Ok(m) if m.is_dir() => return Ok(()),
                Ok(_) if a == dir => return Err(io(dir, "exists and is not a directory")),
                Ok(_) => {
                    return Err(io(
                        dir,
                        format!("cannot be created: {} is not a directory", a.display()),
                    ))
                }
                Err(_) => continue,
            }
        }
        Ok(())
    }

    /// Writes every file into `dir` (created if needed), as a set: first
    /// every file to its own temporary name (a failure, e.g. a full disk,
    /// removes them all and leaves the old set untouched), then every rename
    /// under an exclusive lock on `dir` (`flock` on Unix), together with the
    /// removal of what the set makes stale, so that two jobs writing into one
    /// directory leave one whole set, never a mix.
    pub fn write_to(&self, dir: &Path) -> Result<(), Error> {
        Self::check_target(dir)?;
        std::fs::create_dir_all(dir).map_err(|e| io(dir, format!("cannot create: {e}")))?;
        static UNIQUE: AtomicU64 = AtomicU64::new(0);
        let mut temps: Vec<(PathBuf, PathBuf)> = Vec::new();
        let clean = |temps: &[(PathBuf, PathBuf)]| {
            for (tmp, _) in temps {
                let _ = std::fs::remove_file(tmp);
                unregister(tmp);
            }
        };
        for (name, contents) in &self.files {
            let path = dir.join(name);
            if path.is_dir() {
                clean(&temps);
                return Err(io(&path, "is a directory, not a file"));
            }
            let tmp = dir.join(format!(
                ".{name}.{}.{}.tmp",
                std::process::id(),
                UNIQUE.fetch_add(1, Ordering::Relaxed)
            ));
            temps.push((tmp.clone(), path.clone()));
            register(&tmp);
            if let Err(e) = std::fs::write(&tmp, contents) {
                clean(&temps);
                return Err(io(&path, format!("cannot write: {e}")));
            }
        }
        let lock = lock_dir(dir).inspect_err(|_| clean(&temps))?;
        for (i, (tmp, path)) in temps.iter().enumerate() {
            if let Err(e) = std::fs::rename(tmp, path) {
                clean(&temps[i..]);
                return Err(io(path, format!("cannot write: {e}")));
            }
            unregister(tmp);
        }
        self.remove_stale(dir);
        drop(lock);
        Ok(())
    }

    /// Removes the files of `dir` this set makes stale (best effort: one
    /// that cannot be removed stays).
    fn remove_stale(&self, dir: &Path) {
        if self.stale.is_empty() {
            return;
        }
        let ours = |n: &str| self.files.iter().any(|(f, _)| f == n);
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let stale = self.stale.iter().any(|(p, s)| {
                if s.is_empty() {
                    name == *p
                } else {
                    name.len() >= p.len() + s.len()
                        && name.starts_with(p.as_str())
                        && name.ends_with(s.as_str())
                }
            });
            if stale && !ours(&name) && e.file_type().is_ok_and(|t| t.is_file()) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// An exclusive lock on `dir`, held while the value lives: `flock` on the
/// directory itself on Unix (nothing is left behind); elsewhere on the file
/// `dir/.arslrm.lock`.
fn lock_dir(dir: &Path) -> Result<std::fs::File, Error> {
    #[cfg(unix)]
    let f = std::fs::File::open(dir);
    #[cfg(not(unix))]
    let f = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(dir.join(".arslrm.lock"));
    f.and_then(|f| f.lock().map(|()| f))
        .map_err(|e| io(dir, format!("cannot lock: {e}")))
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
        assert_eq!(tmp_files(&dir), 0);
        assert_eq!(set.names(), "{a.txt, b.txt}");
        let file = dir.join("a.txt");
        assert!(matches!(set.write_to(&file), Err(Error::Io { .. })));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn tmp_files(dir: &Path) -> usize {
        std::fs::read_dir(dir)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .ends_with(".tmp")
            })
            .count()
    }

    #[test]
    fn a_set_removes_what_it_makes_stale_and_leaves_no_lock_file() {
        let dir = std::env::temp_dir().join(format!("arslrm-out-stale-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for f in [
            "risk.json",
            "risk.csv",
            "flight-replay.csv",
            "flight-replay-in-x.csv",
            "keep.txt",
            "flight.csv",
        ] {
            std::fs::write(dir.join(f), "old").unwrap();
        }
        let mut set = OutputSet::default();
        set.add("plan.json", "new");
        set.add("flight.csv", "new");
        set.replaces("risk.json", "");
        set.replaces("risk.csv", "");
        set.replaces("flight-replay", ".csv");
        set.replaces("flight.csv", "");
        set.write_to(&dir).unwrap();
        let mut left: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        // Its own flight.csv stays (written now); the stale ones went.
        let lock: &[&str] = if cfg!(unix) { &[] } else { &[".arslrm.lock"] };
        let mut want: Vec<String> = ["flight.csv", "keep.txt", "plan.json"]
            .iter()
            .chain(lock)
            .map(|s| s.to_string())
            .collect();
        want.sort();
        assert_eq!(left, want);
        assert_eq!(
            std::fs::read_to_string(dir.join("flight.csv")).unwrap(),
            "new"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn abandoned_temporaries_are_removed() {
        let dir = std::env::temp_dir().join(format!("arslrm-out-abandon-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let tmp = dir.join(".plan.json.1.0.tmp");
        std::fs::write(&tmp, "half a file").unwrap();
        register(&tmp);
        OutputSet::abandon_temporaries();
        assert!(!tmp.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_set_that_cannot_be_written_leaves_the_old_set_whole() {
        let dir = std::env::temp_dir().join(format!("arslrm-out-fail-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut old = OutputSet::default();
        old.add("plan.json", "old plan");
        old.add("plan.svg", "old svg");
        old.write_to(&dir).unwrap();
        // The second file's place is taken by a directory: nothing is replaced.
        std::fs::remove_file(dir.join("plan.svg")).unwrap();
        std::fs::create_dir(dir.join("plan.svg")).unwrap();
        let mut new = OutputSet::default();
        new.add("plan.json", "new plan");
        new.add("plan.svg", "new svg");
        assert!(matches!(new.write_to(&dir), Err(Error::Io { .. })));
        assert_eq!(
            std::fs::read_to_string(dir.join("plan.json")).unwrap(),
            "old plan"
        );
        assert_eq!(tmp_files(&dir), 0, "no leftover temporary file");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn concurrent_writers_leave_one_whole_set() {
        let dir = std::env::temp_dir().join(format!("arslrm-out-conc-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let set = |tag: &str| {
            let mut s = OutputSet::default();
            for f in ["plan.json", "flight.csv", "plan.svg"] {
                s.add(f, format!("{tag} {f} ").repeat(2000));
            }
            s
        };
        for round in 0..20 {
            std::thread::scope(|sc| {
                for tag in ["A", "B", "C"] {
                    let s = set(tag);
                    let d = &dir;
                    sc.spawn(move || s.write_to(d).unwrap());
                }
            });
            let tags: Vec<String> = ["plan.json", "flight.csv", "plan.svg"]
                .iter()
                .map(|f| std::fs::read_to_string(dir.join(f)).unwrap()[..1].to_string())
                .collect();
            assert!(
                tags.iter().all(|t| *t == tags[0]),
                "round {round}: a mixed set {tags:?}"
            );
        }
        assert_eq!(tmp_files(&dir), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
