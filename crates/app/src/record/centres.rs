//! The instant centres a recording carries (`nbar simulate --centres`): the chosen pairs of bodies,
//! computed at each step into a buffer kept for the run, and written as CSV columns or a JSON object.

use nbar_solver::{Centres, InstantCentre, LoopSystem, State, centres::PairError};
use serde_json::{Value, json};

use super::number::push_number;

/// The chosen pairs' centres of one run.
#[derive(Debug, Clone)]
pub struct CentreColumns {
    centres: Centres,
    pairs: Vec<usize>,
    names: Vec<String>,
    described: Vec<String>,
    values: Vec<InstantCentre>,
}

impl CentreColumns {
    /// The pairs of `spec` (see [`Centres::parse_pairs`]; empty or `all` for every pair).
    ///
    /// # Errors
    /// When `spec` names no pair of the mechanism's bodies.
    pub fn new(system: &LoopSystem, spec: &str) -> Result<CentreColumns, PairError> {
        let centres = Centres::new(system);
        let pairs = centres.parse_pairs(spec)?;
        Ok(Self::with_pairs(system, centres, pairs))
    }

    /// The pairs `pairs` (indices into `centres.pairs`) of `system`'s bodies `centres`.
    pub fn with_pairs(system: &LoopSystem, centres: Centres, pairs: Vec<usize>) -> CentreColumns {
        let names = pairs
            .iter()
            .map(|&k| {
                let p = centres.pairs[k];
                format!("I{}_{}", p.a + 1, p.b + 1)
            })
            .collect();
        let described = pairs.iter().map(|&k| centres.describe(system, k)).collect();
        CentreColumns {
            values: Vec::with_capacity(pairs.len()),
            centres,
            pairs,
            names,
            described,
        }
    }

    /// The column stems, `I1_3` for bodies 1 and 3 (the ground is 1).
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Each pair in words (`ground – coupler (pin A)`), in the order of [`CentreColumns::names`].
    pub fn described(&self) -> &[String] {
        &self.described
    }

    /// The bodies, numbered from 1, as JSON: `[{"number", "name", "kind"}]`.
    pub fn bodies_json(&self) -> Value {
        Value::Array(
            self.centres
                .bodies
                .iter()
                .enumerate()
                .map(|(k, b)| json!({"number": k + 1, "name": b.name, "kind": format!("{:?}", b.kind).to_lowercase()}))
                .collect(),
        )
    }

    /// The pairs as JSON: `[{"name", "a", "b", "pair"}]`.
    pub fn pairs_json(&self) -> Value {
        Value::Array(
            self.pairs
                .iter()
                .zip(&self.names)
                .zip(&self.described)
                .map(|((&k, n), d)| {
                    let p = self.centres.pairs[k];
                    json!({"name": n, "a": p.a + 1, "b": p.b + 1, "pair": d})
                })
                .collect(),
        )
    }

    /// Computes the chosen centres at `state` (no allocation after the first step).
    pub fn update(&mut self, state: &State) {
        self.centres.compute_some(state, &self.pairs, &mut self.values);
    }

    /// The centres of the last [`CentreColumns::update`].
    pub fn values(&self) -> &[InstantCentre] {
        &self.values
    }

    /// The CSV header fields: per pair `x`, `y` and `at_infinity`.
    pub fn csv_header(&self) -> Vec<String> {
        self.names
            .iter()
            .flat_map(|n| [format!("{n}.x"), format!("{n}.y"), format!("{n}.at_infinity")])
            .collect()
    }

    /// Appends the CSV fields of the last update: `,x,y,0` for a point, `,dx,dy,1` for a centre at
    /// infinity in direction (dx, dy), `,,,` where the bodies do not move relative to each other.
    pub fn push_csv(&self, line: &mut String) {
        for c in &self.values {
            match *c {
                InstantCentre::At(p) => push_three(line, p.x, p.y, "0"),
                InstantCentre::Infinity(d) => push_three(line, d.x, d.y, "1"),
                InstantCentre::Undefined => line.push_str(",,,"),
            }
        }
    }

    /// Appends `,"centres":{"I1_3":{"x","y","at_infinity"} or null, …}` for the last update.
    pub fn push_json(&self, buf: &mut String) {
        buf.push_str(",\"centres\":{");
        for (i, (n, c)) in self.names.iter().zip(&self.values).enumerate() {
            if i > 0 {
                buf.push(',');
            }
            buf.push('"');
            buf.push_str(n);
            buf.push_str("\":");
            let (v, inf) = match *c {
                InstantCentre::At(p) => (p, false),
                InstantCentre::Infinity(d) => (d, true),
                InstantCentre::Undefined => {
                    buf.push_str("null");
                    continue;
                }
            };
            buf.push_str("{\"x\":");
            push_number(buf, v.x);
            buf.push_str(",\"y\":");
            push_number(buf, v.y);
            buf.push_str(if inf {
                ",\"at_infinity\":true}"
            } else {
                ",\"at_infinity\":false}"
            });
        }
        buf.push('}');
    }

    /// The JSON Schema of what [`CentreColumns::push_json`] writes.
    pub fn schema(&self) -> Value {
        let centre = json!({"oneOf": [
            {"type": "null"},
            {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "at_infinity": {"type": "boolean"}},
             "required": ["x", "y", "at_infinity"], "additionalProperties": false}
        ]});
        let props: serde_json::Map<String, Value> =
            self.names.iter().map(|n| (n.clone(), centre.clone())).collect();
        json!({"type": "object", "properties": props, "required": self.names, "additionalProperties": false})
    }
}

fn push_three(line: &mut String, x: f64, y: f64, flag: &str) {
    line.push(',');
    push_number(line, x);
    line.push(',');
    push_number(line, y);
    line.push(',');
    line.push_str(flag);
}
