//! Generated mechanisms at the limits of size, shared by the tests and the benchmarks (each
//! includes this file by path): a chain of dyads hung one from the next off a crank, and the
//! loop-form four-bar with a chain of angle ties. It needs serde_json only.

use serde_json::{Value, json};

/// A sketch of `n` dyads: a crank O–J0, then for each k a link J(k−1)–Jk and a link from a ground
/// pivot Gk to Jk, the pivots below and the joints staggered so that every dyad assembles. Its
/// loops are n four-bar cells; `n` above 16 makes more root choices than are enumerated.
pub fn dyad_chain(n: usize) -> Value {
    let mut joints = vec![
        json!({"id": "O", "x": 0.0, "y": 0.0, "ground": true}),
        json!({"id": "J0", "x": 1.0, "y": 0.2}),
    ];
    let mut links = vec![json!({"id": "crank", "joints": ["O", "J0"]})];
    for k in 1..=n {
        let x = 2.0 * k as f64;
        joints.push(json!({"id": format!("G{k}"), "x": x + 0.3, "y": -2.0, "ground": true}));
        joints.push(json!({"id": format!("J{k}"), "x": x, "y": 0.5 + 0.1 * (k % 3) as f64}));
        links.push(json!({"id": format!("a{k}"), "joints": [format!("J{}", k - 1), format!("J{k}")]}));
        links.push(json!({"id": format!("b{k}"), "joints": [format!("G{k}"), format!("J{k}")]}));
    }
    json!({"form": "sketch", "joints": joints, "links": links})
}

/// The loop-form file `base` with `n` more vectors of length 1, `t0` … `t(n−1)`, each tied to the
/// next with 0.001° more, the last to `r3`: one chain of ties that must be walked once.
pub fn tie_chain(mut base: Value, n: usize) -> Value {
    if let Some(vectors) = base["vectors"].as_array_mut() {
        for i in 0..n {
            let target = if i + 1 < n {
                format!("t{}", i + 1)
            } else {
                "r3".into()
            };
            vectors.push(
                json!({"id": format!("t{i}"), "r": 1, "theta_deg": {"tie": target, "plus_deg": 0.001}}),
            );
        }
    }
    base
}
