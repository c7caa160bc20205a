//! A spatial hash for fixed-radius neighbour queries: cells of a chosen size hashed into a
//! table of about twice the point count, filled by counting sort, so a rebuild is O(n), memory
//! is O(n) however far the points spread, and nothing is allocated once the count is stable.
//! A bucket may hold points of several cells (hash collisions); queries check real distances.

/// Points bucketed by hashed grid cell.
#[derive(Clone, Debug, Default)]
pub struct SpatialHash {
    cell_size: f64,
    mask: usize,
    /// `bucket_start[b]..bucket_start[b + 1]` indexes `entries` for bucket `b`.
    bucket_start: Vec<u32>,
    entries: Vec<u32>,
    keys: Vec<u32>,
}

#[inline]
fn cell_of(v: f64, inv: f64) -> i64 {
    (v * inv).floor() as i64
}

#[inline]
fn hash_cell(cx: i64, cy: i64, mask: usize) -> usize {
    // Two large odd multipliers (Teschner et al. 2003 use primes in the same role).
    let h = (cx as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (cy as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    ((h ^ (h >> 29)) as usize) & mask
}

impl SpatialHash {
    /// An empty hash with cells of `cell_size` (m); queries should use radii ≤ `cell_size`.
    pub fn new(cell_size: f64) -> Self {
        Self { cell_size: cell_size.max(1e-9), ..Self::default() }
    }

    /// The cell size (m).
    pub fn cell_size(&self) -> f64 {
        self.cell_size
    }

    /// Rebuilds over the points `(x[i], y[i])`.
    pub fn build(&mut self, x: &[f64], y: &[f64]) {
        let n = x.len();
        let buckets = (2 * n).next_power_of_two().max(16);
        self.mask = buckets - 1;
        let inv = 1.0 / self.cell_size;
        self.bucket_start.clear();
        self.bucket_start.resize(buckets + 1, 0);
        self.keys.clear();
        for i in 0..n {
            let key = hash_cell(cell_of(x[i], inv), cell_of(y[i], inv), self.mask) as u32;
            self.keys.push(key);
            self.bucket_start[key as usize + 1] += 1;
        }
        for b in 0..buckets {
            self.bucket_start[b + 1] += self.bucket_start[b];
        }
        self.entries.clear();
        self.entries.resize(n, 0);
        // Fill back to front so each bucket lists its points in increasing index (determinism).
        for i in (0..n).rev() {
            let key = self.keys[i] as usize;
            let slot = &mut self.bucket_start[key + 1];
            *slot -= 1;
            self.entries[*slot as usize] = i as u32;
        }
        // `bucket_start[b + 1]` now holds bucket b's start: shift back into place.
        for b in 0..buckets {
            self.bucket_start[b] = self.bucket_start[b + 1];
        }
        self.bucket_start[buckets] = n as u32;
    }

    /// Calls `visit(j)` for every point index `j` in the 3×3 cells around `(px, py)`; the caller
    /// filters by distance. A point may be visited twice only if two of the nine cells share a
    /// bucket, so visits are deduplicated by checking distinct buckets.
    #[inline]
    pub fn for_each_candidate(&self, px: f64, py: f64, mut visit: impl FnMut(usize)) {
        if self.entries.is_empty() {
            return;
        }
        let inv = 1.0 / self.cell_size;
        let (cx, cy) = (cell_of(px, inv), cell_of(py, inv));
        let mut seen = [usize::MAX; 9];
        let mut count = 0;
        for dy in -1..=1 {
            for dx in -1..=1 {
                let b = hash_cell(cx + dx, cy + dy, self.mask);
                if seen[..count].contains(&b) {
                    continue;
                }
                seen[count] = b;
                count += 1;
                for &j in &self.entries[self.bucket_start[b] as usize..self.bucket_start[b + 1] as usize] {
                    visit(j as usize);
                }
            }
        }
    }
}

/// The smallest distance between any two of the points (m), looking only at pairs closer than
/// `cutoff` (returns `f64::INFINITY` when no pair is that close). O(n) with `hash`.
pub fn min_pair_distance(hash: &mut SpatialHash, x: &[f64], y: &[f64], cutoff: f64) -> f64 {
    // Cells at least `cutoff` wide: every pair closer than that is in neighbouring cells.
    hash.cell_size = hash.cell_size.max(cutoff);
    hash.build(x, y);
    let mut best_sq = cutoff * cutoff;
    let mut found = false;
    for i in 0..x.len() {
        hash.for_each_candidate(x[i], y[i], |j| {
            if j > i {
                let d = (x[j] - x[i]).powi(2) + (y[j] - y[i]).powi(2);
                if d < best_sq {
                    best_sq = d;
                    found = true;
                }
            }
        });
    }
    if found { best_sq.sqrt() } else { f64::INFINITY }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_pair_distance_matches_brute_force() {
        let mut x = Vec::new();
        let mut y = Vec::new();
        let mut s = 99u64;
        for _ in 0..300 {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
            x.push(((s >> 20) % 100_000) as f64 / 100.0 - 500.0);
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
            y.push(((s >> 20) % 100_000) as f64 / 100.0);
        }
        let mut brute = f64::INFINITY;
        for i in 0..x.len() {
            for j in i + 1..x.len() {
                brute = brute.min(((x[j] - x[i]).powi(2) + (y[j] - y[i]).powi(2)).sqrt());
            }
        }
        let mut hash = SpatialHash::new(1.0);
        let got = min_pair_distance(&mut hash, &x, &y, 10.0);
        assert!(brute < 10.0);
        assert_eq!(got, brute);
    }
}
