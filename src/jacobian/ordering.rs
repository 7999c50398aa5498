//! Vertex orders for greedy coloring (spec §6.4): natural, largest-first (Welsh–Powell),
//! smallest-last (Matula–Beck degeneracy order), incidence-degree and DSATUR (Brélaz). Degrees are
//! weighted by the number of colors each vertex needs (1 for plain coloring, the group size for
//! multicoloring of indistinguishable columns). Bucket queues make smallest-last and
//! incidence-degree linear in the number of edges; DSATUR uses a lazy binary heap.

use super::coloring::{Graph, Order};

/// Vertex order for greedy coloring (`weights[v]` = number of colors vertex `v` needs; degrees are
/// weighted by the neighbours' weights). DSATUR is dynamic and colors while ordering; its order is
/// returned and re-coloring it greedily reproduces its coloring.
pub fn order_vertices(g: &Graph, weights: &[u32], order: Order) -> Vec<u32> {
    let n = g.n();
    let wdeg: Vec<usize> = (0..n)
        .map(|v| {
            g.neighbours(v)
                .iter()
                .map(|&u| weights[u as usize] as usize)
                .sum()
        })
        .collect();
    match order {
        Order::Natural => (0..n as u32).collect(),
        Order::LargestFirst => {
            let mut o: Vec<u32> = (0..n as u32).collect();
            o.sort_by_key(|&v| std::cmp::Reverse(wdeg[v as usize]));
            o
        }
        Order::SmallestLast => smallest_last(g, &wdeg, weights),
        Order::IncidenceDegree => incidence_degree(g, weights),
        Order::Dsatur => dsatur_order(g, weights, &wdeg),
    }
}

/// Bucket queue keyed by a small integer, with O(1) moves (intrusive doubly linked lists).
struct Buckets {
    head: Vec<u32>,
    next: Vec<u32>,
    prev: Vec<u32>,
    key: Vec<usize>,
}

const NIL: u32 = u32::MAX;

impl Buckets {
    fn new(keys: &[usize], max_key: usize) -> Self {
        let n = keys.len();
        let mut b = Self {
            head: vec![NIL; max_key + 1],
            next: vec![NIL; n],
            prev: vec![NIL; n],
            key: keys.to_vec(),
        };
        for v in (0..n).rev() {
            b.push(v as u32);
        }
        b
    }
    fn push(&mut self, v: u32) {
        let k = self.key[v as usize];
        let h = self.head[k];
        self.next[v as usize] = h;
        self.prev[v as usize] = NIL;
        if h != NIL {
            self.prev[h as usize] = v;
        }
        self.head[k] = v;
    }
    fn remove(&mut self, v: u32) {
        let (p, nx) = (self.prev[v as usize], self.next[v as usize]);
        if p != NIL {
            self.next[p as usize] = nx;
        } else {
            self.head[self.key[v as usize]] = nx;
        }
        if nx != NIL {
            self.prev[nx as usize] = p;
        }
    }
    fn rekey(&mut self, v: u32, k: usize) {
        self.remove(v);
        self.key[v as usize] = k;
        self.push(v);
    }
}

/// Smallest-last: repeatedly remove a vertex of minimum (weighted) degree in the remaining graph;
/// color in the reverse removal order.
fn smallest_last(g: &Graph, wdeg: &[usize], weights: &[u32]) -> Vec<u32> {
    let n = g.n();
    let max = wdeg.iter().copied().max().unwrap_or(0);
    let mut b = Buckets::new(wdeg, max);
    let mut removed = vec![false; n];
    let mut out = Vec::with_capacity(n);
    let mut lo = 0usize;
    for _ in 0..n {
        while b.head[lo] == NIL {
            lo += 1;
        }
        let v = b.head[lo];
        b.remove(v);
        removed[v as usize] = true;
        out.push(v);
        for &u in g.neighbours(v as usize) {
            if !removed[u as usize] {
                let k = b.key[u as usize] - weights[v as usize] as usize;
                b.rekey(u, k);
                lo = lo.min(k);
            }
        }
        lo = lo.saturating_sub(0);
    }
    out.reverse();
    out
}

/// Incidence degree: next vertex is one with the most (weighted) already-ordered neighbours.
fn incidence_degree(g: &Graph, weights: &[u32]) -> Vec<u32> {
    let n = g.n();
    let total: usize = weights.iter().map(|&w| w as usize).sum();
    let mut b = Buckets::new(&vec![0; n], total.max(1));
    let mut done = vec![false; n];
    let mut out = Vec::with_capacity(n);
    let mut hi = 0usize;
    for _ in 0..n {
        while b.head[hi] == NIL {
            hi -= 1;
        }
        let v = b.head[hi];
        b.remove(v);
        done[v as usize] = true;
        out.push(v);
        for &u in g.neighbours(v as usize) {
            if !done[u as usize] {
                let k = b.key[u as usize] + weights[v as usize] as usize;
                b.rekey(u, k);
                hi = hi.max(k);
            }
        }
    }
    out
}

/// DSATUR order (Brélaz): repeatedly color the vertex with the most distinct neighbour colors
/// (ties: largest weighted degree), with greedy multicoloring.
fn dsatur_order(g: &Graph, weights: &[u32], wdeg: &[usize]) -> Vec<u32> {
    use std::collections::BinaryHeap;
    let n = g.n();
    let mut colors: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut seen: Vec<Vec<u64>> = vec![Vec::new(); n];
    let mut sat = vec![0usize; n];
    let mut done = vec![false; n];
    let mut heap: BinaryHeap<(usize, usize, std::cmp::Reverse<u32>)> = (0..n)
        .map(|v| (0, wdeg[v], std::cmp::Reverse(v as u32)))
        .collect();
    let mut out = Vec::with_capacity(n);
    let mut forbidden: Vec<u64> = Vec::new();
    while let Some((s, _, std::cmp::Reverse(v))) = heap.pop() {
        let vi = v as usize;
        if done[vi] || s != sat[vi] {
            continue;
        }
        done[vi] = true;
        out.push(v);
        forbidden.clear();
        forbidden.extend_from_slice(&seen[vi]);
        let mut mine = Vec::with_capacity(weights[vi] as usize);
        let mut c = 0usize;
        while mine.len() < weights[vi] as usize {
            let (w, b) = (c / 64, c % 64);
            if w >= forbidden.len() || forbidden[w] & (1 << b) == 0 {
                mine.push(c as u32);
            }
            c += 1;
        }
        for &u in g.neighbours(vi) {
            let ui = u as usize;
            if done[ui] {
                continue;
            }
            let mut changed = false;
            for &c in &mine {
                let (w, b) = (c as usize / 64, c as usize % 64);
                if seen[ui].len() <= w {
                    seen[ui].resize(w + 1, 0);
                }
                if seen[ui][w] & (1 << b) == 0 {
                    seen[ui][w] |= 1 << b;
                    sat[ui] += 1;
                    changed = true;
                }
            }
            if changed {
                heap.push((sat[ui], wdeg[ui], std::cmp::Reverse(u)));
            }
        }
        colors[vi] = mine;
    }
    out
}
