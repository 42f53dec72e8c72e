//! What keeps the user's files safe from the command line: no output may be an input or another
//! output, every output is checked before the run starts, and an interrupted run (SIGINT, SIGTERM)
//! stops at the next step and leaves nothing behind.
//!
//! Outputs themselves are [`nbar_app::record::AtomicFile`]s: written under a temporary name and
//! renamed over their targets only when every output of the command is complete.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

use anyhow::bail;

/// Standard output, as an output path.
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// A file's identity: its device and inode where the system has them, else its canonical path.
#[derive(Debug, PartialEq, Eq)]
enum Identity {
    #[cfg(unix)]
    Inode(u64, u64),
    Path(PathBuf),
}

/// The identity of an existing file, or of where a new one would be (its folder's canonical path
/// joined with its name); `None` when its folder does not exist.
fn identity(path: &Path) -> Option<Identity> {
    if let Ok(meta) = std::fs::metadata(path) {
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            return Some(Identity::Inode(meta.dev(), meta.ino()));
        }
        #[cfg(not(unix))]
        {
            let _ = meta;
            return std::fs::canonicalize(path).ok().map(Identity::Path);
        }
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let dir = std::fs::canonicalize(dir).ok()?;
    Some(Identity::Path(dir.join(path.file_name()?)))
}

/// Checks a command's outputs before it does any work: each (flag, path) not standard output must
/// name a file (not a folder) in a folder that exists, must not be any of `inputs` (after links are
/// followed: the same device and inode), and no two outputs may be the same file. Errors name the
/// flag and the path.
pub fn check_outputs(inputs: &[&Path], outputs: &[(&str, &Path)]) -> anyhow::Result<()> {
    let mut seen: Vec<(&str, &Path, Identity)> = Vec::new();
    let mut to_stdout: Option<&str> = None;
    for &(flag, path) in outputs {
        if is_stdout(path) {
            if let Some(other) = to_stdout {
                bail!("{other} and {flag} both write to standard output; only one output can");
            }
            to_stdout = Some(flag);
            continue;
        }
        let shown = path.display();
        if path.is_dir() {
            bail!("{flag} {shown}: is a folder; give a file name");
        }
        if path.file_name().is_none() {
            bail!("{flag} {shown}: is not a file name");
        }
        let Some(id) = identity(path) else {
            let dir = path.parent().map_or(String::new(), |d| d.display().to_string());
            bail!("{flag} {shown}: the folder {dir} does not exist");
        };
        for input in inputs {
            if identity(input).as_ref() == Some(&id) {
                bail!(
                    "{flag} {shown}: is the input file {}; nbar never writes over its input",
                    input.display()
                );
            }
        }
        if let Some((other, other_path, _)) = seen.iter().find(|(_, _, i)| *i == id) {
            bail!(
                "{other} {} and {flag} {shown} are the same file; give each output its own",
                other_path.display()
            );
        }
        seen.push((flag, path, id));
    }
    Ok(())
}

/// Set by the first SIGINT or SIGTERM; a second one ends the process at once.
static INTERRUPTED: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// The error of a run stopped by a signal (exit status 130).
#[derive(Debug, thiserror::Error)]
#[error("interrupted; no output was written")]
pub struct Interrupted;

/// Catches SIGINT and SIGTERM: the first asks the run to stop at its next step (its temporary files
/// are then removed as its outputs are dropped), a second one ends the process at once (its
/// temporaries are removed by the next run on the same targets).
pub fn catch_interrupts() {
    let flag = INTERRUPTED.get_or_init(|| Arc::new(AtomicBool::new(false)));
    #[cfg(unix)]
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // Registered first, so that a second signal, once the flag is set, takes the default action.
        let installed = signal_hook::flag::register_conditional_default(signal, flag.clone())
            .and_then(|_| signal_hook::flag::register(signal, flag.clone()));
        if let Err(e) = installed {
            // The run goes on; only its clean-up on that signal is lost (the next run on the same
            // output removes a temporary file left behind).
            eprintln!("warning: no clean-up on signal {signal}: {e}");
        }
    }
}

/// `Err(Interrupted)` once a signal has asked the run to stop.
pub fn check_interrupt() -> Result<(), Interrupted> {
    match INTERRUPTED.get() {
        Some(flag) if flag.load(Ordering::Relaxed) => Err(Interrupted),
        _ => Ok(()),
    }
}

/// Bytes a step takes in each output, per column of [`nbar_app::record::columns`]: CSV writes a
/// shortest-round-trip number and a comma (≤ 24 bytes), JSON adds each field's name, MCAP holds the
/// JSON state and a scene besides. Over-estimates, so that a run refused for space surely would not
/// have fit.
pub const BYTES_PER_COLUMN: [(&str, u64); 3] = [("--csv", 24), ("--json", 40), ("--mcap", 90)];

/// The free space of the file system that holds `path` (its folder), when the system says.
fn free_space(path: &Path) -> Option<(u64, u64)> {
    #[cfg(unix)]
    {
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        use std::os::unix::fs::MetadataExt;
        let device = std::fs::metadata(dir).ok()?.dev();
        let stat = rustix::fs::statvfs(dir).ok()?;
        // A file system of no blocks at all (/proc, /sys) holds no files: there is no free space to
        // compare, and creating the file says why it cannot be written there.
        if stat.f_blocks == 0 {
            return None;
        }
        Some((device, stat.f_bavail.saturating_mul(stat.f_frsize)))
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        None
    }
}

/// Refuses a run whose outputs (flag, path, estimated bytes) would not fit the free space of the
/// file systems that hold them, saying both figures; standard output is not counted.
pub fn check_space(outputs: &[(&str, &Path, u64)]) -> anyhow::Result<()> {
    let mut by_device: Vec<(u64, u64, u64, Vec<String>)> = Vec::new();
    for &(flag, path, bytes) in outputs {
        if is_stdout(path) {
            continue;
        }
        let Some((device, free)) = free_space(path) else {
            continue;
        };
        let named = format!("{flag} {}", path.display());
        match by_device.iter_mut().find(|(d, ..)| *d == device) {
            Some((_, _, total, names)) => {
                *total = total.saturating_add(bytes);
                names.push(named);
            }
            None => by_device.push((device, free, bytes, vec![named])),
        }
    }
    for (_, free, total, names) in by_device {
        if total > free {
            bail!(
                "{}: the run would write about {}, and the file system there has {} free; write fewer steps or elsewhere",
                names.join(", "),
                human(total),
                human(free)
            );
        }
    }
    Ok(())
}

/// A byte count for a message: `61.2 GB`.
pub fn human(bytes: u64) -> String {
    let b = bytes as f64;
    match bytes {
        0..1_000_000 => format!("{:.1} kB", b / 1e3),
        1_000_000..1_000_000_000 => format!("{:.1} MB", b / 1e6),
        _ => format!("{:.1} GB", b / 1e9),
    }
}
