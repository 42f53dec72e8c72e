//! Share links: a sketch carried whole in a URL fragment, `#s=` followed by the sketch's compact JSON,
//! deflated (RFC 1951, best compression) and written in unpadded URL-safe base64 (RFC 4648 §5), so
//! that opening the link restores the sketch exactly (numbers round-trip through JSON bit for bit).

use base64::Engine as _;
use base64::engine::general_purpose::URL_SAFE_NO_PAD;
use nbar_solver::{MechanismFile, Sketch};

/// The fragment's key.
pub const PREFIX: &str = "s=";

/// The largest inflated sketch accepted from a link (bytes): a guard against decompression bombs.
pub const MAX_INFLATED: usize = 8 << 20;

/// Why a share link cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ShareError {
    /// Occurs when the fragment does not start with `s=`.
    #[error("the link carries no sketch (its fragment does not start with `#s=`)")]
    NoSketch,
    /// Occurs when the payload is not URL-safe base64.
    #[error("the link's sketch is damaged: not base64 ({0})")]
    Base64(String),
    /// Occurs when the payload does not inflate.
    #[error("the link's sketch is damaged: does not decompress ({0})")]
    Inflate(String),
    /// Occurs when the inflated text is not a valid mechanism file.
    #[error("the link's sketch is not a valid mechanism: {0}")]
    File(String),
}

/// The fragment (without `#`) that carries `sketch`.
///
/// # Errors
/// When the sketch cannot be written as JSON.
pub fn encode(sketch: &Sketch) -> Result<String, serde_json::Error> {
    let json = serde_json::to_vec(sketch)?;
    let packed = miniz_oxide::deflate::compress_to_vec(&json, 10);
    Ok(format!("{PREFIX}{}", URL_SAFE_NO_PAD.encode(packed)))
}

/// The sketch a fragment (with or without its `#`) carries.
///
/// # Errors
/// When the fragment is not a share link, is damaged (base64, deflate) or does not hold a sketch.
pub fn decode(fragment: &str) -> Result<Sketch, ShareError> {
    let f = fragment.strip_prefix('#').unwrap_or(fragment);
    let payload = f.strip_prefix(PREFIX).ok_or(ShareError::NoSketch)?;
    let packed = URL_SAFE_NO_PAD
        .decode(payload.trim())
        .map_err(|e| ShareError::Base64(e.to_string()))?;
    let json = miniz_oxide::inflate::decompress_to_vec_with_limit(&packed, MAX_INFLATED)
        .map_err(|e| ShareError::Inflate(format!("{:?}", e.status)))?;
    match MechanismFile::from_bytes(&json).map_err(|e| ShareError::File(e.to_string()))? {
        MechanismFile::Sketch(s) => Ok(s),
        MechanismFile::Loops(_) => Err(ShareError::File("a share link carries the sketch form".into())),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn every_example_round_trips_exactly() {
        for (name, text) in super::super::EXAMPLES {
            let sketch = crate::ui::examples::sketch_of(text).unwrap();
            let link = encode(&sketch).unwrap();
            assert!(link.len() < 4 * text.len(), "{name}: {} chars", link.len());
            assert!(
                link[2..]
                    .bytes()
                    .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_')
            );
            assert_eq!(decode(&format!("#{link}")).unwrap(), sketch, "{name}");
        }
    }

    #[test]
    fn damaged_links_say_what_is_wrong() {
        assert_eq!(decode("#x=abc"), Err(ShareError::NoSketch));
        assert!(matches!(decode("#s=***"), Err(ShareError::Base64(_))));
        assert!(matches!(decode("#s=AAAA"), Err(ShareError::Inflate(_))));
        let not_json = URL_SAFE_NO_PAD.encode(miniz_oxide::deflate::compress_to_vec(b"{nope", 6));
        assert!(matches!(
            decode(&format!("s={not_json}")),
            Err(ShareError::File(_))
        ));
    }
}
