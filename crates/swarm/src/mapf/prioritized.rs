//! Prioritized planning (Silver 2005's cooperative A*, Erdmann and Lozano-Pérez 1987): agents
//! plan one after another with space-time A*, each avoiding the reservations of those before.

use super::astar::{FxMap, SpaceTime, space_time_astar};
use super::instance::{MapfInstance, Paths};
use rand::seq::SliceRandom;
use std::time::Instant;

/// Reservations of the agents planned so far.
struct Reservations {
    /// Occupied (cell, time).
    vertex: FxMap<(u32, u32), ()>,
    /// Moves `(from, to, arrival time)` taken.
    edge: FxMap<(u32, u32, u32), ()>,
    /// Time from which a finished agent sits on the cell forever (`u32::MAX` if none).
    parked_from: Vec<u32>,
    /// Last time each cell is reserved (for the goal test of later agents).
    last_reserved: Vec<u32>,
    horizon: u32,
}

impl Reservations {
    fn new(cells: usize) -> Self {
        Self {
            vertex: FxMap::default(),
            edge: FxMap::default(),
            parked_from: vec![u32::MAX; cells],
            last_reserved: vec![0; cells],
            horizon: 0,
        }
    }

    fn reserve(&mut self, path: &[u32]) {
        for (t, &c) in path.iter().enumerate() {
            self.vertex.insert((c, t as u32), ());
            self.last_reserved[c as usize] = self.last_reserved[c as usize].max(t as u32);
            if t > 0 && path[t - 1] != c {
                self.edge.insert((path[t - 1], c, t as u32), ());
            }
        }
        let last = *path.last().unwrap_or(&0);
        self.parked_from[last as usize] = (path.len() - 1) as u32;
        self.horizon = self.horizon.max(path.len() as u32);
    }
}

impl SpaceTime for Reservations {
    #[inline]
    fn blocked(&self, from: u32, to: u32, t: u32) -> bool {
        self.parked_from[to as usize] <= t
            || self.vertex.contains_key(&(to, t))
            || (from != to && self.edge.contains_key(&(to, from, t)))
    }

    fn earliest_finish(&self, goal: u32) -> u32 {
        // Must not sit on the goal while someone later passes through it.
        if self.last_reserved[goal as usize] == 0 && !self.vertex.contains_key(&(goal, 0)) {
            0
        } else {
            self.last_reserved[goal as usize] + 1
        }
    }

    fn horizon(&self) -> u32 {
        self.horizon
    }
}

/// Plans agents in `order`; `None` as soon as one has no path.
fn plan_in_order(instance: &MapfInstance, order: &[usize], deadline: Instant) -> Option<Paths> {
    let mut reservations = Reservations::new(instance.grid.cell_count());
    let mut paths: Paths = vec![Vec::new(); instance.agents()];
    for &a in order {
        if Instant::now() > deadline {
            return None;
        }
        // An agent may not start on a cell someone already parks on at time 0; the A* start
        // check covers later times, this the start itself.
        if reservations.parked_from[instance.starts[a] as usize] == 0 {
            return None;
        }
        let path = space_time_astar(
            &instance.grid,
            instance.starts[a],
            instance.goals[a],
            &instance.distances[a],
            &reservations,
            2_000_000,
        )?;
        reservations.reserve(&path);
        paths[a] = path;
    }
    Some(paths)
}

/// Prioritized planning: the first attempt orders agents by decreasing start–goal distance
/// (longer paths get more freedom); on failure it retries with seeded random orders until
/// `time_limit_s`. Returns `None` when no order worked in time.
pub fn solve_prioritized(instance: &MapfInstance, time_limit_s: f64, seed: u64) -> Option<Paths> {
    let deadline = Instant::now() + std::time::Duration::from_secs_f64(time_limit_s.max(0.0));
    let mut order: Vec<usize> = (0..instance.agents()).collect();
    order.sort_by_key(|&a| std::cmp::Reverse(instance.distances[a][instance.starts[a] as usize]));
    let mut rng = ferrobot_core::seeded_rng(seed);
    loop {
        if let Some(paths) = plan_in_order(instance, &order, deadline) {
            return Some(paths);
        }
        if Instant::now() > deadline {
            return None;
        }
        order.shuffle(&mut rng);
    }
}
