//! Reading and writing mechanism files: JSON in either the sketch form or the loop form.

use serde::Deserialize;
use serde::de::IgnoredAny;

use super::loops::LoopFile;
use super::sketch::Sketch;
use crate::error::ModelError;

/// The largest mechanism file read (bytes): 64 MiB, far above the 20 000 items a file may hold, so
/// that reading stays bounded on any input (`/dev/zero`, a runaway generator). Readers of files read
/// at most one byte more, and refuse the file when they get it.
pub const MAX_FILE_BYTES: usize = 64 << 20;

/// A mechanism file in one of its two forms.
#[derive(Debug, Clone, PartialEq)]
pub enum MechanismFile {
    /// Joints, links, sliders, drivers.
    Sketch(Sketch),
    /// Vectors and loops.
    Loops(LoopFile),
}

#[derive(Deserialize)]
struct Peek {
    #[serde(default)]
    form: Option<String>,
    #[serde(default)]
    loops: Option<IgnoredAny>,
}

/// Turns a serde_json error into a typed error with its line and column.
fn json_error(e: serde_json::Error) -> ModelError {
    let text = e.to_string();
    let message = match text.rfind(" at line ") {
        Some(at) => text[..at].to_string(),
        None => text,
    };
    ModelError::Json {
        line: e.line(),
        column: e.column(),
        message,
    }
}

impl MechanismFile {
    /// Reads a file's bytes: UTF-8 JSON, either form (a `"form"` field, else the presence of `"loops"`,
    /// decides).
    ///
    /// # Errors
    /// When the bytes are not UTF-8, or as [`MechanismFile::from_json`].
    pub fn from_bytes(bytes: &[u8]) -> Result<MechanismFile, ModelError> {
        if bytes.len() > MAX_FILE_BYTES {
            return Err(ModelError::TooLarge {
                what: "file bytes",
                count: bytes.len(),
                limit: MAX_FILE_BYTES,
            });
        }
        match std::str::from_utf8(bytes) {
            Ok(text) => MechanismFile::from_json(text),
            Err(e) => Err(ModelError::NotUtf8(e.valid_up_to())),
        }
    }

    /// Reads JSON text, either form.
    ///
    /// # Errors
    /// When the text is not JSON, exceeds the file limits, or is not a mechanism file of either form (the error names the item).
    pub fn from_json(text: &str) -> Result<MechanismFile, ModelError> {
        if text.len() > MAX_FILE_BYTES {
            return Err(ModelError::TooLarge {
                what: "file bytes",
                count: text.len(),
                limit: MAX_FILE_BYTES,
            });
        }
        let trimmed = text.trim_start_matches('\u{feff}');
        if trimmed.trim().is_empty() {
            return Err(ModelError::Empty);
        }
        if !trimmed.trim_start().starts_with('{') {
            let consumed = trimmed.len() - trimmed.trim_start().len();
            let before = &trimmed[..consumed];
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            return Err(ModelError::Json {
                line,
                column,
                message: "expected a JSON object `{ … }` describing a mechanism".into(),
            });
        }
        let peek: Peek = serde_json::from_str(trimmed).map_err(json_error)?;
        let loops = match peek.form.as_deref() {
            Some("sketch") => false,
            Some("loops") => true,
            Some(other) => return Err(ModelError::UnknownForm(other.into())),
            None => peek.loops.is_some(),
        };
        if loops {
            serde_json::from_str(trimmed)
                .map(MechanismFile::Loops)
                .map_err(json_error)
        } else {
            serde_json::from_str(trimmed)
                .map(MechanismFile::Sketch)
                .map_err(json_error)
        }
    }

    /// Writes the file as pretty-printed JSON.
    pub fn to_json(&self) -> String {
        let text = match self {
            MechanismFile::Sketch(s) => serde_json::to_string_pretty(s),
            MechanismFile::Loops(l) => serde_json::to_string_pretty(l),
        };
        // Serialising plain data with finite numbers cannot fail.
        text.unwrap_or_default() + "\n"
    }
}
