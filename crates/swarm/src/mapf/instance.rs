//! MAPF instances on 4-connected grids, solutions, and the solution checker.
//!
//! Conventions (Stern et al. 2019): time is discrete; each step an agent moves to one of its
//! four neighbours or waits; two agents may not share a cell at a time (vertex conflict) nor
//! swap cells in one step (edge conflict); an agent whose path has ended stays on its goal
//! forever and still blocks it. The cost of a path is the time the agent reaches its goal for
//! the last time; the sum of costs adds these, the makespan is their maximum.

use crate::error::{Result, SwarmError};
use ferrobot_core::{Cell, GridMap};
use serde::Serialize;
use std::collections::VecDeque;
use std::path::Path;

/// A 4-connected grid graph: passable cells and their neighbours in a fixed order.
#[derive(Clone, Debug)]
pub struct MapfGrid {
    width: usize,
    height: usize,
    passable: Vec<bool>,
    /// Neighbours of each cell (right, left, down, up, passable ones only), `u32::MAX` padded.
    neighbours: Vec<[u32; 4]>,
}

impl MapfGrid {
    /// A grid from a map: free and cost cells are passable; walls, unknown cells and water are
    /// not (MovingAI MAPF treats `W` as blocked).
    pub fn from_map(map: &GridMap) -> Self {
        let passable = map.cells().iter().map(|c| matches!(c, Cell::Free | Cell::Cost(_))).collect();
        Self::from_passable(map.width(), map.height(), passable)
    }

    /// A grid from a row-major passability mask (`true` = free), row 0 at the top.
    pub fn from_passable(width: usize, height: usize, passable: Vec<bool>) -> Self {
        assert_eq!(passable.len(), width * height, "mask size must be width × height");
        let mut neighbours = vec![[u32::MAX; 4]; width * height];
        for y in 0..height {
            for x in 0..width {
                let i = y * width + x;
                if !passable[i] {
                    continue;
                }
                let mut k = 0;
                let candidates = [
                    (x + 1 < width).then(|| i + 1),
                    (x > 0).then(|| i - 1),
                    (y + 1 < height).then(|| i + width),
                    (y > 0).then(|| i - width),
                ];
                for j in candidates.into_iter().flatten() {
                    if passable[j] {
                        neighbours[i][k] = j as u32;
                        k += 1;
                    }
                }
            }
        }
        Self { width, height, passable, neighbours }
    }

    /// A grid from ASCII rows (`.` free, anything else blocked).
    pub fn from_ascii(text: &str) -> Self {
        let rows: Vec<&str> = text.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
        let width = rows.first().map_or(0, |r| r.len());
        let passable = rows.iter().flat_map(|r| r.bytes().map(|b| b == b'.')).collect();
        Self::from_passable(width, rows.len(), passable)
    }

    /// Width (cells).
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height (cells).
    pub fn height(&self) -> usize {
        self.height
    }

    /// Number of cells (passable or not).
    pub fn cell_count(&self) -> usize {
        self.passable.len()
    }

    /// Cell id of `(x, y)` (row-major).
    pub fn id(&self, x: usize, y: usize) -> u32 {
        (y * self.width + x) as u32
    }

    /// `(x, y)` of a cell id.
    pub fn xy(&self, id: u32) -> (usize, usize) {
        (id as usize % self.width, id as usize / self.width)
    }

    /// Whether a cell is passable.
    pub fn is_passable(&self, id: u32) -> bool {
        self.passable.get(id as usize).copied().unwrap_or(false)
    }

    /// The passable 4-neighbours of a cell.
    #[inline]
    pub fn neighbours(&self, id: u32) -> impl Iterator<Item = u32> + '_ {
        self.neighbours[id as usize].iter().copied().take_while(|&n| n != u32::MAX)
    }

    /// Whether two cells are equal or 4-adjacent (a legal single step).
    pub fn is_step(&self, from: u32, to: u32) -> bool {
        from == to || self.neighbours(from).any(|n| n == to)
    }

    /// Breadth-first distances (steps) from `goal` to every cell; `u32::MAX` where unreachable.
    pub fn distances_from(&self, goal: u32) -> Vec<u32> {
        let mut dist = vec![u32::MAX; self.passable.len()];
        let mut queue = VecDeque::new();
        dist[goal as usize] = 0;
        queue.push_back(goal);
        while let Some(c) = queue.pop_front() {
            let d = dist[c as usize] + 1;
            for n in self.neighbours(c) {
                if dist[n as usize] == u32::MAX {
                    dist[n as usize] = d;
                    queue.push_back(n);
                }
            }
        }
        dist
    }
}

/// A MAPF instance: a grid and each agent's start and goal cell.
#[derive(Clone, Debug)]
pub struct MapfInstance {
    /// The grid.
    pub grid: MapfGrid,
    /// Start cell of each agent.
    pub starts: Vec<u32>,
    /// Goal cell of each agent.
    pub goals: Vec<u32>,
    /// Where it came from, for messages.
    pub name: String,
    /// Breadth-first distance to each agent's goal, `distances[agent][cell]`.
    pub distances: Vec<Vec<u32>>,
}

impl MapfInstance {
    /// An instance from starts and goals given as `(x, y)` cells. Fails (naming the agent) when a
    /// start or goal is outside or blocked, two agents share a start or a goal, or a goal cannot
    /// be reached.
    pub fn new(grid: MapfGrid, starts: &[(usize, usize)], goals: &[(usize, usize)], name: &str) -> Result<Self> {
        let invalid = |message: String| SwarmError::Instance { source_name: name.to_string(), message };
        if starts.len() != goals.len() {
            return Err(invalid(format!("{} starts but {} goals", starts.len(), goals.len())));
        }
        let mut start_ids = Vec::with_capacity(starts.len());
        let mut goal_ids = Vec::with_capacity(goals.len());
        let mut start_owner = vec![u32::MAX; grid.cell_count()];
        let mut goal_owner = vec![u32::MAX; grid.cell_count()];
        for (a, (&s, &g)) in starts.iter().zip(goals).enumerate() {
            for (what, (x, y), owner, ids) in
                [("start", s, &mut start_owner, &mut start_ids), ("goal", g, &mut goal_owner, &mut goal_ids)]
            {
                if x >= grid.width() || y >= grid.height() {
                    return Err(invalid(format!(
                        "agent {a}: {what} ({x}, {y}) is outside the {}×{} map",
                        grid.width(),
                        grid.height()
                    )));
                }
                let id = grid.id(x, y);
                if !grid.is_passable(id) {
                    return Err(invalid(format!("agent {a}: {what} ({x}, {y}) is on a blocked cell")));
                }
                if owner[id as usize] != u32::MAX {
                    return Err(invalid(format!("agents {} and {a} share the {what} ({x}, {y})", owner[id as usize])));
                }
                owner[id as usize] = a as u32;
                ids.push(id);
            }
        }
        let distances: Vec<Vec<u32>> = goal_ids.iter().map(|&g| grid.distances_from(g)).collect();
        for (a, &s) in start_ids.iter().enumerate() {
            if distances[a][s as usize] == u32::MAX {
                return Err(invalid(format!("agent {a}: goal is unreachable from its start")));
            }
        }
        Ok(Self { grid, starts: start_ids, goals: goal_ids, name: name.to_string(), distances })
    }

    /// Loads a MovingAI MAPF map and the first `agents` agents of a `.scen` file.
    pub fn load(map_path: &Path, scen_path: &Path, agents: usize) -> Result<Self> {
        let map = ferrobot_core::read_movingai_map(map_path)?;
        let scen = ferrobot_core::read_scenarios(scen_path)?;
        scen.validate(&map)?;
        if scen.scenarios.len() < agents {
            return Err(SwarmError::Instance {
                source_name: scen_path.display().to_string(),
                message: format!("asked for {agents} agents but the file holds {}", scen.scenarios.len()),
            });
        }
        let chosen = &scen.scenarios[..agents];
        let starts: Vec<_> = chosen.iter().map(|s| s.start).collect();
        let goals: Vec<_> = chosen.iter().map(|s| s.goal).collect();
        Self::new(MapfGrid::from_map(&map), &starts, &goals, &scen_path.display().to_string())
    }

    /// Number of agents.
    pub fn agents(&self) -> usize {
        self.starts.len()
    }

    /// Sum over agents of the single-agent shortest distance (a lower bound on the sum of costs).
    pub fn sum_of_distances(&self) -> u64 {
        (0..self.agents()).map(|a| u64::from(self.distances[a][self.starts[a] as usize])).sum()
    }
}

/// A MAPF solution: one path (cell ids at t = 0, 1, …) per agent.
pub type Paths = Vec<Vec<u32>>;

/// Cost of one path: the time it reaches its goal for the last time (trailing waits at the
/// goal are free).
pub fn path_cost(path: &[u32]) -> usize {
    match path.last() {
        None => 0,
        Some(&goal) => path.iter().rposition(|&c| c != goal).map_or(0, |i| i + 1),
    }
}

/// Sum of the agents' path costs.
pub fn sum_of_costs(paths: &[Vec<u32>]) -> usize {
    paths.iter().map(|p| path_cost(p)).sum()
}

/// The largest path cost.
pub fn makespan(paths: &[Vec<u32>]) -> usize {
    paths.iter().map(|p| path_cost(p)).max().unwrap_or(0)
}

/// Drops the free trailing waits at the goal from every path.
pub fn trim_paths(paths: &mut [Vec<u32>]) {
    for p in paths {
        let cost = path_cost(p);
        p.truncate(cost + 1);
    }
}

/// A conflict between two agents.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Conflict {
    /// Both agents occupy `cell` at time `t`.
    Vertex {
        /// First agent (the smaller index).
        a: usize,
        /// Second agent.
        b: usize,
        /// The cell id.
        cell: u32,
        /// Time step.
        t: usize,
    },
    /// `a` moves `from → to` while `b` moves `to → from`, arriving at time `t`.
    Edge {
        /// First agent (the smaller index).
        a: usize,
        /// Second agent.
        b: usize,
        /// `a`'s cell at `t − 1`.
        from: u32,
        /// `a`'s cell at `t`.
        to: u32,
        /// Arrival time.
        t: usize,
    },
}

/// Why a solution is not a valid one (conflicts aside).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Violation {
    /// The number of paths differs from the number of agents.
    AgentCount {
        /// Agents in the instance.
        expected: usize,
        /// Paths given.
        found: usize,
    },
    /// A path is empty or does not begin at the agent's start.
    WrongStart {
        /// The agent.
        agent: usize,
    },
    /// A path does not end at the agent's goal.
    WrongGoal {
        /// The agent.
        agent: usize,
    },
    /// A path visits a blocked or non-existent cell.
    Blocked {
        /// The agent.
        agent: usize,
        /// Time step.
        t: usize,
        /// The cell id.
        cell: u32,
    },
    /// Consecutive cells of a path are neither equal nor adjacent.
    Jump {
        /// The agent.
        agent: usize,
        /// Arrival time of the bad step.
        t: usize,
    },
    /// Two agents collide.
    Conflict(Conflict),
}

/// Position of a path at time `t` (the goal once the path has ended).
#[inline]
pub(crate) fn at(path: &[u32], t: usize) -> u32 {
    path[t.min(path.len() - 1)]
}

/// Every conflict (at most `limit`; the earliest first within each time step), found with one
/// occupancy array per time step: O(T·n).
pub fn find_conflicts(paths: &[Vec<u32>], cells: usize, limit: usize) -> Vec<Conflict> {
    let mut out = Vec::new();
    if paths.iter().any(|p| p.is_empty()) || limit == 0 {
        return out;
    }
    let horizon = paths.iter().map(Vec::len).max().unwrap_or(0);
    let mut owner = vec![u32::MAX; cells];
    for t in 0..horizon {
        for (a, p) in paths.iter().enumerate() {
            let c = at(p, t) as usize;
            if c >= cells {
                continue;
            }
            let o = owner[c];
            if o != u32::MAX {
                out.push(Conflict::Vertex { a: o as usize, b: a, cell: c as u32, t });
                if out.len() >= limit {
                    return out;
                }
            } else {
                owner[c] = a as u32;
            }
        }
        if t > 0 {
            // Edge conflicts: b is now where a was, and a is where b was.
            for (a, p) in paths.iter().enumerate() {
                let (from, to) = (at(p, t - 1), at(p, t));
                if from == to || (from as usize) >= cells {
                    continue;
                }
                let b = owner[from as usize];
                if b != u32::MAX && (b as usize) > a {
                    let q = &paths[b as usize];
                    if at(q, t - 1) == to && at(q, t) == from {
                        out.push(Conflict::Edge { a, b: b as usize, from, to, t });
                        if out.len() >= limit {
                            return out;
                        }
                    }
                }
            }
        }
        for p in paths {
            let c = at(p, t) as usize;
            if c < cells {
                owner[c] = u32::MAX;
            }
        }
    }
    out
}

/// Checks a solution: one path per agent, from its start to its goal, through passable cells,
/// by single steps or waits, with no vertex or edge conflict (agents stay at their goals after
/// their paths end). Returns the first problem found.
pub fn check_solution(instance: &MapfInstance, paths: &[Vec<u32>]) -> std::result::Result<(), Violation> {
    if paths.len() != instance.agents() {
        return Err(Violation::AgentCount { expected: instance.agents(), found: paths.len() });
    }
    let grid = &instance.grid;
    for (agent, p) in paths.iter().enumerate() {
        if p.first() != Some(&instance.starts[agent]) {
            return Err(Violation::WrongStart { agent });
        }
        if p.last() != Some(&instance.goals[agent]) {
            return Err(Violation::WrongGoal { agent });
        }
        for (t, &cell) in p.iter().enumerate() {
            if !grid.is_passable(cell) {
                return Err(Violation::Blocked { agent, t, cell });
            }
            if t > 0 && !grid.is_step(p[t - 1], cell) {
                return Err(Violation::Jump { agent, t });
            }
        }
    }
    match find_conflicts(paths, grid.cell_count(), 1).first() {
        Some(&c) => Err(Violation::Conflict(c)),
        None => Ok(()),
    }
}
