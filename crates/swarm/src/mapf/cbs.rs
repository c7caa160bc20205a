//! Conflict-based search (Sharon, Stern, Felner and Sturtevant 2015), optimal for the sum of
//! costs, with the improvements of ICBS (Boyarski et al. 2015):
//! - **prioritizing conflicts**: cardinal conflicts (both agents' costs must rise, read from
//!   their MDDs) are split first, then semi-cardinal, then the rest;
//! - **bypass**: a child that keeps the parent's cost but has fewer conflicts replaces the
//!   parent's path instead of branching;
//! - low-level ties broken toward fewer conflicts with the other agents' paths (a conflict
//!   avoidance table), which keeps the number of conflicts per node small.

use super::astar::{SpaceTime, space_time_astar};
use super::instance::{Conflict, MapfInstance, Paths, at, find_conflicts, path_cost, sum_of_costs};
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashSet};
use std::time::Instant;

/// A constraint on one agent: not at `to` at time `t` (vertex, `from == u32::MAX`), or not
/// moving `from → to` arriving at `t` (edge).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct Constraint {
    agent: u32,
    from: u32,
    to: u32,
    t: u32,
}

/// The constraints of one agent plus a conflict-avoidance table over the others' paths.
struct AgentRules<'a> {
    vertex: HashSet<(u32, u32)>,
    edge: HashSet<(u32, u32, u32)>,
    /// Latest vertex constraint on the goal (+1 = earliest finish).
    goal_block: Option<u32>,
    horizon: u32,
    others: &'a [Vec<u32>],
    agent: usize,
    /// Occupancy of the others at time t: `cat[t][cell]`, up to their longest path.
    cat: Vec<Vec<u16>>,
    cat_final: Vec<u16>,
}

impl<'a> AgentRules<'a> {
    fn new(agent: usize, goal: u32, constraints: &[Constraint], others: &'a [Vec<u32>], cells: usize) -> Self {
        let mut vertex = HashSet::new();
        let mut edge = HashSet::new();
        let mut goal_block = None;
        let mut horizon = 0;
        for c in constraints.iter().filter(|c| c.agent as usize == agent) {
            horizon = horizon.max(c.t);
            if c.from == u32::MAX {
                vertex.insert((c.to, c.t));
                if c.to == goal {
                    goal_block = Some(goal_block.map_or(c.t, |g: u32| g.max(c.t)));
                }
            } else {
                edge.insert((c.from, c.to, c.t));
            }
        }
        let longest = others.iter().enumerate().filter(|(j, _)| *j != agent).map(|(_, p)| p.len()).max().unwrap_or(0);
        let mut cat = vec![vec![0u16; cells]; longest];
        let mut cat_final = vec![0u16; cells];
        for (j, p) in others.iter().enumerate() {
            if j == agent || p.is_empty() {
                continue;
            }
            for (t, row) in cat.iter_mut().enumerate() {
                row[at(p, t) as usize] += 1;
            }
            cat_final[*p.last().unwrap_or(&0) as usize] += 1;
        }
        Self { vertex, edge, goal_block, horizon, others, agent, cat, cat_final }
    }
}

impl SpaceTime for AgentRules<'_> {
    #[inline]
    fn blocked(&self, from: u32, to: u32, t: u32) -> bool {
        self.vertex.contains(&(to, t)) || (from != to && self.edge.contains(&(from, to, t)))
    }

    fn earliest_finish(&self, _goal: u32) -> u32 {
        self.goal_block.map_or(0, |t| t + 1)
    }

    fn conflicts(&self, from: u32, to: u32, t: u32) -> u32 {
        let t = t as usize;
        let mut n = u32::from(if t < self.cat.len() { self.cat[t][to as usize] } else { self.cat_final[to as usize] });
        if from != to && t > 0 && t < self.cat.len() && self.cat[t][from as usize] > 0 {
            // A swap: someone now at `from` who was at `to`.
            n += self
                .others
                .iter()
                .enumerate()
                .filter(|(j, p)| *j != self.agent && !p.is_empty() && at(p, t) == from && at(p, t - 1) == to)
                .count() as u32;
        }
        n
    }

    fn horizon(&self) -> u32 {
        self.horizon
    }
}

/// Multi-valued decision diagram of one agent at its current cost: which cells it can occupy
/// at each time on some shortest path under its constraints. Only the level widths matter here.
fn mdd_singletons(instance: &MapfInstance, agent: usize, cost: usize, constraints: &[Constraint]) -> Vec<Option<u32>> {
    let grid = &instance.grid;
    let dist = &instance.distances[agent];
    let goal = instance.goals[agent];
    let rules = AgentRules::new(agent, goal, constraints, &[], 0);
    let mut levels: Vec<Vec<u32>> = vec![vec![instance.starts[agent]]];
    for t in 1..=cost {
        let mut next: Vec<u32> = Vec::new();
        for &c in &levels[t - 1] {
            for n in std::iter::once(c).chain(grid.neighbours(c)) {
                if dist[n as usize] as usize <= cost - t && !rules.blocked(c, n, t as u32) {
                    next.push(n);
                }
            }
        }
        next.sort_unstable();
        next.dedup();
        levels.push(next);
    }
    // Backward pass: keep cells with a successor on the next level.
    levels[cost].retain(|&c| c == goal);
    for t in (0..cost).rev() {
        let (head, tail) = levels.split_at_mut(t + 1);
        let next = &tail[0];
        head[t].retain(|&c| {
            std::iter::once(c)
                .chain(grid.neighbours(c))
                .any(|n| next.binary_search(&n).is_ok() && !rules.blocked(c, n, (t + 1) as u32))
        });
    }
    levels.iter().map(|l| if l.len() == 1 { Some(l[0]) } else { None }).collect()
}

struct CbsNode {
    paths: Paths,
    constraints: Vec<Constraint>,
    cost: usize,
    conflicts: Vec<Conflict>,
    /// Per agent, the cells at MDD levels of width one (computed lazily).
    singletons: Vec<Option<Vec<Option<u32>>>>,
}

#[derive(PartialEq, Eq)]
struct OpenEntry {
    cost: usize,
    conflicts: usize,
    id: usize,
}

impl Ord for OpenEntry {
    fn cmp(&self, o: &Self) -> Ordering {
        o.cost.cmp(&self.cost).then(o.conflicts.cmp(&self.conflicts)).then(o.id.cmp(&self.id))
    }
}

impl PartialOrd for OpenEntry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Outcome of a CBS run.
#[derive(Clone, Debug)]
pub struct CbsResult {
    /// The solution, when found within the time limit.
    pub paths: Option<Paths>,
    /// High-level nodes expanded.
    pub expanded: usize,
}

const MAX_CONFLICTS_PER_NODE: usize = 10_000;

fn singleton_at(node: &mut CbsNode, instance: &MapfInstance, agent: usize, t: usize) -> Option<u32> {
    if node.singletons[agent].is_none() {
        let cost = path_cost(&node.paths[agent]);
        node.singletons[agent] = Some(mdd_singletons(instance, agent, cost, &node.constraints));
    }
    let levels = node.singletons[agent].as_ref()?;
    // After its cost the agent stays at its goal: a width-one level.
    levels.get(t).copied().unwrap_or(Some(instance.goals[agent]))
}

/// 0 = cardinal, 1 = semi-cardinal, 2 = non-cardinal.
fn cardinality(node: &mut CbsNode, instance: &MapfInstance, conflict: Conflict) -> u8 {
    let mut count = 0;
    match conflict {
        Conflict::Vertex { a, b, cell, t } => {
            for agent in [a, b] {
                if singleton_at(node, instance, agent, t) == Some(cell) {
                    count += 1;
                }
            }
        }
        Conflict::Edge { a, b, from, to, t } => {
            for (agent, f, g) in [(a, from, to), (b, to, from)] {
                if singleton_at(node, instance, agent, t - 1) == Some(f)
                    && singleton_at(node, instance, agent, t) == Some(g)
                {
                    count += 1;
                }
            }
        }
    }
    2 - count
}

fn conflict_time(c: &Conflict) -> usize {
    match *c {
        Conflict::Vertex { t, .. } | Conflict::Edge { t, .. } => t,
    }
}

/// Chooses the conflict to split: cardinal before semi-cardinal before others, earliest first.
fn choose_conflict(node: &mut CbsNode, instance: &MapfInstance) -> Conflict {
    let mut candidates = node.conflicts.clone();
    candidates.sort_by_key(conflict_time);
    let mut best = candidates[0];
    let mut best_class = 3;
    for c in candidates.into_iter().take(64) {
        let class = cardinality(node, instance, c);
        if class < best_class {
            best_class = class;
            best = c;
            if class == 0 {
                break;
            }
        }
    }
    best
}

fn replan(instance: &MapfInstance, agent: usize, constraints: &[Constraint], paths: &Paths) -> Option<Vec<u32>> {
    let rules = AgentRules::new(agent, instance.goals[agent], constraints, paths, instance.grid.cell_count());
    let mut path = space_time_astar(
        &instance.grid,
        instance.starts[agent],
        instance.goals[agent],
        &instance.distances[agent],
        &rules,
        1_000_000,
    )?;
    let cost = path_cost(&path);
    path.truncate(cost + 1);
    Some(path)
}

/// CBS with the ICBS improvements; returns the optimal (minimum sum of costs) solution or
/// `None` in `paths` when the time limit passes first.
pub fn solve_cbs(instance: &MapfInstance, time_limit_s: f64) -> CbsResult {
    let deadline = Instant::now() + std::time::Duration::from_secs_f64(time_limit_s.max(0.0));
    let n = instance.agents();
    let cells = instance.grid.cell_count();
    let mut root_paths: Paths = vec![Vec::new(); n];
    for a in 0..n {
        match replan(instance, a, &[], &root_paths) {
            Some(p) => root_paths[a] = p,
            None => return CbsResult { paths: None, expanded: 0 },
        }
    }
    let conflicts = find_conflicts(&root_paths, cells, MAX_CONFLICTS_PER_NODE);
    let mut nodes: Vec<Option<CbsNode>> = vec![Some(CbsNode {
        cost: sum_of_costs(&root_paths),
        paths: root_paths,
        constraints: Vec::new(),
        conflicts,
        singletons: vec![None; n],
    })];
    let mut open = BinaryHeap::new();
    let root = nodes[0].as_ref().map_or(0, |r| r.conflicts.len());
    open.push(OpenEntry { cost: nodes[0].as_ref().map_or(0, |r| r.cost), conflicts: root, id: 0 });
    let mut expanded = 0;
    while let Some(OpenEntry { id, .. }) = open.pop() {
        if Instant::now() > deadline {
            return CbsResult { paths: None, expanded };
        }
        let Some(mut node) = nodes[id].take() else { continue };
        if node.conflicts.is_empty() {
            return CbsResult { paths: Some(node.paths), expanded };
        }
        expanded += 1;
        let conflict = choose_conflict(&mut node, instance);
        let (a, b, t) = match conflict {
            Conflict::Vertex { a, b, t, .. } | Conflict::Edge { a, b, t, .. } => (a, b, t as u32),
        };
        let constraint_for = |agent: usize| match conflict {
            Conflict::Vertex { cell, .. } => Constraint { agent: agent as u32, from: u32::MAX, to: cell, t },
            Conflict::Edge { from, to, .. } => {
                if agent == a {
                    Constraint { agent: agent as u32, from, to, t }
                } else {
                    Constraint { agent: agent as u32, from: to, to: from, t }
                }
            }
        };
        let mut children = Vec::with_capacity(2);
        let mut bypassed = false;
        for agent in [a, b] {
            let mut constraints = node.constraints.clone();
            constraints.push(constraint_for(agent));
            let Some(path) = replan(instance, agent, &constraints, &node.paths) else { continue };
            let mut paths = node.paths.clone();
            let cost = node.cost - path_cost(&paths[agent]) + path_cost(&path);
            paths[agent] = path;
            let conflicts = find_conflicts(&paths, cells, MAX_CONFLICTS_PER_NODE);
            if cost == node.cost && conflicts.len() < node.conflicts.len() {
                // Bypass: same cost, fewer conflicts — adopt the path, keep the parent's constraints.
                node.paths = paths;
                node.conflicts = conflicts;
                node.singletons[agent] = None;
                bypassed = true;
                break;
            }
            let mut singletons = node.singletons.clone();
            singletons[agent] = None;
            children.push(CbsNode { paths, constraints, cost, conflicts, singletons });
        }
        if bypassed {
            let entry = OpenEntry { cost: node.cost, conflicts: node.conflicts.len(), id };
            nodes[id] = Some(node);
            open.push(entry);
            continue;
        }
        for child in children {
            let entry = OpenEntry { cost: child.cost, conflicts: child.conflicts.len(), id: nodes.len() };
            nodes.push(Some(child));
            open.push(entry);
        }
    }
    CbsResult { paths: None, expanded }
}
