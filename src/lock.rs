//! One writer per scene folder: `OUT/<scene>/.lock` holds the writing process's PID. A
//! second `pipeline` that would write there is refused; a lock whose process is gone (a
//! killed run) is stale and taken over.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

/// Held while a command writes into a scene folder; removed when dropped.
pub struct Lock {
    path: PathBuf,
}

fn alive(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
}

impl Lock {
    /// Takes the lock of `root` (creating the folder), or says who holds it.
    pub fn acquire(root: &Path) -> Result<(Self, Option<u32>)> {
        std::fs::create_dir_all(root).with_context(|| format!("cannot create the output folder {}", root.display()))?;
        let path = root.join(".lock");
        let me = std::process::id();
        let mut stale = None;
        if let Ok(text) = std::fs::read_to_string(&path) {
            match text.trim().parse::<u32>() {
                Ok(pid) if pid != me && alive(pid) => bail!(
                    "{} is being written by another pipeline process (PID {pid}); wait for it to finish, \
                     or delete {} if no such process is running",
                    root.display(),
                    path.display()
                ),
                Ok(pid) => stale = Some(pid),
                Err(_) => {}
            }
        }
        std::fs::write(&path, format!("{me}\n")).with_context(|| format!("cannot write the lock file {}", path.display()))?;
        Ok((Self { path }, stale.filter(|&p| p != me)))
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}
