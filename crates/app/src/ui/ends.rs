//! The free ends of open chains in a sketch, for driving them: the chain of links from the ground
//! to an end, and the drivers an end's driver takes the place of. Driving an end sets one scalar
//! of its virtual vector (its angle or length) or two (along a line or circle), so as many of the
//! chain's joint drivers make way for it, those nearest the end first; undriving the end gives them
//! back. A serial arm keeps as many drivers as it has degrees of freedom.

use std::collections::VecDeque;

use nbar_solver::{DriverSpec, Sketch, format::DriverKind};

use super::document::{EditError, effective_drivers};

/// Sets the driver of free end `end` (or stops driving it, with `None`), the chain's joint drivers
/// nearest it making way for it or given back (see [`rebalance`]); the driver list becomes explicit.
///
/// # Errors
/// When the sketch has no such joint, or it is a ground joint.
pub fn set_end_driver(s: &mut Sketch, end: &str, driver: Option<DriverSpec>) -> Result<(), EditError> {
    if !s.joints.iter().any(|j| j.id == end && !j.ground) {
        return Err(EditError::Missing {
            kind: "free joint",
            id: end.into(),
        });
    }
    let mut drivers = effective_drivers(s);
    let before = (drivers.iter())
        .filter(|d| d.end() == Some(end))
        .map(scalars)
        .sum();
    drivers.retain(|d| d.end() != Some(end));
    rebalance(&mut drivers, s, end, before, driver.as_ref().map_or(0, scalars));
    drivers.extend(driver);
    s.drivers = drivers;
    Ok(())
}

/// The scalars a driver sets: two for a path (a line, a circle, a table of points), else one.
pub fn scalars(d: &DriverSpec) -> usize {
    match d.kind() {
        DriverKind::Line | DriverKind::Circle | DriverKind::Points => 2,
        DriverKind::Angle | DriverKind::Length => 1,
    }
}

/// The links from the ground to joint `end`, nearest the ground first: the shortest chain of links
/// (fewest) that reaches it, found breadth first from the ground joints. Empty when no chain of
/// links reaches it.
pub fn chain_links(s: &Sketch, end: &str) -> Vec<String> {
    let mut parent: std::collections::HashMap<&str, (&str, &str)> = std::collections::HashMap::new();
    let mut queue: VecDeque<&str> = s
        .joints
        .iter()
        .filter(|j| j.ground)
        .map(|j| j.id.as_str())
        .collect();
    let mut seen: std::collections::HashSet<&str> = queue.iter().copied().collect();
    while let Some(j) = queue.pop_front() {
        for l in s
            .links
            .iter()
            .filter(|l| !l.ground && l.joints.iter().any(|x| x == j))
        {
            for k in &l.joints {
                if seen.insert(k.as_str()) {
                    parent.insert(k.as_str(), (j, l.id.as_str()));
                    queue.push_back(k.as_str());
                }
            }
        }
    }
    let mut out = Vec::new();
    let mut at = end;
    while let Some(&(p, l)) = parent.get(at) {
        out.push(l.to_string());
        at = p;
    }
    out.reverse();
    out
}

/// Makes room in `drivers` for an end's driver that sets `taken` scalars where the one it replaces
/// set `freed`: drops the angle drivers of the chain's links nearest the end while more are taken,
/// and drives undriven chain links at 1 rad/s (about the joint nearer the ground) while more are
/// freed.
pub fn rebalance(drivers: &mut Vec<DriverSpec>, s: &Sketch, end: &str, freed: usize, taken: usize) {
    let chain = chain_links(s, end);
    let driven = |drivers: &[DriverSpec], link: &str| {
        drivers
            .iter()
            .position(|d| d.kind() == DriverKind::Angle && d.link() == Some(link))
    };
    let mut extra = taken as i64 - freed as i64;
    for link in chain.iter().rev() {
        if extra > 0
            && let Some(k) = driven(drivers, link)
        {
            drivers.remove(k);
            extra -= 1;
        } else if extra < 0 && driven(drivers, link).is_none() {
            let about = s
                .links
                .iter()
                .find(|l| &l.id == link)
                .and_then(|l| l.joints.iter().find(|j| chain_reaches_first(s, &chain, link, j)))
                .cloned()
                .unwrap_or_default();
            drivers.push(DriverSpec::angle(link, &about, 1.0));
            extra += 1;
        }
    }
}

/// Whether joint `j` of `link` is the one the chain reaches it by (on the ground, or on the link
/// before it in the chain).
fn chain_reaches_first(s: &Sketch, chain: &[String], link: &str, j: &str) -> bool {
    let k = chain.iter().position(|l| l == link).unwrap_or(0);
    match k
        .checked_sub(1)
        .and_then(|p| s.links.iter().find(|l| l.id == chain[p]))
    {
        Some(before) => before.joints.iter().any(|x| x == j),
        None => s.joints.iter().any(|x| x.id == j && x.ground),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn arm() -> Sketch {
        let text = include_str!("../../../../assets/examples/arm-2r.json");
        serde_json::from_str(text).unwrap()
    }

    #[test]
    fn an_end_driver_takes_the_place_of_the_chain_drivers_nearest_it() {
        let s = arm();
        assert_eq!(chain_links(&s, "E"), ["shoulder", "forearm"]);
        let mut drivers = s.drivers.clone();
        rebalance(&mut drivers, &s, "E", 0, 1);
        let links: Vec<_> = drivers.iter().map(|d| d.link().unwrap()).collect();
        assert_eq!(links, ["shoulder"]);
        rebalance(&mut drivers, &s, "E", 1, 2);
        assert!(drivers.is_empty());
        rebalance(&mut drivers, &s, "E", 2, 0);
        let mut links: Vec<_> = drivers
            .iter()
            .map(|d| (d.link().unwrap(), d.about_toward().0.unwrap()))
            .collect();
        links.sort();
        assert_eq!(links, [("forearm", "A"), ("shoulder", "O")]);
    }
}
