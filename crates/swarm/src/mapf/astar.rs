//! Space-time A* for one agent among constraints (CBS) or reservations (prioritized planning).

use super::instance::MapfGrid;
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};
use std::hash::{BuildHasherDefault, Hasher};

/// A fast, deterministic hasher for integer keys (FxHash's multiply-rotate).
#[derive(Default, Clone, Copy)]
pub(crate) struct FxHasher(u64);

impl Hasher for FxHasher {
    #[inline]
    fn finish(&self) -> u64 {
        self.0
    }
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    #[inline]
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    #[inline]
    fn write_u32(&mut self, i: u32) {
        self.write_u64(u64::from(i));
    }
    #[inline]
    fn write_usize(&mut self, i: usize) {
        self.write_u64(i as u64);
    }
}

/// `HashMap` with [`FxHasher`].
pub(crate) type FxMap<K, V> = HashMap<K, V, BuildHasherDefault<FxHasher>>;

/// What a low-level search must respect.
pub(crate) trait SpaceTime {
    /// Whether moving `from → to`, arriving at time `t`, is forbidden (vertex or edge).
    fn blocked(&self, from: u32, to: u32, t: u32) -> bool;
    /// The earliest time the agent may reach its goal and stay there forever.
    fn earliest_finish(&self, goal: u32) -> u32;
    /// Soft cost of the move (conflicts with other agents' paths; used to break ties).
    fn conflicts(&self, _from: u32, _to: u32, _t: u32) -> u32 {
        0
    }
    /// No constraint or reservation exists after this time (the search is static beyond it).
    fn horizon(&self) -> u32;
}

#[derive(Clone, Copy)]
struct Node {
    cell: u32,
    t: u32,
    g: u32,
    parent: u32,
    conflicts: u32,
}

#[derive(PartialEq, Eq)]
struct Open {
    f: u32,
    conflicts: u32,
    g: u32,
    index: u32,
}

impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        // Min-heap on f, then fewer conflicts, then deeper (larger g), then insertion order.
        o.f.cmp(&self.f).then(o.conflicts.cmp(&self.conflicts)).then(self.g.cmp(&o.g)).then(o.index.cmp(&self.index))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Finds a shortest path (fewest soft conflicts among those) from `start` to `goal` in space
/// and time; `heuristic` is the true static distance to `goal`. `None` when no path exists
/// before `horizon() + cells` steps or `max_expansions` is exceeded.
pub(crate) fn space_time_astar(
    grid: &MapfGrid,
    start: u32,
    goal: u32,
    heuristic: &[u32],
    rules: &impl SpaceTime,
    max_expansions: usize,
) -> Option<Vec<u32>> {
    let h0 = heuristic[start as usize];
    if h0 == u32::MAX {
        return None;
    }
    let earliest = rules.earliest_finish(goal);
    let limit = rules.horizon() + grid.cell_count() as u32 + 1;
    let mut nodes: Vec<Node> = Vec::new();
    let mut best: FxMap<(u32, u32), (u32, u32)> = FxMap::default();
    let mut open = BinaryHeap::new();
    nodes.push(Node { cell: start, t: 0, g: 0, parent: u32::MAX, conflicts: 0 });
    open.push(Open { f: h0.max(earliest), conflicts: 0, g: 0, index: 0 });
    best.insert((start, 0), (0, 0));
    let mut expansions = 0;
    while let Some(Open { index, .. }) = open.pop() {
        let node = nodes[index as usize];
        let key_t = if node.t > rules.horizon() { rules.horizon() + 1 } else { node.t };
        if let Some(&best_here) = best.get(&(node.cell, key_t))
            && best_here < (node.g, node.conflicts)
        {
            // A better entry reached this state after this one was queued.
            continue;
        }
        if node.cell == goal && node.t >= earliest {
            let mut path = Vec::with_capacity(node.t as usize + 1);
            let mut i = index;
            while i != u32::MAX {
                path.push(nodes[i as usize].cell);
                i = nodes[i as usize].parent;
            }
            path.reverse();
            return Some(path);
        }
        expansions += 1;
        if expansions > max_expansions || node.t >= limit {
            if expansions > max_expansions {
                return None;
            }
            continue;
        }
        let t = node.t + 1;
        // Beyond the horizon time no longer matters: collapse all later times onto one layer
        // (waiting there is pointless), so the search stays finite.
        let static_layer = node.t > rules.horizon();
        let moves = std::iter::once(node.cell).chain(grid.neighbours(node.cell));
        for next in moves {
            if static_layer && next == node.cell {
                continue;
            }
            if rules.blocked(node.cell, next, t) {
                continue;
            }
            let h = heuristic[next as usize];
            if h == u32::MAX {
                continue;
            }
            let g = node.g + 1;
            let conflicts = node.conflicts + rules.conflicts(node.cell, next, t);
            let key_t = if static_layer { rules.horizon() + 1 } else { t };
            let key = (next, key_t);
            match best.get(&key) {
                Some(&(bg, bc)) if bg < g || (bg == g && bc <= conflicts) => continue,
                _ => {}
            }
            best.insert(key, (g, conflicts));
            let f = (g + h).max(earliest);
            nodes.push(Node { cell: next, t, g, parent: index, conflicts });
            open.push(Open { f, conflicts, g, index: (nodes.len() - 1) as u32 });
        }
    }
    None
}
