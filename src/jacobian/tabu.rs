//! Tabu search that removes colors from a proper coloring (TabuCol; Hertz & de Werra 1987, with the
//! dynamic tenure of Galinier & Hao 1999).
//!
//! Given a proper $k$-coloring, drop the last color class, move its vertices to the color with the
//! fewest conflicts, and minimize the number of conflicting edges over single-vertex recolorings:
//! each iteration applies the best move (vertex in conflict, new color) that is not tabu (or that
//! beats the best conflict count seen, aspiration); the reverse move is tabu for
//! $0.6\,|\text{conflicts}| + U\{0..9\}$ iterations. Reaching zero conflicts gives a proper
//! $(k-1)$-coloring and the search repeats; an iteration budget bounds the total work. The result
//! is never worse than the input. Seeded, hence reproducible.

use super::coloring::Graph;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Tries to lower the number of colors of a proper coloring `colors` (values `0..k`) of `g` within
/// `budget` tabu iterations in total. Returns a proper coloring with at most `k` colors.
pub fn tabu_reduce(g: &Graph, colors: Vec<u32>, budget: usize, seed: u64) -> Vec<u32> {
    let n = g.n();
    if n == 0 {
        return colors;
    }
    let mut best = colors;
    let mut k = best.iter().copied().max().map_or(0, |m| m as usize + 1);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut spent = 0usize;
    while k > 1 && spent < budget {
        let target = k - 1;
        // Initial assignment: the dropped class moves to its least conflicting color.
        let mut col = best.clone();
        for v in 0..n {
            if col[v] as usize >= target {
                let mut count = vec![0usize; target];
                for &u in g.neighbours(v) {
                    let c = col[u as usize] as usize;
                    if c < target {
                        count[c] += 1;
                    }
                }
                col[v] = (0..target).min_by_key(|&c| count[c]).unwrap_or(0) as u32;
            }
        }
        match tabu_search(g, &mut col, target, budget - spent, &mut rng) {
            (true, used) => {
                spent += used;
                best = col;
                k = target;
            }
            (false, _) => break,
        }
    }
    best
}

/// Minimizes conflicts of `col` with `k` colors; returns (proper coloring found, iterations used).
fn tabu_search(
    g: &Graph,
    col: &mut [u32],
    k: usize,
    budget: usize,
    rng: &mut ChaCha8Rng,
) -> (bool, usize) {
    let n = g.n();
    // gamma[v*k + c]: neighbours of v colored c.
    let mut gamma = vec![0u32; n * k];
    for v in 0..n {
        for &u in g.neighbours(v) {
            gamma[v * k + col[u as usize] as usize] += 1;
        }
    }
    let mut conflicts: i64 = (0..n)
        .map(|v| gamma[v * k + col[v] as usize] as i64)
        .sum::<i64>()
        / 2;
    // Set of conflicting vertices with O(1) insert/remove.
    let mut pos = vec![usize::MAX; n];
    let mut set: Vec<u32> = Vec::new();
    let update =
        |v: usize, gamma: &[u32], col: &[u32], pos: &mut Vec<usize>, set: &mut Vec<u32>| {
            let bad = gamma[v * k + col[v] as usize] > 0;
            if bad && pos[v] == usize::MAX {
                pos[v] = set.len();
                set.push(v as u32);
            } else if !bad && pos[v] != usize::MAX {
                let i = pos[v];
                let last = *set.last().expect("non-empty");
                set.swap_remove(i);
                if last as usize != v {
                    pos[last as usize] = i;
                }
                pos[v] = usize::MAX;
            }
        };
    for v in 0..n {
        update(v, &gamma, col, &mut pos, &mut set);
    }
    let mut tabu = vec![0usize; n * k];
    let mut best_conf = conflicts;
    let mut it = 0usize;
    while conflicts > 0 && it < budget {
        it += 1;
        let mut best_delta = i64::MAX;
        let mut best_move = (usize::MAX, 0usize);
        let mut ties = 0u32;
        for &v in &set {
            let v = v as usize;
            let cv = col[v] as usize;
            let here = gamma[v * k + cv] as i64;
            for c in 0..k {
                if c == cv {
                    continue;
                }
                let delta = gamma[v * k + c] as i64 - here;
                let allowed = tabu[v * k + c] < it || conflicts + delta < best_conf;
                if !allowed {
                    continue;
                }
                if delta < best_delta {
                    best_delta = delta;
                    best_move = (v, c);
                    ties = 1;
                } else if delta == best_delta {
                    ties += 1;
                    if rng.random_range(0..ties) == 0 {
                        best_move = (v, c);
                    }
                }
            }
        }
        if best_move.0 == usize::MAX {
            continue;
        }
        let (v, c) = best_move;
        let old = col[v] as usize;
        col[v] = c as u32;
        conflicts += best_delta;
        tabu[v * k + old] = it + (0.6 * conflicts as f64) as usize + rng.random_range(0..10);
        for &u in g.neighbours(v) {
            let u = u as usize;
            gamma[u * k + old] -= 1;
            gamma[u * k + c] += 1;
            update(u, &gamma, col, &mut pos, &mut set);
        }
        update(v, &gamma, col, &mut pos, &mut set);
        best_conf = best_conf.min(conflicts);
    }
    (conflicts == 0, it)
}
