//! Layers for the links under which the fewest pairs touch over a run: which pairs layers could
//! keep apart, and a bounded depth-first search over the assignments.

use super::{Build, Part, Run, clearances_of};
use crate::Mechanism;

/// A suggested layer for every link and what still touches under it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Suggestion {
    /// A layer for every link, in the order of [`Build::links`].
    pub layers: Vec<u32>,
    /// The pairs that still touch (those no layers can keep apart).
    pub remaining: usize,
}

/// The most assignments the layer search tries before it settles for the best found.
const MOST_TRIED: usize = 2_000_000;

/// Layers for the links under which the fewest pairs touch (then the fewest layers): every contact
/// that layers can remove is removed where an assignment does it.
///
/// Whether two shapes touch over the run does not depend on their layers, so it is found once for
/// every pair that layers could separate (links that share no joint; a pin and a link it does not
/// join). An assignment gives links that share a joint different layers; a pair of links that touch
/// counts when they share a layer, a pin and a link it touches when the link's layer is within the
/// pin's span (the lowest to the highest layer of the bodies it joins, the ground 0). The search is
/// depth first over the links with layers 1 to one more than the links, lower layers first,
/// bounded by the best found (the count only grows as links are placed).
pub fn suggest_layers(m: &Mechanism, build: &Build, run: Run<'_>) -> Suggestion {
    let index = |body: usize| build.links.iter().position(|l| l.body == body);
    let mut all = Vec::new();
    for (i, a) in build.links.iter().enumerate() {
        for b in &build.links[i + 1..] {
            if !a.meets.iter().any(|j| b.meets.contains(j)) {
                all.push((Part::Link(a.body), Part::Link(b.body)));
            }
        }
    }
    for p in &build.pins {
        let Some(part) = build.part_at(p.joint) else {
            continue;
        };
        for l in &build.links {
            if !p.bodies.contains(&l.body) {
                all.push((part, Part::Link(l.body)));
            }
        }
    }
    let mut search = Search::default();
    for c in clearances_of(m, build, run, all)
        .into_iter()
        .filter(|c| c.contact.is_some())
    {
        match c.pair {
            (Part::Link(a), Part::Link(b)) => search.links.extend(index(a).zip(index(b))),
            (Part::Pin(j) | Part::Block(j), Part::Link(l)) => {
                let pin = &build.pins[j];
                let joined = pin.bodies.iter().filter_map(|&b| index(b)).collect();
                search
                    .pins
                    .extend(index(l).map(|l| (joined, pin.bodies.contains(&0), l)));
            }
            _ => {}
        }
    }
    let n = build.links.len();
    search.adjacent = (0..n)
        .map(|i| {
            (0..i)
                .filter(|&k| {
                    build.links[i]
                        .joints
                        .iter()
                        .any(|j| build.links[k].joints.contains(j))
                })
                .collect()
        })
        .collect();
    let fallback: Vec<u32> = build.links.iter().map(|l| l.layer).collect();
    search.best = (
        search.cost(&fallback, n),
        fallback.iter().copied().max().unwrap_or(0),
        fallback,
    );
    let mut layers = vec![0u32; n];
    search.place(0, n as u32 + 1, &mut layers);
    Suggestion {
        layers: search.best.2,
        remaining: search.best.0,
    }
}

/// The layer search's constraints and its best so far.
#[derive(Debug, Default)]
struct Search {
    /// Per link, the earlier links it shares a joint with.
    adjacent: Vec<Vec<usize>>,
    /// Links that touch when on one layer.
    links: Vec<(usize, usize)>,
    /// Pins that touch a link: (the links the pin joins, whether it joins the ground, the link).
    pins: Vec<(Vec<usize>, bool, usize)>,
    /// (pairs touching, layers used, the layers).
    best: (usize, u32, Vec<u32>),
    tried: usize,
}

impl Search {
    /// The pairs touching among the first `placed` links.
    fn cost(&self, layers: &[u32], placed: usize) -> usize {
        let links = (self.links.iter()).filter(|&&(a, b)| a < placed && b < placed && layers[a] == layers[b]);
        let pins = self.pins.iter().filter(|(joined, ground, l)| {
            if *l >= placed || joined.iter().any(|&k| k >= placed) {
                return false;
            }
            let spans = joined.iter().map(|&k| layers[k]).chain(ground.then_some(0));
            let (lo, hi) = (spans.clone().min().unwrap_or(0), spans.max().unwrap_or(0));
            (lo..=hi).contains(&layers[*l])
        });
        links.count() + pins.count()
    }

    /// Places link `k` and those after it on layers 1 to `most`.
    fn place(&mut self, k: usize, most: u32, layers: &mut [u32]) {
        self.tried += 1;
        let cost = self.cost(layers, k);
        let used = layers[..k].iter().copied().max().unwrap_or(0);
        if self.tried > MOST_TRIED || cost > self.best.0 || (cost == self.best.0 && used >= self.best.1) {
            return;
        }
        if k == layers.len() {
            self.best = (cost, used, layers.to_vec());
            return;
        }
        for layer in 1..=most {
            if self.adjacent[k].iter().any(|&o| layers[o] == layer) {
                continue;
            }
            layers[k] = layer;
            self.place(k + 1, most, layers);
        }
        layers[k] = 0;
    }
}
