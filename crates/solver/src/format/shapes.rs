//! The checks of a sketch's `shapes` (see [`crate::interference`]), made when the file is read.

use super::Sketch;
use crate::error::ModelError;

/// A sketch's `shapes` (the interference check's widths, pin radii and layers): every width and
/// radius a positive finite length, every layer a whole number from 1, every link named one of the
/// sketch's.
pub(crate) fn check_shapes(sketch: &Sketch) -> Result<(), ModelError> {
    let Some(shapes) = &sketch.shapes else {
        return Ok(());
    };
    let positive = |item: &str, field: &'static str, value: Option<f64>| -> Result<(), ModelError> {
        match value {
            Some(v) => {
                super::check::check_number(item, field, v)?;
                if v > 0.0 {
                    Ok(())
                } else {
                    Err(ModelError::BadValue {
                        item: item.into(),
                        field,
                        message: format!("{v} is not a positive length"),
                    })
                }
            }
            None => Ok(()),
        }
    };
    positive("shapes", "width", shapes.width)?;
    positive("shapes", "pin_radius", shapes.pin_radius)?;
    positive("shapes", "block_length", shapes.block_length)?;
    positive("shapes", "block_width", shapes.block_width)?;
    for (id, link) in &shapes.links {
        let item = format!("shapes.links.{id}");
        if !sketch.links.iter().any(|l| &l.id == id) {
            return Err(ModelError::UnknownId {
                kind: "link",
                id: id.clone(),
                referrer: "shapes.links".into(),
            });
        }
        positive(&item, "width", link.width)?;
        if let Some(layer) = link.layer
            && !(layer.fract() == 0.0 && (1.0..=f64::from(u16::MAX)).contains(&layer))
        {
            return Err(ModelError::BadValue {
                item,
                field: "layer",
                message: format!("{layer} is not a whole number from 1 (the ground is layer 0)"),
            });
        }
    }
    Ok(())
}
