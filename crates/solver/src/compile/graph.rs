//! Loop finding: a minimum cycle basis of the joint graph, whose edges are the link vectors.
//!
//! Horton's method: every cycle of a minimum basis is, for some vertex v and edge (x, y), the shortest
//! path v → x, the edge, and the shortest path y → v. Those candidates are sorted by length and kept
//! when independent of the ones kept so far (Gaussian elimination over GF(2) on edge bitsets), until
//! there are E − V + C of them. Short loops carry few unknowns, which is what lets the plan solve
//! dyad by dyad. Very large graphs fall back to the fundamental cycles of a breadth-first tree.

use std::collections::VecDeque;

use crate::system::{Loop, LoopSystem, Role, Term, VectorId};

/// The work (vertices and edges visited by the candidates' searches) after which Horton's method
/// gives way to the fundamental cycles: graphs whose loops are long (one big polygon) would take
/// time quadratic in their size to search.
const HORTON_WORK: usize = 20_000_000;

type Bits = Vec<u64>;

fn bit_set(b: &mut Bits, i: usize) {
    b[i / 64] ^= 1 << (i % 64);
}

fn bit_get(b: &Bits, i: usize) -> bool {
    b[i / 64] >> (i % 64) & 1 == 1
}

/// The lowest set bit at or above `from`.
fn lowest_bit_from(b: &Bits, from: usize) -> Option<usize> {
    let first = from / 64;
    let head = b.get(first)? & (!0u64 << (from % 64));
    if head != 0 {
        return Some(first * 64 + head.trailing_zeros() as usize);
    }
    b[first + 1..]
        .iter()
        .enumerate()
        .find(|(_, w)| **w != 0)
        .map(|(k, w)| (first + 1 + k) * 64 + w.trailing_zeros() as usize)
}

/// One vertex of each connected component.
fn component_roots(adjacency: &[Vec<(usize, usize)>]) -> Vec<usize> {
    let mut seen = vec![false; adjacency.len()];
    let mut roots = Vec::new();
    let mut stack = Vec::new();
    for v in 0..adjacency.len() {
        if seen[v] {
            continue;
        }
        roots.push(v);
        seen[v] = true;
        stack.push(v);
        while let Some(x) = stack.pop() {
            for &(w, _) in &adjacency[x] {
                if !seen[w] {
                    seen[w] = true;
                    stack.push(w);
                }
            }
        }
    }
    roots
}

struct Bfs {
    parent_edge: Vec<usize>,
    parent: Vec<usize>,
    dist: Vec<usize>,
}

const NONE: usize = usize::MAX;

/// A breadth-first forest: one tree from each of `roots` (over the vertices the earlier trees did not
/// reach).
fn bfs(roots: &[usize], adjacency: &[Vec<(usize, usize)>]) -> Bfs {
    let n = adjacency.len();
    let mut t = Bfs {
        parent_edge: vec![NONE; n],
        parent: vec![NONE; n],
        dist: vec![NONE; n],
    };
    for &root in roots {
        t.dist[root] = 0;
        let mut queue = VecDeque::from([root]);
        while let Some(v) = queue.pop_front() {
            for &(w, e) in &adjacency[v] {
                if t.dist[w] == NONE {
                    t.dist[w] = t.dist[v] + 1;
                    t.parent[w] = v;
                    t.parent_edge[w] = e;
                    queue.push_back(w);
                }
            }
        }
    }
    t
}

/// Finds independent cycles of the graph with `n` vertices and `edges` (tail, head), shortest first.
/// Each cycle is returned as (edge, sign) in traversal order, sign +1 when the edge is walked from its
/// tail to its head. A walk starts at a vertex marked `start_pref` when it has one, leaving along an edge
/// not marked `edge_late` first.
pub(crate) fn cycle_basis(
    n: usize,
    edges: &[(usize, usize)],
    start_pref: &[bool],
    edge_late: &[bool],
) -> Vec<Vec<(usize, f64)>> {
    let m = edges.len();
    let mut adjacency: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n];
    for (e, &(a, b)) in edges.iter().enumerate() {
        adjacency[a].push((b, e));
        adjacency[b].push((a, e));
    }
    // Rank of the cycle space: E − V + C.
    let components = component_roots(&adjacency);
    let rank = (m + components.len()).saturating_sub(n);
    if rank == 0 {
        return Vec::new();
    }
    // Horton's candidates in rounds of growing length, (lo, hi], each from breadth-first searches cut
    // off at depth hi − 1: a mechanism's loops are short, so the first round or two usually reach
    // the rank and the searches stay local, instead of every vertex's whole tree and every candidate
    // of every length (quadratic in time, and in memory for their bit sets). Within and across the
    // rounds candidates are taken in order of (length, bit set), exactly as one sorted list would be.
    let mut basis = Basis {
        rows: std::collections::HashMap::new(),
        chosen: Vec::new(),
        rank,
    };
    let mut search = Search::new(n, m.div_ceil(64));
    let (mut lo, mut hi) = (0usize, 4usize);
    loop {
        let mut candidates: Vec<(usize, Bits)> = Vec::new();
        for root in 0..n {
            search.candidates_from(root, (lo, hi), &adjacency, edges, &mut candidates);
            if search.work > HORTON_WORK {
                return fundamental_cycles(edges, &adjacency, &components, start_pref, edge_late, rank);
            }
        }
        candidates.sort();
        candidates.dedup();
        basis.take(candidates);
        // A simple cycle has at most n edges.
        if basis.chosen.len() == rank || hi > n {
            break;
        }
        (lo, hi) = (hi, 2 * hi);
    }
    basis
        .chosen
        .iter()
        .map(|bits| walk(bits, edges, start_pref, edge_late))
        .collect()
}

/// The breadth-first searches of Horton's candidates, their buffers kept from root to root (reset
/// over the vertices each search touched), and the work done so far.
struct Search {
    dist: Vec<usize>,
    parent: Vec<usize>,
    parent_edge: Vec<usize>,
    mark: Vec<usize>,
    stamp: usize,
    touched: Vec<usize>,
    words: usize,
    work: usize,
}

impl Search {
    fn new(n: usize, words: usize) -> Search {
        Search {
            dist: vec![NONE; n],
            parent: vec![NONE; n],
            parent_edge: vec![NONE; n],
            mark: vec![NONE; n],
            stamp: 0,
            touched: Vec::new(),
            words,
            work: 0,
        }
    }

    /// The candidates of length in (lo, hi] through `root`: a breadth-first tree from the root to
    /// depth hi − 1, and each edge (x, y) off the tree whose paths to the root meet only there.
    fn candidates_from(
        &mut self,
        root: usize,
        (lo, hi): (usize, usize),
        adjacency: &[Vec<(usize, usize)>],
        edges: &[(usize, usize)],
        out: &mut Vec<(usize, Bits)>,
    ) {
        self.touched.clear();
        self.dist[root] = 0;
        self.touched.push(root);
        let mut head = 0;
        while head < self.touched.len() {
            let v = self.touched[head];
            head += 1;
            self.work += 1 + adjacency[v].len();
            if self.dist[v] + 1 >= hi {
                continue;
            }
            for &(w, e) in &adjacency[v] {
                if self.dist[w] == NONE {
                    self.dist[w] = self.dist[v] + 1;
                    self.parent[w] = v;
                    self.parent_edge[w] = e;
                    self.touched.push(w);
                }
            }
        }
        for i in 0..self.touched.len() {
            let x = self.touched[i];
            for &(y, e) in &adjacency[x] {
                // Each edge once, from its tail.
                if edges[e].0 != x || x == y || self.dist[y] == NONE {
                    continue;
                }
                let len = self.dist[x] + self.dist[y] + 1;
                if len <= lo || len > hi || self.parent_edge[x] == e || self.parent_edge[y] == e {
                    continue;
                }
                if let Some(bits) = self.cycle(root, x, y, e) {
                    out.push((len, bits));
                }
            }
        }
        for &v in &self.touched {
            self.dist[v] = NONE;
            self.parent[v] = NONE;
            self.parent_edge[v] = NONE;
        }
    }

    /// The edges of the cycle root → x, the edge e, y → root, when the paths x → root and y → root
    /// meet only at the root.
    fn cycle(&mut self, root: usize, x: usize, y: usize, e: usize) -> Option<Bits> {
        self.stamp += 1;
        let mut v = x;
        while v != root {
            self.mark[v] = self.stamp;
            v = self.parent[v];
        }
        let mut v = y;
        while v != root {
            if self.mark[v] == self.stamp {
                return None;
            }
            v = self.parent[v];
        }
        let mut bits = vec![0u64; self.words];
        bit_set(&mut bits, e);
        for start in [x, y] {
            let mut v = start;
            while v != root {
                bit_set(&mut bits, self.parent_edge[v]);
                v = self.parent[v];
            }
        }
        Some(bits)
    }
}

/// The cycles kept so far, reduced to echelon form by pivot (each row's lowest edge), until there
/// are `rank` of them.
struct Basis {
    rows: std::collections::HashMap<usize, Bits>,
    chosen: Vec<Bits>,
    rank: usize,
}

impl Basis {
    /// Independent candidates, shortest first: each is reduced by the rows whose pivots it holds,
    /// lowest first (a row changes only edges above its pivot), until it vanishes (dependent) or
    /// its lowest edge is no row's pivot (independent: a new row). Cycles are sparse, so this
    /// touches a few rows, not all of them.
    fn take(&mut self, candidates: Vec<(usize, Bits)>) {
        for (_, cand) in candidates {
            let mut c = cand.clone();
            let mut from = 0;
            let pivot = loop {
                match lowest_bit_from(&c, from) {
                    None => break None,
                    Some(p) => match self.rows.get(&p) {
                        Some(row) => {
                            for (a, b) in c.iter_mut().zip(row) {
                                *a ^= *b;
                            }
                            from = p + 1;
                        }
                        None => break Some(p),
                    },
                }
            };
            if let Some(p) = pivot {
                self.rows.insert(p, c);
                self.chosen.push(cand);
                if self.chosen.len() == self.rank {
                    break;
                }
            }
        }
    }
}

/// For graphs too large for Horton's candidates: the fundamental cycles of a breadth-first forest
/// (one tree per component, from its root), each non-tree edge closed through the lowest common
/// ancestor of its ends. They are independent by construction (each holds one non-tree edge), so no
/// elimination is needed, and the work is the sum of the cycles' lengths — near-linear for the
/// chains and ladders mechanisms are, where bit sets of every edge and an elimination over them would
/// be quadratic. Shortest first, as Horton's are.
fn fundamental_cycles(
    edges: &[(usize, usize)],
    adjacency: &[Vec<(usize, usize)>],
    roots: &[usize],
    start_pref: &[bool],
    edge_late: &[bool],
    rank: usize,
) -> Vec<Vec<(usize, f64)>> {
    let t = bfs(roots, adjacency);
    let mut cycles: Vec<Vec<usize>> = Vec::new();
    for (e, &(x, y)) in edges.iter().enumerate() {
        if x == y || t.dist[x] == NONE || t.dist[y] == NONE || t.parent_edge[x] == e || t.parent_edge[y] == e
        {
            continue;
        }
        let mut members = vec![e];
        let (mut a, mut b) = (x, y);
        while t.dist[a] > t.dist[b] {
            members.push(t.parent_edge[a]);
            a = t.parent[a];
        }
        while t.dist[b] > t.dist[a] {
            members.push(t.parent_edge[b]);
            b = t.parent[b];
        }
        while a != b {
            members.push(t.parent_edge[a]);
            members.push(t.parent_edge[b]);
            a = t.parent[a];
            b = t.parent[b];
        }
        cycles.push(members);
    }
    cycles.sort_by_key(Vec::len);
    cycles.truncate(rank);
    cycles
        .into_iter()
        .map(|mut members| {
            members.sort_unstable();
            walk_members(&members, edges, start_pref, edge_late)
        })
        .collect()
}

/// Orders the edges of one simple cycle into a walk.
fn walk(bits: &Bits, edges: &[(usize, usize)], start_pref: &[bool], edge_late: &[bool]) -> Vec<(usize, f64)> {
    let members: Vec<usize> = (0..edges.len()).filter(|&e| bit_get(bits, e)).collect();
    walk_members(&members, edges, start_pref, edge_late)
}

/// Orders `members`, the edges of one simple cycle in increasing order, into a walk.
fn walk_members(
    members: &[usize],
    edges: &[(usize, usize)],
    start_pref: &[bool],
    edge_late: &[bool],
) -> Vec<(usize, f64)> {
    let vertices: Vec<usize> = {
        let mut v: Vec<usize> = members.iter().flat_map(|&e| [edges[e].0, edges[e].1]).collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let start = vertices
        .iter()
        .copied()
        .find(|&v| start_pref.get(v).copied().unwrap_or(false))
        .or_else(|| vertices.first().copied())
        .unwrap_or(0);
    let mut used = vec![false; members.len()];
    let mut out = Vec::with_capacity(members.len());
    let mut at = start;
    for _ in 0..members.len() {
        let next = (0..members.len())
            .filter(|&k| !used[k] && (edges[members[k]].0 == at || edges[members[k]].1 == at))
            .min_by_key(|&k| (edge_late.get(members[k]).copied().unwrap_or(false), members[k]));
        let Some(k) = next else { break };
        used[k] = true;
        let e = members[k];
        let (a, b) = edges[e];
        if a == at {
            out.push((e, 1.0));
            at = b;
        } else {
            out.push((e, -1.0));
            at = a;
        }
    }
    out
}

/// The loops of a system's joint graph, named L1, L2, … in the order found (shortest first).
pub(crate) fn find_loops(system: &LoopSystem) -> Vec<Loop> {
    let edges: Vec<(usize, usize)> = system
        .vectors
        .iter()
        .map(|v| (v.from.map_or(0, |j| j.0), v.to.map_or(0, |j| j.0)))
        .collect();
    let ground: Vec<bool> = system.joints.iter().map(|j| j.ground).collect();
    let late: Vec<bool> = system
        .vectors
        .iter()
        .map(|v| matches!(v.role, Role::Ground))
        .collect();
    cycle_basis(system.joints.len(), &edges, &ground, &late)
        .into_iter()
        .enumerate()
        .map(|(k, cycle)| Loop {
            name: format!("{}", k + 1),
            terms: cycle
                .into_iter()
                .map(|(vector, sign)| Term {
                    sign,
                    vector: VectorId(vector),
                })
                .collect(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_bar_is_one_loop_of_four() {
        // O2=0, O4=1, A=2, B=3: ground O2-O4, crank O2-A, coupler A-B, rocker O4-B.
        let edges = [(0, 1), (0, 2), (2, 3), (1, 3)];
        let loops = cycle_basis(
            4,
            &edges,
            &[true, true, false, false],
            &[true, false, false, false],
        );
        assert_eq!(loops, vec![vec![(1, 1.0), (2, 1.0), (3, -1.0), (0, -1.0)]]);
    }

    #[test]
    fn two_triangles_sharing_an_edge_give_the_two_short_loops() {
        // 0-1-2 and 1-2-3 share edge 1-2; the 4-cycle 0-1-3-2 must not be chosen.
        let edges = [(0, 1), (1, 2), (2, 0), (1, 3), (3, 2)];
        let loops = cycle_basis(4, &edges, &[false; 4], &[false; 5]);
        assert_eq!(loops.len(), 2);
        assert!(loops.iter().all(|l| l.len() == 3));
    }

    #[test]
    fn a_tree_has_no_loops() {
        assert!(cycle_basis(3, &[(0, 1), (1, 2)], &[false; 3], &[false; 2]).is_empty());
    }
}
