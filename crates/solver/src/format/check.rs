//! The limits a mechanism file is held to and the checks of its numbers, ids and counts, which
//! every stage that reads a file's values shares: a number must be finite and below
//! [`MAX_MAGNITUDE`], ids non-empty and unique, lists no longer than [`MAX_ITEMS`].

use std::collections::BTreeSet;

use crate::error::ModelError;

/// Coordinates and lengths must stay below this magnitude, so that squares and sums stay finite.
pub const MAX_MAGNITUDE: f64 = 1e100;
/// A link edge shorter than this fraction of the mechanism's size counts as two coincident joints.
pub const MIN_RELATIVE_LENGTH: f64 = 1e-9;
/// The smallest mechanism solved (its largest vector length, a sketch's span); the largest is
/// bounded by [`MAX_MAGNITUDE`].
pub const MIN_SIZE: f64 = 1e-100;
/// The most joints, links, sliders or vectors a mechanism may have.
pub const MAX_ITEMS: usize = 20_000;

/// Whether a flag is off: serde leaves such flags out of the files it writes.
pub(crate) fn is_false(b: &bool) -> bool {
    !*b
}

/// Checks that a number from a file is finite and of a safe magnitude.
pub(crate) fn check_number(item: &str, field: &'static str, value: f64) -> Result<f64, ModelError> {
    if !value.is_finite() {
        return Err(ModelError::NonFinite {
            item: item.into(),
            field,
            value,
        });
    }
    if value.abs() >= MAX_MAGNITUDE {
        return Err(ModelError::OutOfRange {
            item: item.into(),
            field,
            value,
            limit: MAX_MAGNITUDE,
        });
    }
    Ok(value)
}

/// Checks ids of one kind: non-empty, unique.
/// `ids` are (list, index, id): an empty one is named by its list and index (`joints[3]`).
pub(crate) fn check_ids<'a>(
    kind: &'static str,
    ids: impl Iterator<Item = (&'static str, usize, &'a str)>,
) -> Result<(), ModelError> {
    let mut seen = BTreeSet::new();
    for (list, index, id) in ids {
        if id.trim().is_empty() {
            return Err(ModelError::EmptyId {
                kind,
                entry: format!("{list}[{index}]"),
            });
        }
        if !seen.insert(id) {
            return Err(ModelError::DuplicateId { kind, id: id.into() });
        }
    }
    Ok(())
}

/// Checks that a list of a file is no longer than [`MAX_ITEMS`].
pub(crate) fn check_count(what: &'static str, count: usize) -> Result<(), ModelError> {
    if count > MAX_ITEMS {
        return Err(ModelError::TooLarge {
            what,
            count,
            limit: MAX_ITEMS,
        });
    }
    Ok(())
}
