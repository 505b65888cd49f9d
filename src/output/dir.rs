//! Output directories: the one place mauv decides where it may write.
//!
//! The promise (README, "What a run writes"): mauv writes only into a
//! directory that is new, empty, or one it wrote itself; there it replaces
//! or removes only files it wrote. Two rules make it hold:
//!
//! - Every directory mauv writes has a ledger, `.mauv-output`, listing what
//!   mauv put there (one relative path a line, directories ending in `/`).
//!   A name is added to the ledger *before* its file is created, so even an
//!   interrupted write is known. A non-empty directory without a ledger is
//!   not mauv's: [`OutDir::open`] refuses it (bad input, exit 2). So does a
//!   directory of the other kind (a sweep's for a run, or the reverse).
//! - While a command writes into a directory it holds `.mauv-lock`
//!   (created exclusively, holding its process id): a second command on
//!   the same directory is refused instead of racing on the same temporary
//!   names. A lock whose process is gone (checked in `/proc`) is taken
//!   over.
//!
//! Every writer of files in an output directory takes an [`OutDir`] and
//! names its file with [`OutDir::file`] or [`OutDir::write`]; nothing else
//! creates files there. A new output (another file of a run, a viewer page)
//! does the same and is then covered by both rules without further work.

use std::collections::BTreeSet;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use super::{atomic_write, temp_path};
use crate::Error;

/// The ledger's file name.
const LEDGER: &str = ".mauv-output";
/// The lock's file name.
const LOCK: &str = ".mauv-lock";
const HEADER: &str = "mauv output directory, version 1: the files mauv wrote here";

/// What a directory holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DirKind {
    /// The outputs of one `mauv run` of a scenario.
    Run,
    /// A sweep (or the merge of its shards).
    Sweep,
}

impl DirKind {
    fn name(self) -> &'static str {
        match self {
            DirKind::Run => "run",
            DirKind::Sweep => "sweep",
        }
    }

    fn parse(s: &str) -> Option<DirKind> {
        match s {
            "run" => Some(DirKind::Run),
            "sweep" => Some(DirKind::Sweep),
            _ => None,
        }
    }
}

/// What to do with mauv's earlier files in the directory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reuse {
    /// Remove them first (a run, a sweep with `--restart`, a merge).
    Replace,
    /// Keep them (a sweep resuming).
    Keep,
}

struct Ledger {
    file: fs::File,
    names: BTreeSet<String>,
}

struct Shared {
    root: PathBuf,
    ledger: Mutex<Ledger>,
}

impl Drop for Shared {
    fn drop(&mut self) {
        let _ = fs::remove_file(self.root.join(LOCK));
    }
}

/// An output directory (or a subdirectory of one) open for writing, with
/// its lock held until the last handle is dropped.
#[derive(Clone)]
pub struct OutDir {
    shared: Arc<Shared>,
    /// Relative path of this (sub)directory inside the root, `""` or
    /// ending in `/`.
    prefix: String,
}

fn input(path: &Path, msg: impl std::fmt::Display) -> Error {
    Error::Input(format!("{}: {msg}", path.display()))
}

/// A ledger entry must stay inside the directory: plain components only.
fn plain_relative(name: &str) -> bool {
    let n = name.strip_suffix('/').unwrap_or(name);
    !n.is_empty() && n.split('/').all(|c| !c.is_empty() && c != "." && c != ".." && !c.contains('\\'))
}

/// `(kind, names)` of the ledger in `root`, if it has one.
fn read_ledger(root: &Path) -> Result<Option<(DirKind, BTreeSet<String>)>, Error> {
    let path = root.join(LEDGER);
    if fs::symlink_metadata(&path).is_err() {
        return Ok(None);
    }
    let text = crate::scenario::read_input_text(&path)?;
    let mut lines = text.lines();
    let not_mauv = || input(&path, "not a mauv ledger; mauv does not write into this directory");
    if lines.next() != Some(HEADER) {
        return Err(not_mauv());
    }
    let kind = lines.next().and_then(|l| l.strip_prefix("kind ")).and_then(DirKind::parse).ok_or_else(not_mauv)?;
    let mut names = BTreeSet::new();
    for l in lines.filter(|l| !l.is_empty()) {
        if !plain_relative(l) {
            return Err(input(&path, format!("lists `{l}`, a path outside the directory; not a mauv ledger")));
        }
        names.insert(l.to_string());
    }
    Ok(Some((kind, names)))
}

fn process_alive(pid: u32) -> bool {
    let proc = Path::new("/proc");
    // Without /proc there is no portable check: assume it runs.
    !proc.join("self").exists() || proc.join(pid.to_string()).exists()
}

fn take_lock(root: &Path) -> Result<(), Error> {
    let path = root.join(LOCK);
    for attempt in 0..2 {
        match fs::OpenOptions::new().write(true).create_new(true).open(&path) {
            Ok(mut f) => {
                writeln!(f, "{}", std::process::id()).map_err(|e| input(&path, e))?;
                return Ok(());
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let pid = fs::read_to_string(&path).ok().and_then(|s| s.trim().parse::<u32>().ok());
                if attempt == 0 && pid.is_some_and(|p| !process_alive(p)) {
                    let _ = fs::remove_file(&path);
                    continue;
                }
                let who = pid.map_or("another mauv".to_string(), |p| format!("another mauv (process {p})"));
                return Err(input(
                    root,
                    format!(
                        "in use by {who}; wait for it to finish, or remove {} if no mauv is running",
                        path.display()
                    ),
                ));
            }
            Err(e) => return Err(input(root, format!("cannot lock the output directory: {e}"))),
        }
    }
    Err(input(root, "cannot lock the output directory"))
}

fn ledger_text(kind: DirKind, names: &BTreeSet<String>) -> String {
    let mut s = format!("{HEADER}\nkind {}\n", kind.name());
    for n in names {
        s.push_str(n);
        s.push('\n');
    }
    s
}

fn open_append(path: &Path) -> Result<fs::File, Error> {
    fs::OpenOptions::new().append(true).open(path).map_err(|e| Error::io(format!("opening {}", path.display()), e))
}

impl OutDir {
    /// Open `root` for writing outputs of `kind`: create it if it does not
    /// exist; refuse (bad input) a path that is not a directory, a
    /// non-empty directory mauv did not write, one of the other kind, or
    /// one another mauv is writing. With [`Reuse::Replace`] mauv's earlier
    /// files there are removed first.
    pub fn open(root: &Path, kind: DirKind, reuse: Reuse) -> Result<OutDir, Error> {
        match fs::metadata(root) {
            Ok(m) if !m.is_dir() => return Err(input(root, "exists and is not a directory")),
            Ok(_) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                fs::create_dir_all(root)
                    .map_err(|e| input(root, format!("cannot create the output directory: {e}")))?;
            }
            Err(e) => return Err(input(root, e)),
        }
        let existing = read_ledger(root)?;
        match &existing {
            None => {
                let mut entries = fs::read_dir(root).map_err(|e| input(root, e))?;
                // (A lock left by a mauv that died before its ledger was
                // written does not count.)
                if entries.any(|e| e.map_or(true, |e| e.file_name() != LOCK)) {
                    return Err(input(
                        root,
                        "not empty and not written by mauv (it has no .mauv-output); mauv writes only into a new \
                         or empty directory or one it wrote itself: choose another output directory",
                    ));
                }
            }
            Some((k, _)) if *k != kind => {
                return Err(input(
                    root,
                    format!(
                        "holds the outputs of a mauv {}, not of a {}: choose another output directory",
                        k.name(),
                        kind.name()
                    ),
                ));
            }
            Some(_) => {}
        }
        take_lock(root)?;
        let ledger_path = root.join(LEDGER);
        let names = existing.map(|(_, n)| n).unwrap_or_default();
        let opened = (|| {
            atomic_write(&ledger_path, ledger_text(kind, &names).as_bytes())?;
            open_append(&ledger_path)
        })();
        let file = match opened {
            Ok(f) => f,
            Err(e) => {
                let _ = fs::remove_file(root.join(LOCK));
                return Err(e);
            }
        };
        let dir = OutDir {
            shared: Arc::new(Shared { root: root.to_path_buf(), ledger: Mutex::new(Ledger { file, names }) }),
            prefix: String::new(),
        };
        if reuse == Reuse::Replace {
            dir.clear(kind)?;
        }
        Ok(dir)
    }

    /// The directory's path.
    pub fn path(&self) -> PathBuf {
        self.shared.root.join(self.prefix.trim_end_matches('/'))
    }

    /// Remove every file mauv wrote (and their temporary names), then the
    /// directories it made that are now empty; the ledger is rewritten.
    fn clear(&self, kind: DirKind) -> Result<(), Error> {
        let root = &self.shared.root;
        let mut led = self.shared.ledger.lock().expect("ledger lock");
        let (dirs, files): (Vec<String>, Vec<String>) = led.names.iter().cloned().partition(|n| n.ends_with('/'));
        for f in &files {
            let p = root.join(f);
            for q in [p.clone(), temp_path(&p)] {
                match fs::symlink_metadata(&q) {
                    Ok(m) if !m.is_dir() => {
                        fs::remove_file(&q).map_err(|e| Error::io(format!("removing {}", q.display()), e))?;
                    }
                    _ => {}
                }
            }
        }
        let mut dirs = dirs;
        dirs.sort_by_key(|d| std::cmp::Reverse(d.matches('/').count()));
        let mut kept = BTreeSet::new();
        for d in dirs {
            // A directory with files of the user's stays (and stays ours).
            if fs::remove_dir(root.join(&d)).is_err() && root.join(&d).is_dir() {
                kept.insert(d);
            }
        }
        let ledger_path = root.join(LEDGER);
        atomic_write(&ledger_path, ledger_text(kind, &kept).as_bytes())?;
        led.file = open_append(&ledger_path)?;
        led.names = kept;
        Ok(())
    }

    fn record(&self, rel: &str) -> Result<(), Error> {
        let mut led = self.shared.ledger.lock().expect("ledger lock");
        if led.names.contains(rel) {
            return Ok(());
        }
        let full = self.shared.root.join(rel.trim_end_matches('/'));
        if fs::symlink_metadata(&full).is_ok() && !rel.ends_with('/') {
            return Err(input(&full, "exists and was not written by mauv; mauv does not replace it"));
        }
        writeln!(led.file, "{rel}")
            .and_then(|_| led.file.flush())
            .map_err(|e| Error::io(format!("recording {} in {}", rel, self.shared.root.join(LEDGER).display()), e))?;
        led.names.insert(rel.to_string());
        Ok(())
    }

    /// Is `name` (in this directory) a file mauv wrote?
    pub fn owns(&self, name: &str) -> bool {
        let rel = format!("{}{name}", self.prefix);
        self.shared.ledger.lock().expect("ledger lock").names.contains(&rel)
    }

    /// The path of `name` in this directory, recorded as mauv's: write it
    /// there (under a temporary name first, see [`atomic_write`]). Refuses
    /// a file of that name mauv did not write.
    pub fn file(&self, name: &str) -> Result<PathBuf, Error> {
        debug_assert!(!name.contains('/') && plain_relative(name), "plain file name: {name}");
        let rel = format!("{}{name}", self.prefix);
        self.record(&rel)?;
        Ok(self.shared.root.join(rel))
    }

    /// Write `bytes` to `name` atomically.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), Error> {
        atomic_write(&self.file(name)?, bytes)
    }

    /// Remove `name` if mauv wrote it (a file that no longer applies).
    pub fn remove(&self, name: &str) -> Result<(), Error> {
        if self.owns(name) {
            let p = self.path().join(name);
            match fs::remove_file(&p) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(Error::io(format!("removing {}", p.display()), e))
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// The subdirectory `name`, created (and recorded) if needed.
    pub fn sub(&self, name: &str) -> Result<OutDir, Error> {
        let rel = format!("{}{name}/", self.prefix);
        let full = self.shared.root.join(&rel);
        self.record(&rel)?;
        match fs::symlink_metadata(&full) {
            Ok(m) if m.is_dir() => {}
            Ok(_) => return Err(input(&full, "exists and is not a directory")),
            Err(_) => fs::create_dir(&full).map_err(|e| Error::io(format!("creating {}", full.display()), e))?,
        }
        Ok(OutDir { shared: self.shared.clone(), prefix: rel })
    }
}

/// The rule of [`OutDir`] for a single output file (`mauv maneuver --out
/// FILE`): `path` must not exist, or be a regular file that starts with
/// `marker` (one mauv wrote). Anything else is refused as bad input
/// naming `what` the file is.
pub fn check_own_file(path: &Path, marker: &[u8], what: &str) -> Result<(), Error> {
    use std::io::Read;
    match fs::symlink_metadata(path) {
        Err(_) => Ok(()),
        Ok(m) if m.is_dir() => Err(input(path, format!("is a directory; expected a path for {what}"))),
        Ok(_) => {
            let meta = fs::metadata(path).map_err(|e| input(path, e))?;
            if !meta.is_file() {
                return Err(input(path, format!("is not a regular file (a device, FIFO or socket); expected {what}")));
            }
            let mut head = vec![0u8; marker.len()];
            let ok = fs::File::open(path).and_then(|mut f| f.read_exact(&mut head)).is_ok() && head == marker;
            if ok {
                Ok(())
            } else {
                Err(input(path, format!("exists and is not {what} written by mauv; mauv does not replace it")))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("mauv-outdir-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_run_replaces_only_its_own_files() {
        let d = tmp("own");
        {
            let o = OutDir::open(&d, DirKind::Run, Reuse::Replace).unwrap();
            o.write("summary.json", b"{}").unwrap();
            o.sub("compare").unwrap().write("summary.json", b"{}").unwrap();
            fs::write(d.join("notes.txt"), "mine").unwrap();
            fs::write(d.join("compare/mine.txt"), "mine").unwrap();
            // A file of the user's is not replaced.
            assert_eq!(o.write("notes.txt", b"x").unwrap_err().exit_code(), 2);
            // While it is open, a second writer is refused.
            let e = OutDir::open(&d, DirKind::Run, Reuse::Replace).err().unwrap();
            assert!(e.to_string().contains("in use"), "{e}");
        }
        assert!(!d.join(LOCK).exists());
        let o = OutDir::open(&d, DirKind::Run, Reuse::Replace).unwrap();
        assert!(!d.join("summary.json").exists());
        assert!(!d.join("compare/summary.json").exists());
        assert_eq!(fs::read_to_string(d.join("notes.txt")).unwrap(), "mine");
        assert!(d.join("compare/mine.txt").exists());
        drop(o);
        // A sweep does not go into a run's directory.
        assert_eq!(OutDir::open(&d, DirKind::Sweep, Reuse::Keep).err().unwrap().exit_code(), 2);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn foreign_and_odd_directories_are_refused() {
        let d = tmp("foreign");
        fs::create_dir_all(&d).unwrap();
        fs::write(d.join("data.csv"), "x").unwrap();
        let e = OutDir::open(&d, DirKind::Run, Reuse::Replace).err().unwrap();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("not written by mauv"), "{e}");
        assert_eq!(fs::read_dir(&d).unwrap().count(), 1, "nothing was added");
        // A tampered ledger cannot make mauv remove files elsewhere.
        fs::write(d.join(LEDGER), format!("{HEADER}\nkind run\n../victim\n")).unwrap();
        assert_eq!(OutDir::open(&d, DirKind::Run, Reuse::Replace).err().unwrap().exit_code(), 2);
        assert_eq!(OutDir::open(Path::new("/dev/null"), DirKind::Run, Reuse::Replace).err().unwrap().exit_code(), 2);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_stale_lock_is_taken_over() {
        let d = tmp("stale");
        fs::create_dir_all(&d).unwrap();
        // No process has this id (above the kernel's pid_max).
        fs::write(d.join(LOCK), "4294967294\n").unwrap();
        if Path::new("/proc/self").exists() {
            let o = OutDir::open(&d, DirKind::Sweep, Reuse::Keep).unwrap();
            drop(o);
            assert!(!d.join(LOCK).exists());
        }
        fs::remove_dir_all(&d).unwrap();
    }
}
