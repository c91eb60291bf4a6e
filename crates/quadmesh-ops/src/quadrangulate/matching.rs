//! Matching on a general graph: a greedy maximum-weight pass, then
//! maximum-cardinality augmentation with Edmonds' blossom algorithm in tiers
//! of decreasing edge quality.
//!
//! This is a documented approximation of a maximum-weight perfect matching:
//! - the greedy pass takes edges in decreasing weight (a 1/2-approximation
//!   of the maximum weight matching);
//! - each augmentation tier then only uses edges whose weight is at least the
//!   tier's threshold, so unmatched nodes are first matched through good
//!   pairs and only later through poor ones;
//! - within a tier the augmentation is exact for cardinality (Edmonds'
//!   blossom search with union-find bases), so when every tier is allowed to
//!   finish and the last tier admits every edge, the matching is a maximum
//!   cardinality matching, hence perfect whenever a perfect matching exists.
//!
//! A work budget (node expansions) bounds the augmentation on pathological
//! inputs; nodes left free when it runs out are reported as unmatched.

use std::collections::VecDeque;

/// "No node" in the 1-based internal arrays.
const NONE: u32 = 0;

/// An undirected weighted graph edge between nodes `a` and `b` (0-based).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct WeightedEdge {
    pub a: u32,
    pub b: u32,
    pub weight: f64,
}

/// Result of [`match_graph`].
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Matching {
    /// For each node, the node it is matched to.
    pub mate: Vec<Option<u32>>,
    /// Pairs taken by the greedy pass (before augmentation).
    pub greedy_pairs: usize,
    /// Successful augmentations (each adds one pair).
    pub augmentations: usize,
    /// True when the work budget ran out before every free node was tried.
    pub budget_exhausted: bool,
}

/// Greedy maximum-weight matching followed by blossom augmentation, one tier
/// per entry of `tiers` (weight thresholds, tried in order).
/// `budget` caps the node expansions of the whole augmentation phase.
pub(crate) fn match_graph(
    n: usize,
    edges: &[WeightedEdge],
    tiers: &[f64],
    budget: u64,
) -> Matching {
    // ----- greedy pass: heaviest edge first, ties by input order ---------
    let mut order: Vec<u32> = (0..edges.len() as u32).collect();
    order.sort_by(|&i, &j| {
        let (a, b) = (&edges[i as usize], &edges[j as usize]);
        b.weight.total_cmp(&a.weight).then(i.cmp(&j))
    });
    // 1-based mates, 0 = free.
    let mut mate = vec![NONE; n + 1];
    let mut greedy_pairs = 0;
    for &i in &order {
        let e = &edges[i as usize];
        let (a, b) = (e.a + 1, e.b + 1);
        if a != b && mate[a as usize] == NONE && mate[b as usize] == NONE {
            mate[a as usize] = b;
            mate[b as usize] = a;
            greedy_pairs += 1;
        }
    }
    // ----- augmentation tiers ---------------------------------------------
    let mut search = Blossom::new(n, mate);
    let mut left = budget;
    let mut augmentations = 0;
    let mut budget_exhausted = false;
    'tiers: for &threshold in tiers {
        if search.free_count() == 0 {
            break;
        }
        search.set_graph(n, edges, threshold);
        for s in 1..=n as u32 {
            if search.mate[s as usize] != NONE {
                continue;
            }
            match search.augment(s, &mut left) {
                Some(true) => augmentations += 1,
                Some(false) => {}
                None => {
                    budget_exhausted = true;
                    break 'tiers;
                }
            }
        }
    }
    let mate = search.mate[1..]
        .iter()
        .map(|&m| (m != NONE).then(|| m - 1))
        .collect();
    Matching {
        mate,
        greedy_pairs,
        augmentations,
        budget_exhausted,
    }
}

/// Edmonds' blossom search (the union-find formulation), with state reset
/// only on the nodes a search touched so many short searches stay cheap.
struct Blossom {
    mate: Vec<u32>,
    pre: Vec<u32>,
    base: Vec<u32>,
    vis: Vec<u32>,
    col: Vec<u8>,
    stamp: u32,
    queue: VecDeque<u32>,
    touched: Vec<u32>,
    xadj: Vec<u32>,
    adj: Vec<u32>,
}

/// Node colours: unvisited, even (outer), odd (inner).
const WHITE: u8 = 0;
const EVEN: u8 = 1;
const ODD: u8 = 2;

impl Blossom {
    fn new(n: usize, mate: Vec<u32>) -> Self {
        Blossom {
            mate,
            pre: vec![NONE; n + 1],
            base: (0..=n as u32).collect(),
            vis: vec![0; n + 1],
            col: vec![WHITE; n + 1],
            stamp: 0,
            queue: VecDeque::new(),
            touched: Vec::new(),
            xadj: Vec::new(),
            adj: Vec::new(),
        }
    }

    fn free_count(&self) -> usize {
        self.mate[1..].iter().filter(|&&m| m == NONE).count()
    }

    /// Adjacency (CSR, 1-based) of the edges with weight `>= threshold`.
    fn set_graph(&mut self, n: usize, edges: &[WeightedEdge], threshold: f64) {
        let mut deg = vec![0u32; n + 2];
        let keep = |e: &WeightedEdge| e.weight >= threshold && e.a != e.b;
        for e in edges.iter().filter(|e| keep(e)) {
            deg[e.a as usize + 1] += 1;
            deg[e.b as usize + 1] += 1;
        }
        let mut xadj = vec![0u32; n + 2];
        for v in 1..=n {
            xadj[v + 1] = xadj[v] + deg[v];
        }
        let mut fill = xadj.clone();
        let mut adj = vec![NONE; xadj[n + 1] as usize];
        for e in edges.iter().filter(|e| keep(e)) {
            let (a, b) = (e.a + 1, e.b + 1);
            adj[fill[a as usize] as usize] = b;
            fill[a as usize] += 1;
            adj[fill[b as usize] as usize] = a;
            fill[b as usize] += 1;
        }
        self.xadj = xadj;
        self.adj = adj;
    }

    fn find(&mut self, x: u32) -> u32 {
        let mut r = x;
        while self.base[r as usize] != r {
            r = self.base[r as usize];
        }
        let mut y = x;
        while self.base[y as usize] != r {
            let next = self.base[y as usize];
            self.base[y as usize] = r;
            y = next;
        }
        r
    }

    fn touch(&mut self, v: u32) {
        if self.col[v as usize] == WHITE {
            self.touched.push(v);
        }
    }

    /// Lowest common ancestor (as blossom bases) of two even nodes of the
    /// same alternating tree.
    fn lca(&mut self, mut x: u32, mut y: u32) -> u32 {
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.vis.iter_mut().for_each(|v| *v = 0);
            self.stamp = 1;
        }
        loop {
            if x != NONE {
                x = self.find(x);
                if self.vis[x as usize] == self.stamp {
                    return x;
                }
                self.vis[x as usize] = self.stamp;
                x = self.pre[self.mate[x as usize] as usize];
            }
            std::mem::swap(&mut x, &mut y);
        }
    }

    /// Contract the half of the blossom from `x` up to base `p`.
    fn contract(&mut self, mut x: u32, mut y: u32, p: u32) {
        while self.find(x) != p {
            self.pre[x as usize] = y;
            y = self.mate[x as usize];
            if self.col[y as usize] == ODD {
                self.col[y as usize] = EVEN;
                self.queue.push_back(y);
            }
            if self.find(x) == x {
                self.base[x as usize] = p;
            }
            if self.find(y) == y {
                self.base[y as usize] = p;
            }
            x = self.pre[y as usize];
        }
    }

    /// Search an augmenting path from free node `s` and apply it.
    /// `Some(true)`: augmented; `Some(false)`: none exists from `s` in this
    /// graph; `None`: the budget ran out.
    fn augment(&mut self, s: u32, budget: &mut u64) -> Option<bool> {
        for &v in &self.touched {
            let v = v as usize;
            self.base[v] = v as u32;
            self.col[v] = WHITE;
            self.pre[v] = NONE;
        }
        self.touched.clear();
        self.queue.clear();
        self.touch(s);
        self.col[s as usize] = EVEN;
        self.queue.push_back(s);
        while let Some(x) = self.queue.pop_front() {
            if *budget == 0 {
                return None;
            }
            *budget -= 1;
            let (lo, hi) = (self.xadj[x as usize], self.xadj[x as usize + 1]);
            for k in lo..hi {
                let y = self.adj[k as usize];
                if self.find(x) == self.find(y) || self.col[y as usize] == ODD {
                    continue;
                }
                if self.col[y as usize] == WHITE {
                    self.touch(y);
                    self.col[y as usize] = ODD;
                    self.pre[y as usize] = x;
                    let m = self.mate[y as usize];
                    if m == NONE {
                        // Flip the alternating path from y back to the root.
                        let mut u = y;
                        while u != NONE {
                            let pu = self.pre[u as usize];
                            let last = self.mate[pu as usize];
                            self.mate[u as usize] = pu;
                            self.mate[pu as usize] = u;
                            u = last;
                        }
                        return Some(true);
                    }
                    self.touch(m);
                    self.col[m as usize] = EVEN;
                    self.queue.push_back(m);
                } else {
                    let p = self.lca(x, y);
                    self.contract(x, y, p);
                    self.contract(y, x, p);
                }
            }
        }
        Some(false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Maximum matching size by brute force over node subsets.
    fn brute_force(n: usize, edges: &[(u32, u32)]) -> usize {
        let mut best = vec![0usize; 1 << n];
        for mask in 1usize..(1 << n) {
            let v = mask.trailing_zeros() as usize;
            let rest = mask & !(1 << v);
            let mut b = best[rest];
            for &(a, c) in edges {
                let (a, c) = (a as usize, c as usize);
                let w = if a == v {
                    c
                } else if c == v {
                    a
                } else {
                    continue;
                };
                if w != v && rest & (1 << w) != 0 {
                    b = b.max(1 + best[rest & !(1 << w)]);
                }
            }
            best[mask] = b;
        }
        best[(1 << n) - 1]
    }

    fn check(n: usize, edges: &[(u32, u32, f64)], tiers: &[f64]) -> Matching {
        let g: Vec<WeightedEdge> = edges
            .iter()
            .map(|&(a, b, weight)| WeightedEdge { a, b, weight })
            .collect();
        let m = match_graph(n, &g, tiers, u64::MAX);
        for (v, &w) in m.mate.iter().enumerate() {
            if let Some(w) = w {
                assert_eq!(m.mate[w as usize], Some(v as u32), "mates are symmetric");
                let joined = edges
                    .iter()
                    .any(|&(a, b, _)| (a as usize, b) == (v, w) || (b as usize, a) == (v, w));
                assert!(joined, "v{v}-v{w} is not an edge");
            }
        }
        m
    }

    fn size(m: &Matching) -> usize {
        m.mate.iter().filter(|m| m.is_some()).count() / 2
    }

    #[test]
    fn augmenting_path_through_two_blossoms() {
        // Two 5-cycles whose bases a and a' are free after the greedy pass
        // (it takes the heavy b=c, d=e, b'=c', d'=e'), joined by b-b'. The
        // only augmenting path, a-e=d-c=b-b'=c'-d'=e'-a', leaves each cycle
        // through the vertex a plain alternating search labels odd (via
        // a-b), so it is found only with blossom contraction.
        //        a               a'
        //      /   \           /   \
        //     e     b ------- b'    e'
        //     ‖     ‖         ‖     ‖
        //     d --- c         c' -- d'
        let mut edges = Vec::new();
        for k in [0u32, 5] {
            let (a, b, c, d, e) = (k, k + 1, k + 2, k + 3, k + 4);
            edges.extend([
                (a, b, 0.1),
                (b, c, 0.9),
                (c, d, 0.1),
                (d, e, 0.9),
                (e, a, 0.1),
            ]);
        }
        edges.push((1, 6, 0.1));
        let m = check(10, &edges, &[f64::NEG_INFINITY]);
        assert_eq!(m.greedy_pairs, 4);
        assert_eq!(m.augmentations, 1);
        assert_eq!(size(&m), 5);
        assert_eq!(m.mate[1], Some(6));
    }

    #[test]
    fn tiers_keep_bad_edges_for_last() {
        // Path 0-1-2-3 with a poor middle edge: the good tier cannot match
        // anything more, the last tier can.
        let e = [(0, 1, 0.2), (1, 2, 0.9), (2, 3, 0.2)];
        let m = check(4, &e, &[0.5]);
        assert_eq!(size(&m), 1);
        let m = check(4, &e, &[0.5, f64::NEG_INFINITY]);
        assert_eq!(size(&m), 2);
    }

    proptest! {
        #[test]
        fn matching_is_maximum(
            n in 1usize..13,
            raw in proptest::collection::vec((0u32..13, 0u32..13, 0.0f64..1.0), 0..40),
        ) {
            let edges: Vec<(u32, u32, f64)> = raw
                .into_iter()
                .filter(|&(a, b, _)| (a as usize) < n && (b as usize) < n && a != b)
                .collect();
            let m = check(n, &edges, &[0.5, f64::NEG_INFINITY]);
            let plain: Vec<(u32, u32)> = edges.iter().map(|&(a, b, _)| (a, b)).collect();
            prop_assert_eq!(size(&m), brute_force(n, &plain));
        }
    }
}
