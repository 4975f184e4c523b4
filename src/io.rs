//! File output: atomic single writes, all-or-nothing output sets, and the one rule for figure names.
//!
//! Every command stages all its output files in one [`OutputSet`]: each file is written to a
//! temporary beside its target, and only when every one of them was written are they renamed into
//! place ([`OutputSet::commit`]); a set dropped before that removes its temporaries, so a command
//! that fails part-way leaves no partial outputs behind. Targets that exist and are not regular
//! files (device nodes, FIFOs, `/dev/stdout`) are never replaced: their bytes are kept in memory
//! and written straight into them on commit. Text meant for stdout (`-` or no path) is printed on
//! commit, after the files.
//!
//! "All or nothing" is about the command: a reader, or a command that fails part-way, sees the old
//! file or the whole new one. The files are not forced to the disk (no `fsync`): the kernel writes
//! them back as it does any program's files. An fsync cost 4.2 ms a file on the 2-core development
//! machine (ext4 on a virtual disk), a third of a whole `optimize` run; without it a power loss
//! within the kernel's write-back interval can lose a file written just before.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Writes `bytes` to `path` atomically: a reader sees the old file or the whole new one, never a part.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = temp_path(path);
    let result = (|| {
        std::fs::File::create(&tmp)?.write_all(bytes)?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// A temporary path in the same directory as `path` (same file system, so rename is atomic).
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = format!(".{name}.{}.tmp", std::process::id());
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.join(tmp),
        _ => PathBuf::from(tmp),
    }
}

/// Why an output could not be staged or committed.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A file could not be written.
    #[error("cannot write {}", path.display())]
    Io {
        /// The target path.
        path: PathBuf,
        /// Underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A figure could not be drawn.
    #[error("cannot draw {}", path.display())]
    Draw {
        /// The target path.
        path: PathBuf,
        /// What the drawing code said.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A figure name breaks the figure-name rule.
    #[error("{}: unsupported figure format (the name must end in .svg or .png, or have no extension to write both)", path.display())]
    FigureName {
        /// The name as given.
        path: PathBuf,
    },
}

/// True for `-`, which means stdout.
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// True when `path` exists and is not a regular file (a device node, FIFO, socket, ...).
pub fn is_special(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

/// Checks that a file can be written at `path` before anything is staged for it: its parent exists
/// and is a directory, and `path` itself is not a directory (nor names one with a trailing `/`).
pub fn check_writable(path: &Path) -> Result<(), OutputError> {
    let fail = |source: std::io::Error| OutputError::Io {
        path: path.to_path_buf(),
        source,
    };
    let kind = |k: std::io::ErrorKind| fail(std::io::Error::from(k));
    let trailing_slash = path
        .as_os_str()
        .to_string_lossy()
        .ends_with(std::path::MAIN_SEPARATOR);
    if trailing_slash || std::fs::metadata(path).is_ok_and(|m| m.is_dir()) {
        return Err(kind(std::io::ErrorKind::IsADirectory));
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    match std::fs::metadata(parent) {
        Err(e) => Err(fail(e)),
        Ok(m) if !m.is_dir() => Err(kind(std::io::ErrorKind::NotADirectory)),
        Ok(_) => Ok(()),
    }
}

/// One staged output: a temporary to rename, or bytes to write straight into a special file.
#[derive(Debug)]
enum Staged {
    Temp { temp: PathBuf, target: PathBuf },
    Direct { target: PathBuf, bytes: Vec<u8> },
}

/// The outputs of one command, written all or nothing (see the module docs).
#[derive(Debug, Default)]
pub struct OutputSet {
    staged: Vec<Staged>,
    stdout: Vec<u8>,
}

impl OutputSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// A fresh temporary beside `target` whose name ends like the target's (`.png` stays `.png`).
    fn temp_for(target: &Path) -> PathBuf {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let k = COUNTER.fetch_add(1, Ordering::Relaxed);
        let base = temp_path(target);
        let ext = target.extension().map(|e| e.to_string_lossy().into_owned());
        let mut s = base.into_os_string();
        s.push(format!(".{k}"));
        if let Some(e) = ext {
            s.push(format!(".{e}"));
        }
        PathBuf::from(s)
    }

    /// Stages `bytes` for `path`; `-` stages them for stdout.
    pub fn file(&mut self, path: &Path, bytes: impl Into<Vec<u8>>) -> Result<(), OutputError> {
        let bytes = bytes.into();
        if is_stdout(path) {
            self.stdout.extend_from_slice(&bytes);
            return Ok(());
        }
        if is_special(path) {
            self.staged.push(Staged::Direct {
                target: path.to_path_buf(),
                bytes,
            });
            return Ok(());
        }
        check_writable(path)?;
        let temp = Self::temp_for(path);
        self.staged.push(Staged::Temp {
            temp: temp.clone(),
            target: path.to_path_buf(),
        });
        let io = |source| OutputError::Io {
            path: path.to_path_buf(),
            source,
        };
        let mut f = std::fs::File::create(&temp).map_err(io)?;
        f.write_all(&bytes).map_err(io)
    }

    /// Stages `text` for `path`, or for stdout when `path` is None or `-`.
    pub fn text(&mut self, path: Option<&Path>, text: &str) -> Result<(), OutputError> {
        match path {
            Some(p) => self.file(p, text.as_bytes()),
            None => {
                self.stdout.extend_from_slice(text.as_bytes());
                Ok(())
            }
        }
    }

    /// Stages a figure: `draw` writes it to the path it is given (a temporary with the target's
    /// extension, so the format follows the target's name).
    pub fn figure<E>(
        &mut self,
        path: &Path,
        draw: impl FnOnce(&Path) -> Result<(), E>,
    ) -> Result<(), OutputError>
    where
        E: std::error::Error + Send + Sync + 'static,
    {
        let drawn = |temp: &Path| {
            draw(temp).map_err(|e| OutputError::Draw {
                path: path.to_path_buf(),
                source: Box::new(e),
            })
        };
        if !is_special(path) {
            check_writable(path)?;
            let temp = Self::temp_for(path);
            self.staged.push(Staged::Temp {
                temp: temp.clone(),
                target: path.to_path_buf(),
            });
            return drawn(&temp);
        }
        let name = path.file_name().unwrap_or_default();
        let temp = Self::temp_for(&std::env::temp_dir().join(name));
        let result = drawn(&temp).and_then(|()| {
            std::fs::read(&temp).map_err(|source| OutputError::Io {
                path: path.to_path_buf(),
                source,
            })
        });
        let _ = std::fs::remove_file(&temp);
        self.file(path, result?)
    }

    /// Every target path staged so far, in order (stdout not included).
    pub fn targets(&self) -> Vec<PathBuf> {
        self.staged
            .iter()
            .map(|s| match s {
                Staged::Temp { target, .. } | Staged::Direct { target, .. } => target.clone(),
            })
            .collect()
    }

    /// Moves every staged file into place, then prints the stdout text; every target is checked
    /// writable again before the first is moved, so a target that became a directory since it was
    /// staged stops the commit with nothing moved.
    pub fn commit(mut self) -> Result<(), OutputError> {
        for s in &self.staged {
            if let Staged::Temp { target, .. } = s {
                check_writable(target)?;
            }
        }
        for s in std::mem::take(&mut self.staged) {
            match s {
                Staged::Temp { temp, target } => {
                    std::fs::rename(&temp, &target).map_err(|source| {
                        let _ = std::fs::remove_file(&temp);
                        OutputError::Io {
                            path: target.clone(),
                            source,
                        }
                    })?
                }
                Staged::Direct { target, bytes } => std::fs::OpenOptions::new()
                    .write(true)
                    .open(&target)
                    .and_then(|mut f| f.write_all(&bytes).and_then(|()| f.flush()))
                    .map_err(|source| OutputError::Io {
                        path: target.clone(),
                        source,
                    })?,
            }
        }
        let io = |source| OutputError::Io {
            path: PathBuf::from("stdout"),
            source,
        };
        if !self.stdout.is_empty() {
            let mut out = std::io::stdout().lock();
            out.write_all(&self.stdout).map_err(io)?;
            out.flush().map_err(io)?;
        }
        Ok(())
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        for s in &self.staged {
            if let Staged::Temp { temp, .. } = s {
                let _ = std::fs::remove_file(temp);
            }
        }
    }
}

/// A figure name under the one rule every command follows: `FILE.svg` or `FILE.png` (any case)
/// names that file; a `PREFIX` without an extension names `PREFIX.png` and `PREFIX.svg`; any
/// other extension (`.jpg`, ...) is rejected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FigureName {
    /// The path without its extension.
    base: PathBuf,
    /// The extensions to write, as given (e.g. `["PNG"]`) or `["png", "svg"]` for a prefix.
    extensions: Vec<String>,
}

impl FigureName {
    /// Applies the figure-name rule to `path`.
    pub fn parse(path: &Path) -> Result<Self, OutputError> {
        let bad = || OutputError::FigureName {
            path: path.to_path_buf(),
        };
        if path.file_name().is_none() {
            return Err(bad());
        }
        match path.extension().map(|e| e.to_string_lossy().into_owned()) {
            None => Ok(Self {
                base: path.to_path_buf(),
                extensions: vec!["png".into(), "svg".into()],
            }),
            Some(e) if matches!(e.to_ascii_lowercase().as_str(), "png" | "svg") => Ok(Self {
                base: path.with_extension(""),
                extensions: vec![e],
            }),
            Some(_) => Err(bad()),
        }
    }

    /// The files this name writes.
    pub fn targets(&self) -> Vec<PathBuf> {
        self.extensions
            .iter()
            .map(|e| {
                let mut s = self.base.clone().into_os_string();
                s.push(format!(".{e}"));
                PathBuf::from(s)
            })
            .collect()
    }

    /// The companion figure `BASE-SUFFIX` with the same extensions (e.g. `p-energy.svg`).
    pub fn with_suffix(&self, suffix: &str) -> Self {
        let mut s = self.base.clone().into_os_string();
        s.push(format!("-{suffix}"));
        Self {
            base: PathBuf::from(s),
            extensions: self.extensions.clone(),
        }
    }

    /// Stages the figure `draw` makes into every target of this name.
    pub fn stage<E>(
        &self,
        set: &mut OutputSet,
        mut draw: impl FnMut(&Path) -> Result<(), E>,
    ) -> Result<(), OutputError>
    where
        E: std::error::Error + Send + Sync + 'static,
    {
        for t in self.targets() {
            set.figure(&t, &mut draw)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_dir(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("omniform-io-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let dir = test_dir("atomic");
        let p = dir.join("out.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert!(!temp_path(&p).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_set_leaves_nothing_and_a_committed_one_everything() {
        let dir = test_dir("set");
        let (a, b) = (dir.join("a.txt"), dir.join("missing/b.txt"));
        let mut set = OutputSet::new();
        set.file(&a, "a").unwrap();
        let e = set.file(&b, "b").unwrap_err().to_string();
        assert!(e.contains("b.txt"), "{e}");
        drop(set);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        let mut set = OutputSet::new();
        set.file(&a, "a").unwrap();
        set.figure(&dir.join("f.svg"), |p| std::fs::write(p, "<svg/>"))
            .unwrap();
        assert_eq!(set.targets(), vec![a.clone(), dir.join("f.svg")]);
        set.commit().unwrap();
        assert_eq!(std::fs::read(&a).unwrap(), b"a");
        assert_eq!(std::fs::read(dir.join("f.svg")).unwrap(), b"<svg/>");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unwritable_targets_are_refused_before_anything_is_staged() {
        let dir = test_dir("unwritable");
        let file = dir.join("plain.txt");
        std::fs::write(&file, "x").unwrap();
        let cases = [
            (dir.clone(), "directory"),
            (
                PathBuf::from(format!("{}/", dir.join("new").display())),
                "directory",
            ),
            (dir.join("missing/f.svg"), "No such file"),
            (file.join("f.svg"), "directory"),
        ];
        for (target, why) in cases {
            let e = check_writable(&target).unwrap_err();
            let text = format!("{e}: {}", std::error::Error::source(&e).unwrap());
            assert!(text.contains(&target.display().to_string()), "{text}");
            assert!(text.contains(why), "{text}");
            let mut set = OutputSet::new();
            let drew = std::cell::Cell::new(false);
            let r = set.figure(&target, |p| {
                drew.set(true);
                std::fs::write(p, "<svg/>")
            });
            assert!(r.is_err() && !drew.get(), "{}", target.display());
            assert!(set.file(&target, "x").is_err());
        }
        assert!(check_writable(&dir.join("new.json")).is_ok());
        // A figure staged first, then a result whose target is a directory: nothing is left.
        let mut set = OutputSet::new();
        set.figure(&dir.join("opt.svg"), |p| std::fs::write(p, "<svg/>"))
            .unwrap();
        assert!(set.file(&dir, "{}").is_err());
        drop(set);
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(names.len(), 1, "{names:?}");
        // A target that turns into a directory after staging stops the commit before any rename.
        let (a, b) = (dir.join("a.svg"), dir.join("b.json"));
        let mut set = OutputSet::new();
        set.figure(&a, |p| std::fs::write(p, "<svg/>")).unwrap();
        set.file(&b, "{}").unwrap();
        std::fs::create_dir(&b).unwrap();
        assert!(set.commit().is_err());
        assert!(!a.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn special_files_are_written_not_replaced() {
        let null = Path::new("/dev/null");
        assert!(is_special(null));
        let mut set = OutputSet::new();
        set.file(null, "x").unwrap();
        set.figure(null, |p| std::fs::write(p, "<svg/>")).unwrap();
        set.commit().unwrap();
        assert!(is_special(null));
    }

    #[test]
    fn figure_names_follow_one_rule() {
        let t = |s: &str| FigureName::parse(Path::new(s)).map(|f| f.targets());
        assert_eq!(t("a/b.PNG").unwrap(), vec![PathBuf::from("a/b.PNG")]);
        assert_eq!(
            t("out/run1").unwrap(),
            vec![PathBuf::from("out/run1.png"), PathBuf::from("out/run1.svg")]
        );
        for bad in ["s.jpg", "run.v2", "x.gif"] {
            let e = t(bad).unwrap_err().to_string();
            assert!(e.contains(bad) && e.contains(".svg or .png"), "{e}");
        }
        let f = FigureName::parse(Path::new("d/p.svg")).unwrap();
        assert_eq!(
            f.with_suffix("energy").targets(),
            vec![PathBuf::from("d/p-energy.svg")]
        );
    }
}
