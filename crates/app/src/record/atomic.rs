//! Output files written atomically: a temporary file beside the target, renamed over it on
//! success and removed on failure (or by the next run, when a killed one left it); and inputs read
//! with a bound on their size.

use std::io::{self, Seek, Write};
use std::path::{Path, PathBuf};

/// The write buffer of an output file: large, so that a long recording makes few system calls (a
/// CSV row of Jansen's leg is about 2 kB).
const WRITE_BUFFER: usize = 1 << 20;

/// A file written under a temporary name beside its target and renamed over it by [`commit`]; dropped
/// without a commit, the temporary file is removed and the target is untouched.
///
/// A target that is a symbolic link is written through it (the temporary goes beside the file it
/// names, which the rename replaces; the link stays); a target that exists and is not a regular
/// file (`/dev/null`, a FIFO) is written in place, unrenamed and never removed.
///
/// The temporary name is `.STEM.nbar-PID.tmp` in the target's folder, STEM the target's name (cut,
/// with a hash of the whole name, where it would not fit the 255 bytes a name may have), so that a
/// temporary left by a killed run is recognisable: creating an atomic file removes the temporaries of
/// the same target whose process no longer runs.
///
/// A long output is handed to the disk as it is written: every `SYNC_EVERY` bytes a thread of
/// its own syncs what has been written so far, so that the sync before the rename has only the
/// rest left to wait for, and the run's computing overlaps the disk's writing. The first error of
/// those syncs is the commit's error.
///
/// [`commit`]: AtomicFile::commit
pub struct AtomicFile {
    target: PathBuf,
    temp: PathBuf,
    file: Option<io::BufWriter<std::fs::File>>,
    /// The target is not a regular file (a device such as `/dev/null`, a FIFO): it is written
    /// directly, never renamed over (which would put a plain file in a device's place).
    direct: bool,
    /// Bytes written since the last early sync was asked for.
    unsynced: u64,
    syncer: Option<Syncer>,
}

/// Bytes written between early syncs (see [`AtomicFile`]).
pub const SYNC_EVERY: u64 = 64 << 20;

/// The thread that syncs an atomic file's temporary early, on a second handle of the same file.
struct Syncer {
    ask: std::sync::mpsc::SyncSender<()>,
    thread: std::thread::JoinHandle<io::Result<()>>,
}

impl Syncer {
    /// A thread syncing `file` each time it is asked; none where threads cannot be started.
    fn start(file: &std::fs::File) -> Option<Syncer> {
        let file = file.try_clone().ok()?;
        let (ask, asked) = std::sync::mpsc::sync_channel::<()>(1);
        let thread = std::thread::Builder::new()
            .name("nbar-sync".into())
            .spawn(move || {
                for () in asked {
                    file.sync_data()?;
                }
                Ok(())
            })
            .ok()?;
        Some(Syncer { ask, thread })
    }

    /// Asks for a sync, unless one is still waiting to start.
    fn ask(&self) {
        self.ask.try_send(()).ok();
    }

    /// Waits for the syncs asked for and gives the first error.
    fn stop(self) -> io::Result<()> {
        drop(self.ask);
        self.thread
            .join()
            .map_err(|_| io::Error::other("the thread syncing the output stopped"))?
    }
}

/// Where an output really goes: through symbolic links to the file they name (so that writing to a
/// link writes its file and keeps the link), and whether that is something other than a regular
/// file or a file yet to be made (a device, a FIFO), which is written in place.
fn resolve(target: &Path) -> io::Result<(PathBuf, bool)> {
    let mut path = target.to_path_buf();
    // A chain of links, followed a bounded number of times (a loop of links is an error).
    for _ in 0..40 {
        match std::fs::symlink_metadata(&path) {
            Ok(m) if m.file_type().is_symlink() => {
                let to = std::fs::read_link(&path)?;
                path = match path.parent() {
                    Some(dir) if to.is_relative() => dir.join(to),
                    _ => to,
                };
            }
            Ok(m) => return Ok((path, !m.file_type().is_file())),
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok((path, false)),
            Err(e) => return Err(e),
        }
    }
    Err(io::Error::new(
        io::ErrorKind::InvalidInput,
        "too many levels of symbolic links",
    ))
}

/// The longest target name kept whole in a temporary's name (bytes): with the dot, `.nbar-`, a
/// process id and `.tmp` it stays within the 255 bytes of a file name.
const TEMP_STEM_MAX: usize = 200;

/// The STEM of a target's temporary names (see [`AtomicFile`]).
fn temp_stem(name: &str) -> String {
    if name.len() <= TEMP_STEM_MAX {
        return name.to_string();
    }
    let mut cut = TEMP_STEM_MAX - 17;
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    // FNV-1a: stable across runs and platforms, so a later run finds the same stem.
    let hash = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    format!("{}~{hash:016x}", &name[..cut])
}

/// Whether process `pid` still runs (where that cannot be known, a temporary younger than a day is
/// taken to be in use).
fn process_runs(pid: u32, temp: &Path) -> bool {
    if cfg!(target_os = "linux") {
        return Path::new(&format!("/proc/{pid}")).exists();
    }
    std::fs::metadata(temp)
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| t.elapsed().ok())
        .is_none_or(|age| age.as_secs() < 86_400)
}

/// Removes the temporaries of `stem` in `dir` left by runs that no longer run.
fn remove_stale(dir: &Path, stem: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let prefix = format!(".{stem}.nbar-");
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name
            .to_str()
            .and_then(|n| n.strip_prefix(&prefix))
            .and_then(|n| n.strip_suffix(".tmp"))
            .and_then(|n| n.parse::<u32>().ok())
        else {
            continue;
        };
        let path = entry.path();
        if pid != std::process::id() && !process_runs(pid, &path) {
            remove_temporary(&path);
        }
    }
}

/// Removes a temporary file, best effort: one that cannot be removed is recognisable by its name,
/// and the next run on the same target removes it.
fn remove_temporary(path: &Path) {
    drop(std::fs::remove_file(path));
}

impl AtomicFile {
    /// Creates the temporary file in the target's folder (removing stale ones of the same target).
    ///
    /// # Errors
    /// When the target's folder does not exist or the temporary file cannot be created there.
    pub fn create(target: &Path) -> io::Result<AtomicFile> {
        let (target, direct) = resolve(target)?;
        if direct {
            let file = std::fs::OpenOptions::new().write(true).open(&target)?;
            return Ok(AtomicFile {
                temp: target.clone(),
                target,
                file: Some(io::BufWriter::with_capacity(WRITE_BUFFER, file)),
                direct,
                unsynced: 0,
                syncer: None,
            });
        }
        let target = target.as_path();
        let dir = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let Some(name) = target.file_name() else {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "not a file name (a folder, or `..`)",
            ));
        };
        let stem = temp_stem(&name.to_string_lossy());
        remove_stale(dir, &stem);
        let temp = dir.join(format!(".{stem}.nbar-{}.tmp", std::process::id()));
        let file = std::fs::File::create(&temp)?;
        Ok(AtomicFile {
            target: target.to_path_buf(),
            temp,
            syncer: None,
            unsynced: 0,
            file: Some(io::BufWriter::with_capacity(WRITE_BUFFER, file)),
            direct,
        })
    }

    /// Whether the target is written in place (a device, a FIFO: not a regular file), so that a
    /// writer must not seek in it (an MCAP recording then streams, as to standard output).
    pub fn writes_in_place(&self) -> bool {
        self.direct
    }

    /// Flushes and syncs the temporary file, so that only the rename is left to [`Self::commit`]: a
    /// command with several outputs prepares them all before it renames any.
    ///
    /// # Errors
    /// When the temporary file cannot be flushed and synced to disk.
    pub fn prepare(&mut self) -> io::Result<()> {
        if let Some(f) = &mut self.file {
            f.flush()?;
            if let Some(s) = self.syncer.take() {
                s.stop()?;
            }
            // A device or a FIFO has nothing to sync (and some refuse to).
            if !self.direct {
                f.get_ref().sync_all()?;
            }
        }
        Ok(())
    }

    /// Flushes, syncs and renames the temporary file over the target.
    ///
    /// # Errors
    /// When the temporary file cannot be flushed, synced or renamed over the target (the target is then left as it was).
    pub fn commit(mut self) -> io::Result<()> {
        self.prepare()?;
        // Closed before the rename (some systems refuse to rename an open file).
        drop(self.file.take());
        if self.direct {
            return Ok(());
        }
        std::fs::rename(&self.temp, &self.target).inspect_err(|_| {
            remove_temporary(&self.temp);
        })
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let Some(f) = &mut self.file else {
            return Err(io::Error::other("file already committed"));
        };
        let n = f.write(buf)?;
        self.unsynced += n as u64;
        if self.unsynced >= SYNC_EVERY && !self.direct {
            self.unsynced = 0;
            if self.syncer.is_none() {
                self.syncer = Syncer::start(f.get_ref());
            }
            if let Some(s) = &self.syncer {
                s.ask();
            }
        }
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        match &mut self.file {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

impl Seek for AtomicFile {
    fn seek(&mut self, pos: io::SeekFrom) -> io::Result<u64> {
        match &mut self.file {
            Some(f) => f.seek(pos),
            None => Err(io::Error::other("file already committed")),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        // A target written in place (a device) is never removed.
        if self.file.take().is_some() && !self.direct {
            remove_temporary(&self.temp);
        }
    }
}

/// Reads a mechanism file, at most [`nbar_solver::format::MAX_FILE_BYTES`] of it (a larger file, or an endless
/// one such as `/dev/zero`, is refused after reading one byte more), opening it once (a FIFO can be
/// read only once).
///
/// # Errors
/// When the file cannot be opened or read, or is larger than the inputs nbar reads.
pub fn read_input(path: &Path) -> io::Result<Vec<u8>> {
    use std::io::Read;
    let limit = nbar_solver::format::MAX_FILE_BYTES as u64;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(limit + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!(
                "larger than {} MiB, the most a mechanism file may hold",
                limit >> 20
            ),
        ));
    }
    Ok(bytes)
}

/// Writes `bytes` to `target` atomically.
///
/// # Errors
/// When the temporary file cannot be created, written or renamed over the target (the target is then left as it was).
pub fn write_atomic(target: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = AtomicFile::create(target)?;
    f.write_all(bytes)?;
    f.commit()
}
