//! The loop form's angle ties resolved: each vector's θ as a fixed angle or an angle variable plus
//! the offsets summed along its chain of ties, every chain walked once, a cycle of ties an error.

use super::LoopCompiler;
use super::parse::ThetaSpec;
use crate::error::ModelError;
use crate::system::{Angle, AngleVar};

impl LoopCompiler<'_> {
    /// Ties resolved to a root: a fixed angle or a variable, plus the accumulated offset. Each chain
    /// of ties is walked once: every vector on it is resolved with it (linear in the vectors), and a
    /// vector met again on the chain being walked closes a cycle.
    pub(super) fn resolve_ties(&mut self) -> Result<(), ModelError> {
        let mut on_chain = vec![false; self.file.vectors.len()];
        let mut chain: Vec<(usize, f64)> = Vec::new();
        for k in 0..self.file.vectors.len() {
            chain.clear();
            let mut at = k;
            // The sum of the offsets from k to `at`.
            let mut offset = 0.0;
            let resolved = loop {
                if let Some(a) = self.angles[at] {
                    break a;
                }
                match &self.thetas[at] {
                    ThetaSpec::Fixed(t) => break Angle::Fixed(*t),
                    ThetaSpec::Unknown(_) | ThetaSpec::Driven => {
                        break Angle::Var {
                            var: self.var_of[at].unwrap_or(AngleVar(0)),
                            offset: 0.0,
                        };
                    }
                    ThetaSpec::Tie(target, plus) => {
                        if on_chain[at] {
                            for &(c, _) in &chain {
                                on_chain[c] = false;
                            }
                            return Err(ModelError::TieCycle(self.file.vectors[k].id.clone()));
                        }
                        on_chain[at] = true;
                        chain.push((at, offset));
                        let Some(&next) = self.index.get(target.as_str()) else {
                            return Err(ModelError::UnknownId {
                                kind: "vector",
                                id: target.clone(),
                                referrer: format!("vector `{}` (its angle tie)", self.file.vectors[at].id),
                            });
                        };
                        offset += plus;
                        at = next;
                    }
                }
            };
            let shifted = |by: f64| match resolved {
                Angle::Fixed(t) => Angle::Fixed(t + by),
                Angle::Var { var, offset: o } => Angle::Var { var, offset: o + by },
            };
            // The root itself (reached untied) keeps its own angle.
            if self.angles[at].is_none() {
                self.angles[at] = Some(resolved);
            }
            for &(c, before) in &chain {
                on_chain[c] = false;
                self.angles[c] = Some(shifted(offset - before));
            }
        }
        Ok(())
    }
}
