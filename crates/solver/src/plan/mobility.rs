//! Why a mechanism's mobility differs from its drivers, in words that name the items: a variable
//! in no loop's equations (its vector in no loop, or cancelling itself), a loop with one unknown
//! for two equations or none at all, an open chain short of drivers.

use super::*;

/// The most culprits a message names.
const MOST: usize = 8;

/// What makes a mobility count wrong, where it can be named (at most 8 items):
/// - an unknown variable in no loop's equations — its vectors appear in no loop, or only as +v and
///   −v in one loop, which cancel — counts as a degree of freedom that nothing fixes;
/// - a loop with no unknown at all (every vector fixed or driven) adds two equations and solves
///   nothing; when its vectors are all fixed, how far they miss closing is given too.
pub(super) fn mobility_culprits(system: &LoopSystem) -> Vec<String> {
    let mut out = Vec::new();
    unused_variables(system, &mut out);
    loop_culprits(system, &mut out);
    open_chain_culprits(system, &mut out);
    out
}

/// The unknown variables no loop's equations hold (their vectors in no loop, or cancelling there).
fn unused_variables(system: &LoopSystem, out: &mut Vec<String>) {
    // Whether each variable appears in some loop with a net coefficient (its vector's signs in that
    // loop do not cancel), and where a vector cancels.
    let mut in_angle = vec![false; system.angles.len()];
    let mut in_length = vec![false; system.lengths.len()];
    let mut cancelled: Vec<(usize, usize)> = Vec::new();
    for (l, lp) in system.loops.iter().enumerate() {
        let mut net: std::collections::BTreeMap<usize, f64> = std::collections::BTreeMap::new();
        for t in &lp.terms {
            *net.entry(t.vector.0).or_default() += t.sign;
        }
        for (&k, &sum) in &net {
            let v = &system.vectors[k];
            if sum == 0.0 {
                cancelled.push((l, k));
                continue;
            }
            if let Angle::Var { var, .. } = v.theta {
                in_angle[var] = true;
            }
            if let Length::Var(var) = v.r {
                in_length[var] = true;
            }
        }
    }
    let vectors_of = |angle: Option<AngleVar>, length: Option<LengthVar>| -> Vec<usize> {
        (0..system.vectors.len())
            .filter(|&k| {
                let v = &system.vectors[k];
                matches!(v.theta, Angle::Var { var, .. } if Some(var) == angle)
                    || matches!(v.r, Length::Var(var) if Some(var) == length)
            })
            .collect()
    };
    let unused = |name: &str, vectors: Vec<usize>, out: &mut Vec<String>| {
        let cancels: Vec<String> = (cancelled.iter())
            .filter(|(_, k)| vectors.contains(k))
            .map(|&(l, k)| {
                let v = &system.vectors[k].name;
                format!("loop {} has +{v} and −{v}, which cancel", system.loops[l].name)
            })
            .collect();
        let of: Vec<&str> = vectors.iter().map(|&k| system.vectors[k].name.as_str()).collect();
        let of = of.join(", ");
        out.push(if cancels.is_empty() {
            format!("{name} (of {of}) is in no loop, so nothing determines it")
        } else {
            format!(
                "{name} (of {of}) is in no loop's equations ({})",
                cancels.join(", ")
            )
        });
    };
    for (a, var) in system.angles.iter().enumerate() {
        if var.kind == VarKind::Unknown && !in_angle[a] && out.len() < MOST {
            unused(&var.name, vectors_of(Some(AngleVar(a)), None), out);
        }
    }
    for (a, var) in system.lengths.iter().enumerate() {
        if var.kind == VarKind::Unknown && !in_length[a] && out.len() < MOST {
            unused(&var.name, vectors_of(None, Some(LengthVar(a))), out);
        }
    }
}

/// The loops that over-determine their unknowns: one unknown for two equations, or none.
fn loop_culprits(system: &LoopSystem, out: &mut Vec<String>) {
    // Only the unknowns count as not known.
    let (no_angle, no_length) = known_variables(system);
    for (l, lp) in system.loops.iter().enumerate() {
        if out.len() >= MOST {
            break;
        }
        let unknown = lp.terms.iter().any(|t| {
            let v = &system.vectors[t.vector];
            matches!(v.theta, Angle::Var { var, .. } if system.angles[var].kind == VarKind::Unknown)
                || matches!(v.r, Length::Var(var) if system.lengths[var].kind == VarKind::Unknown)
        });
        if unknown {
            // With fewer than two unknowns a loop over-determines them.
            let u = unknowns_of_loops(system, &[l], &no_angle, &no_length);
            if u.len() == 1 && system.mobility() < system.driven_scalars() as i64 {
                let name = match u[0] {
                    Unknown::Angle(a) => &system.angles[a].name,
                    Unknown::Length(a) => &system.lengths[a].name,
                };
                out.push(format!(
                    "loop {} has one unknown, {name}, for its two equations",
                    lp.name
                ));
            }
            continue;
        }
        out.push(closure_culprit(system, lp));
    }
}

/// The message of a loop with no unknown: whether its fixed vectors close, and by how much not.
fn closure_culprit(system: &LoopSystem, lp: &crate::system::Loop) -> String {
    let fixed = |t: &crate::system::Term| {
        let v = &system.vectors[t.vector];
        match (v.r, v.theta) {
            (Length::Fixed(r), Angle::Fixed(th)) => Some(t.sign * r * unit(th)),
            _ => None,
        }
    };
    let sums: Option<Vec<DVec2>> = lp.terms.iter().map(fixed).collect();
    let miss = sums.map(|s| {
        let size = s.iter().map(|x| x.length()).sum::<f64>();
        (s.iter().copied().sum::<DVec2>().length(), size)
    });
    match miss {
        Some((miss, size)) if miss > 1e-9 * size => format!(
            "loop {} has no unknown: its vectors are all fixed, and they miss closing by {miss:.6e}",
            lp.name
        ),
        Some(_) => format!(
            "loop {} has no unknown: its vectors are all fixed, so it adds two equations and solves nothing",
            lp.name
        ),
        None => format!(
            "loop {} has no unknown (its vectors are fixed or driven): it adds two equations and solves nothing",
            lp.name
        ),
    }
}

/// The open chains short of drivers: a virtual vector's loop with more unknowns than it solves.
fn open_chain_culprits(system: &LoopSystem, out: &mut Vec<String>) {
    let (no_angle, no_length) = known_variables(system);
    // An open chain short of drivers: its virtual vector's loop has more unknowns than it solves.
    if system.mobility() > system.driven_scalars() as i64 {
        for (k, v) in system.vectors.iter().enumerate() {
            let crate::system::Role::Virtual { end } = &v.role else {
                continue;
            };
            let Some(l) = (system.loops.iter()).position(|lp| lp.terms.iter().any(|t| t.vector == k)) else {
                continue;
            };
            let u = unknowns_of_loops(system, &[l], &no_angle, &no_length);
            if u.len() > 2 && out.len() < MOST {
                out.push(format!(
                    "the open chain to `{end}` leaves {} unknowns in loop {}, which solves two: drive {} more of its joints, or its end (its angle, its length, or both along a line or circle)",
                    u.len(),
                    system.loops[l].name,
                    u.len() - 2
                ));
            }
        }
    }
}

/// Which angle and length variables are known before any loop is solved (fixed or driven).
pub(super) fn known_variables(system: &LoopSystem) -> (Vec<bool>, Vec<bool>) {
    let known = |kind: VarKind| kind != VarKind::Unknown;
    (
        system.angles.iter().map(|v| known(v.kind)).collect(),
        system.lengths.iter().map(|v| known(v.kind)).collect(),
    )
}
