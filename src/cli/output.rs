//! The commands' outputs: atomic files (a temporary file renamed over its target once every output
//! succeeded) or standard output, for recorders and for whole drawings.

use std::path::Path;

use anyhow::Context;
use nbar_app::record::{AtomicFile, Recorder};

use crate::safety::is_stdout;

/// An output in progress: its recorder and, for a file, how to prepare it (flush and sync) and commit
/// it (rename it over its target). Every output of a command is prepared before any is committed.
pub(super) struct Output<'a> {
    pub(super) recorder: Box<dyn Recorder + 'a>,
    pub(super) prepare: Option<Box<dyn FnMut() -> std::io::Result<()> + 'a>>,
    pub(super) commit: Option<Box<dyn FnOnce() -> std::io::Result<()> + 'a>>,
}

/// An atomic file at `path` for a recorder: the writer, and the output's prepare and commit steps.
#[allow(clippy::type_complexity)]
pub(super) fn file_output<'a>(
    path: &Path,
) -> anyhow::Result<(
    SharedFile,
    Box<dyn FnMut() -> std::io::Result<()> + 'a>,
    Box<dyn FnOnce() -> std::io::Result<()> + 'a>,
)> {
    let file = AtomicFile::create(path).with_context(|| format!("cannot write {}", path.display()))?;
    let cell = std::rc::Rc::new(std::cell::RefCell::new(Some(file)));
    let prepared = cell.clone();
    let committed = cell.clone();
    Ok((
        SharedFile(cell),
        Box::new(move || match prepared.borrow_mut().as_mut() {
            Some(f) => f.prepare(),
            None => Ok(()),
        }),
        Box::new(move || match committed.borrow_mut().take() {
            Some(f) => f.commit(),
            None => Ok(()),
        }),
    ))
}

/// An output for a recorder made by `make`: an atomic file at `path`, or standard output for `-`.
pub(super) fn open_output<'a>(
    path: &Path,
    make: impl FnOnce(Box<dyn std::io::Write>) -> std::io::Result<Box<dyn Recorder + 'a>>,
) -> anyhow::Result<Output<'a>> {
    if is_stdout(path) {
        let out: Box<dyn std::io::Write> = Box::new(std::io::BufWriter::new(std::io::stdout()));
        return Ok(Output {
            recorder: make(out)?,
            prepare: None,
            commit: None,
        });
    }
    let (writer, prepare, commit) = file_output(path)?;
    Ok(Output {
        recorder: make(Box::new(writer))?,
        prepare: Some(prepare),
        commit: Some(commit),
    })
}

/// An atomic file shared between its recorder (which writes) and the commit (which renames it).
pub(super) struct SharedFile(pub(super) std::rc::Rc<std::cell::RefCell<Option<AtomicFile>>>);

impl std::io::Write for SharedFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self.0.borrow_mut().as_mut() {
            Some(f) => f.write(buf),
            None => Err(std::io::Error::other("output already committed")),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match self.0.borrow_mut().as_mut() {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

impl std::io::Seek for SharedFile {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        match self.0.borrow_mut().as_mut() {
            Some(f) => f.seek(pos),
            None => Err(std::io::Error::other("output already committed")),
        }
    }
}

/// Writes each (path, bytes) — `-` is standard output — so that either every file is replaced or
/// none is: all are written and synced under temporary names first, then renamed.
pub(super) fn write_all_or_nothing(outputs: &[(&Path, Vec<u8>)]) -> anyhow::Result<()> {
    use std::io::Write;
    let mut files = Vec::new();
    for (path, bytes) in outputs {
        if is_stdout(path) {
            continue;
        }
        let mut f = AtomicFile::create(path).with_context(|| format!("cannot write {}", path.display()))?;
        f.write_all(bytes)
            .and_then(|()| f.prepare())
            .with_context(|| format!("cannot write {}", path.display()))?;
        files.push((path, f));
    }
    for (path, bytes) in outputs {
        if is_stdout(path) {
            std::io::stdout().lock().write_all(bytes)?;
        }
    }
    for (path, f) in files {
        f.commit()
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}
