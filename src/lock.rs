//! One writer per scene folder: `OUT/<scene>/.lock` records who writes there. A second
//! `pipeline` that would write there is refused; a lock whose owner is gone (a killed run)
//! is stale and taken over.
//!
//! The lock names its owner by process id, the process's start time (field 22 of
//! `/proc/PID/stat`, clock ticks after boot) and its program, so that a PID the system has
//! since given to another process is not taken for the owner:
//!
//! ```text
//! pid 48213
//! started 9183377
//! program /home/me/bubble-film/target/release/pipeline
//! command pipeline sim --scene bubble
//! ```
//!
//! The file is created exclusively (`O_EXCL`), so of two runs started together one wins.
//!
//! `mesh` and `render` with a frame range (`--frames`, `--shard`) write only the files of
//! those frames, so several of them may run at once, as a cluster's array tasks do: each
//! takes `OUT/<scene>/.lock-<stage>-<start>-<end>` instead, and is refused only by a live
//! whole-folder lock or by a live lock of the same stage whose range overlaps its own. A
//! whole-folder writer is in turn refused while any live range lock is there. Each takes
//! its own file first and looks for the others after, so of two that start together at
//! least one sees the other.

use std::io::Write;
use std::ops::Range;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

/// Held while a command writes into a scene folder; removed when dropped.
pub struct Lock {
    path: PathBuf,
}

/// A process as a lock records it.
#[derive(Debug, Clone, PartialEq)]
struct Owner {
    pid: u32,
    /// Start time in clock ticks after boot; `None` in a lock written by an older version
    /// (the PID alone).
    started: Option<u64>,
    program: Option<String>,
    command: Option<String>,
}

/// The start time of process `pid` (clock ticks after boot), `None` if there is no such
/// process.
fn start_time(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces.
    let rest = &stat[stat.rfind(')')? + 1..];
    rest.split_whitespace().nth(19)?.parse().ok()
}

/// The program that process `pid` runs, as far as it can be read.
fn program_of(pid: u32) -> Option<String> {
    match std::fs::read_link(format!("/proc/{pid}/exe")) {
        Ok(p) => Some(p.to_string_lossy().trim_end_matches(" (deleted)").to_string()),
        Err(_) => std::fs::read_to_string(format!("/proc/{pid}/comm")).ok().map(|s| s.trim().to_string()),
    }
}

impl Owner {
    fn me() -> Self {
        let pid = std::process::id();
        let command = std::iter::once("pipeline".to_string()).chain(std::env::args().skip(1)).collect::<Vec<_>>().join(" ");
        Owner { pid, started: start_time(pid), program: program_of(pid), command: Some(command) }
    }

    fn parse(text: &str) -> Option<Self> {
        let t = text.trim();
        // An older lock: the PID alone.
        if let Ok(pid) = t.parse() {
            return Some(Owner { pid, started: None, program: None, command: None });
        }
        let field = |key: &str| t.lines().find_map(|l| l.strip_prefix(key).map(|v| v.trim().to_string()));
        Some(Owner { pid: field("pid ")?.parse().ok()?, started: field("started ")?.parse().ok(), program: field("program "), command: field("command ") })
    }

    fn record(&self) -> String {
        let mut s = format!("pid {}\n", self.pid);
        if let Some(t) = self.started {
            s += &format!("started {t}\n");
        }
        for (key, v) in [("program", &self.program), ("command", &self.command)] {
            if let Some(v) = v {
                s += &format!("{key} {}\n", v.replace('\n', " "));
            }
        }
        s
    }

    fn describe(&self) -> String {
        match (&self.command, &self.program) {
            (Some(c), _) => format!("process {} (`{c}`)", self.pid),
            (None, Some(p)) => format!("process {} ({p})", self.pid),
            (None, None) => format!("process {}", self.pid),
        }
    }

    /// `None` while the recorded process still runs; else why the lock is stale.
    fn gone(&self) -> Option<String> {
        let Some(now) = start_time(self.pid) else { return Some(format!("{}, which is gone", self.describe())) };
        let running = program_of(self.pid).unwrap_or_else(|| "an unknown program".into());
        match self.started {
            Some(t) if t == now => None,
            Some(_) => Some(format!("{}, which is gone: PID {} is now another process ({running})", self.describe(), self.pid)),
            // An older lock names no start time: the owner is the same program or none.
            None if Path::new(&running).file_name().is_some_and(|n| n == "pipeline") => None,
            None => Some(format!("{}, which is gone: PID {} is now {running}, not a pipeline run", self.describe(), self.pid)),
        }
    }
}

/// The prefix of a range lock's file name.
const RANGE_PREFIX: &str = ".lock-";

/// A range lock's stage and frames, from its file name `.lock-<stage>-<start>-<end>`.
fn parse_range_lock(name: &str) -> Option<(String, Range<usize>)> {
    let rest = name.strip_prefix(RANGE_PREFIX)?;
    let mut it = rest.rsplitn(3, '-');
    let (end, start, stage) = (it.next()?.parse().ok()?, it.next()?.parse().ok()?, it.next()?);
    Some((stage.to_string(), start..end))
}

/// Whether the lock at `path` is held by a live process other than this one: its
/// description, or `None` (no lock, a stale one, or this process's own).
fn live_holder(path: &Path) -> Option<Owner> {
    let o = Owner::parse(&std::fs::read_to_string(path).ok()?)?;
    let me = Owner::me();
    (!(o.pid == me.pid && o.started == me.started) && o.gone().is_none()).then_some(o)
}

fn refused(root: &Path, path: &Path, o: &Owner) -> anyhow::Error {
    anyhow::anyhow!(
        "{} is being written by another pipeline process (PID {}{}); wait for it to finish, \
         or delete {} if no such process is running",
        root.display(),
        o.pid,
        o.command.as_ref().map_or(String::new(), |c| format!(", `{c}`")),
        path.display()
    )
}

/// The range locks under `root`: path, stage and frames.
fn range_locks(root: &Path) -> Result<Vec<(PathBuf, String, Range<usize>)>> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(root).with_context(|| format!("cannot read the output folder {}", root.display()))? {
        let p = e?.path();
        if let Some((stage, r)) = p.file_name().and_then(|n| parse_range_lock(&n.to_string_lossy())) {
            v.push((p, stage, r));
        }
    }
    Ok(v)
}

impl Lock {
    /// Takes the whole-folder lock of `root` (creating the folder), or says who holds it
    /// or a range lock there. Returns with the lock a description of the stale owner it
    /// replaced, if any.
    pub fn acquire(root: &Path) -> Result<(Self, Option<String>)> {
        let (lock, stale) = Self::take(root, root.join(".lock"))?;
        for (path, _, _) in range_locks(root)? {
            match live_holder(&path) {
                Some(o) => return Err(refused(root, &path, &o)),
                None => {
                    let _ = std::fs::remove_file(&path);
                }
            }
        }
        Ok((lock, stale))
    }

    /// Takes the lock of frames `frames` of `stage` under `root`, which other stages and
    /// other ranges of the same stage leave free.
    pub fn acquire_frames(root: &Path, stage: &str, frames: Range<usize>) -> Result<(Self, Option<String>)> {
        let name = format!("{RANGE_PREFIX}{stage}-{}-{}", frames.start, frames.end);
        let (lock, stale) = Self::take(root, root.join(&name))?;
        let whole = root.join(".lock");
        if let Some(o) = live_holder(&whole) {
            return Err(refused(root, &whole, &o));
        }
        for (path, s, r) in range_locks(root)? {
            if path != lock.path && s == stage && r.start < frames.end && frames.start < r.end {
                if let Some(o) = live_holder(&path) {
                    return Err(refused(root, &path, &o).context(format!("frames {}..{} of {stage} overlap {}..{}", frames.start, frames.end, r.start, r.end)));
                }
            }
        }
        Ok((lock, stale))
    }

    /// Creates the lock file `path` exclusively, taking over a stale one.
    fn take(root: &Path, path: PathBuf) -> Result<(Self, Option<String>)> {
        std::fs::create_dir_all(root).with_context(|| format!("cannot create the output folder {}", root.display()))?;
        let me = Owner::me();
        let mut stale = None;
        for _ in 0..3 {
            match std::fs::OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(mut f) => {
                    let written = f.write_all(me.record().as_bytes()).and_then(|_| f.sync_all());
                    if let Err(e) = written {
                        let _ = std::fs::remove_file(&path);
                        return Err(e).with_context(|| format!("cannot write the lock file {}", path.display()));
                    }
                    return Ok((Self { path }, stale));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let text = std::fs::read_to_string(&path).unwrap_or_default();
                    let why = match Owner::parse(&text) {
                        Some(o) if o.pid == me.pid && o.started == me.started => Some("this process".to_string()),
                        Some(o) => match o.gone() {
                            None => return Err(refused(root, &path, &o)),
                            why => why,
                        },
                        // Half written by a process killed while it wrote the lock.
                        None => Some("an unreadable lock".to_string()),
                    };
                    std::fs::remove_file(&path).with_context(|| format!("cannot remove the stale lock file {}", path.display()))?;
                    stale = why.filter(|w| w != "this process");
                }
                Err(e) => return Err(e).with_context(|| format!("cannot write the lock file {}", path.display())),
            }
        }
        bail!("cannot take the lock {}: other processes keep taking it", path.display())
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lock_records_and_recognises_its_owner() {
        let me = Owner::me();
        assert_eq!(Owner::parse(&me.record()), Some(me.clone()));
        assert_eq!(me.gone(), None, "this process is alive");
        let reused = Owner { started: me.started.map(|t| t + 1), ..me.clone() };
        assert!(reused.gone().unwrap().contains("another process"));
        // An old PID-only lock held by a live process that is not a pipeline run.
        let old = Owner::parse(&format!("{}\n", me.pid)).unwrap();
        assert!(old.gone().unwrap().contains("not a pipeline run"), "{:?}", old.gone());
    }

    #[test]
    fn range_locks_share_the_folder_but_not_their_frames() {
        assert_eq!(parse_range_lock(".lock-mesh-3-10"), Some(("mesh".to_string(), 3..10)));
        assert_eq!(parse_range_lock(".lock"), None);
        let d = tempfile::tempdir().unwrap();
        let root = d.path().join("scene");
        // A live process (not this one) holding frames 0..5 of mesh.
        let mut other = std::process::Command::new("sleep").arg("30").spawn().unwrap();
        std::fs::create_dir_all(&root).unwrap();
        let owner = Owner { pid: other.id(), started: start_time(other.id()), program: program_of(other.id()), command: Some("pipeline mesh --frames 0..5".into()) };
        std::fs::write(root.join(".lock-mesh-0-5"), owner.record()).unwrap();
        let disjoint = Lock::acquire_frames(&root, "mesh", 5..9);
        let other_stage = Lock::acquire_frames(&root, "render", 0..5);
        let overlap = Lock::acquire_frames(&root, "mesh", 4..6).err().map(|e| format!("{e:#}"));
        let whole = Lock::acquire(&root).err().map(|e| format!("{e:#}"));
        other.kill().unwrap();
        other.wait().unwrap();
        assert!(disjoint.is_ok() && other_stage.is_ok());
        assert!(overlap.as_deref().is_some_and(|e| e.contains("overlap 0..5") && e.contains(".lock-mesh-0-5")), "{overlap:?}");
        assert!(whole.as_deref().is_some_and(|e| e.contains("another pipeline process")), "{whole:?}");
        drop((disjoint, other_stage));
        // Its owner gone, the range lock no longer holds the folder.
        assert!(Lock::acquire(&root).is_ok());
        assert!(!root.join(".lock-mesh-0-5").exists());
    }
}
