//! Spatial sorting for incremental insertion: a 3D Hilbert curve key and a biased randomized
//! insertion order (BRIO).
//!
//! Hilbert key: coordinates are quantized to 21 bits per axis in the bounding box; the quantized
//! triple is converted to the "transposed" Hilbert form by Skilling's transform (J. Skilling,
//! "Programming the Hilbert curve", AIP Conf. Proc. 707, 2004) and its bits are interleaved into a
//! 63-bit key. Consecutive keys are face-adjacent cells, so consecutive points are close.
//!
//! BRIO (Amenta, Choi, Rote 2003): after a seeded shuffle the points are split into rounds of sizes
//! …, n/8, n/4, n/2 (the last round is the largest); each round is sorted along the curve. Rounds
//! keep the expected cavity size of randomized insertion while the curve order keeps point location
//! walks short.

use rand::{RngCore, SeedableRng};

const BITS: u32 = 21;

/// Hilbert key of a point with integer coordinates in `0..2^21`.
pub fn hilbert_key(mut x: [u32; 3]) -> u64 {
    let m = 1u32 << (BITS - 1);
    // Inverse undo of the excess work.
    let mut q = m;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    // Gray encode.
    x[1] ^= x[0];
    x[2] ^= x[1];
    let mut t = 0;
    let mut q = m;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    for v in &mut x {
        *v ^= t;
    }
    // Interleave: bit b of x[0], x[1], x[2] (most significant first).
    let mut key = 0u64;
    for b in (0..BITS).rev() {
        for v in &x {
            key = (key << 1) | u64::from((v >> b) & 1);
        }
    }
    key
}

/// Quantizer of a bounding box to the 21-bit Hilbert grid.
#[derive(Clone, Copy, Debug)]
pub struct Quantizer {
    lo: [f64; 3],
    scale: f64,
}

impl Quantizer {
    /// Bounding box of `points` (a cube of the largest extent, so the curve is not distorted).
    pub fn new(points: &[[f64; 3]]) -> Self {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in points {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let ext = (0..3).map(|k| hi[k] - lo[k]).fold(0.0f64, f64::max);
        let cells = f64::from((1u32 << BITS) - 1);
        let scale = if ext > 0.0 && ext.is_finite() {
            cells / ext
        } else {
            0.0
        };
        Self { lo, scale }
    }

    /// Hilbert key of a point.
    #[inline]
    pub fn key(&self, p: &[f64; 3]) -> u64 {
        let max = f64::from((1u32 << BITS) - 1);
        let q = |k: usize| ((p[k] - self.lo[k]) * self.scale).clamp(0.0, max) as u32;
        hilbert_key([q(0), q(1), q(2)])
    }
}

/// Indices of `points` in Hilbert-curve order (ties by index, so the order is deterministic).
pub fn hilbert_order(points: &[[f64; 3]]) -> Vec<u32> {
    let q = Quantizer::new(points);
    let mut keyed: Vec<(u64, u32)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| (q.key(p), i as u32))
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// Indices of `tets` in the order of their vertex centroids along the Hilbert curve of the box of
/// `points` — the curve [`hilbert_order`] sorts the nodes by, so a run over the tets in this order
/// walks the node arrays forwards (ties by index: deterministic).
pub fn tet_order(points: &[[f64; 3]], tets: &[[u32; 4]]) -> Vec<u32> {
    let q = Quantizer::new(points);
    let mut keyed: Vec<(u64, u32)> = tets
        .iter()
        .enumerate()
        .map(|(t, tet)| {
            let c: [f64; 3] = std::array::from_fn(|k| {
                0.25 * tet.iter().map(|&v| points[v as usize][k]).sum::<f64>()
            });
            (q.key(&c), t as u32)
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, t)| t).collect()
}

/// Biased randomized insertion order: seeded shuffle, rounds of doubling size, each round sorted
/// along the Hilbert curve. Deterministic for a given `seed`.
pub fn brio_order(points: &[[f64; 3]], seed: u64) -> Vec<u32> {
    let n = points.len();
    let q = Quantizer::new(points);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut order: Vec<u32> = (0..n as u32).collect();
    // Fisher–Yates with an explicit, portable bounded draw.
    for i in (1..n).rev() {
        let j = (rng.next_u64() % (i as u64 + 1)) as usize;
        order.swap(i, j);
    }
    let mut keys: Vec<(u64, u32)> = order
        .iter()
        .map(|&i| (q.key(&points[i as usize]), i))
        .collect();
    // Rounds: [0, n/2^k) … [n/4, n/2), [n/2, n); the first round has at most ~64 points.
    let mut end = n;
    while end > 0 {
        let start = if end <= 64 { 0 } else { end / 2 };
        keys[start..end].sort_unstable();
        end = start;
    }
    keys.into_iter().map(|(_, i)| i).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_curve_visits_face_adjacent_cells() {
        // On a 2^21 grid restricted to the 8x8x8 corner block, keys 0..512 are a Hamiltonian path of
        // face-adjacent cells (the defining property of a Hilbert curve).
        let mut cells = Vec::new();
        for x in 0..8u32 {
            for y in 0..8u32 {
                for z in 0..8u32 {
                    cells.push((hilbert_key([x, y, z]), [x, y, z]));
                }
            }
        }
        cells.sort();
        for (k, w) in cells.windows(2).enumerate() {
            assert_eq!(w[0].0, k as u64);
            let d: u32 = (0..3).map(|i| w[0].1[i].abs_diff(w[1].1[i])).sum();
            assert_eq!(
                d, 1,
                "cells {:?} and {:?} are not face-adjacent",
                w[0].1, w[1].1
            );
        }
    }

    #[test]
    fn brio_is_a_permutation() {
        let pts: Vec<[f64; 3]> = (0..1000)
            .map(|i| [(i % 10) as f64, ((i / 10) % 10) as f64, (i / 100) as f64])
            .collect();
        let mut o = brio_order(&pts, 1);
        o.sort();
        assert_eq!(o, (0..1000).collect::<Vec<u32>>());
    }
}
