//! LaCAM (Okumura, AAAI 2023): lazy constraints addition search over configurations, with
//! PIBT (Okumura et al. 2022) as the configuration generator. Complete (it returns a solution
//! whenever one exists, given time) and fast for hundreds of agents; not optimal.
//!
//! The high level is a depth-first search over joint configurations; each configuration keeps
//! a queue of low-level constraint nodes ("agent i goes to v", added one agent at a time in
//! the configuration's priority order) that PIBT must respect when generating the successor.

use super::instance::{MapfInstance, Paths, trim_paths};
use rand::Rng;
use rand::seq::SliceRandom;
use std::collections::{HashMap, VecDeque};
use std::time::Instant;

const NONE: u32 = u32::MAX;

struct LowNode {
    who: Vec<u32>,
    where_: Vec<u32>,
}

struct HighNode {
    config: Vec<u32>,
    parent: u32,
    tree: VecDeque<LowNode>,
    order: Vec<u32>,
    priorities: Vec<f64>,
}

/// PIBT's working state, reused between calls.
struct Pibt<'a> {
    instance: &'a MapfInstance,
    occupied_now: Vec<u32>,
    occupied_next: Vec<u32>,
    next: Vec<u32>,
    candidates: Vec<[u32; 5]>,
    tie_breakers: Vec<f64>,
    rng: ferrobot_core::ChaCha8Rng,
}

impl<'a> Pibt<'a> {
    fn new(instance: &'a MapfInstance, seed: u64) -> Self {
        let cells = instance.grid.cell_count();
        let n = instance.agents();
        Self {
            instance,
            occupied_now: vec![NONE; cells],
            occupied_next: vec![NONE; cells],
            next: vec![NONE; n],
            candidates: vec![[NONE; 5]; n],
            tie_breakers: vec![0.0; cells],
            rng: ferrobot_core::seeded_rng(seed),
        }
    }

    /// PIBT's one step with priority inheritance (LaCAM's `funcPIBT`).
    fn step_agent(&mut self, config: &[u32], i: usize) -> bool {
        let here = config[i];
        let mut k = 0;
        for v in self.instance.grid.neighbours(here) {
            self.candidates[i][k] = v;
            self.tie_breakers[v as usize] = self.rng.random::<f64>();
            k += 1;
        }
        self.candidates[i][k] = here;
        self.tie_breakers[here as usize] = self.rng.random::<f64>();
        k += 1;
        let dist = &self.instance.distances[i];
        let tb = &self.tie_breakers;
        self.candidates[i][..k].sort_by(|&u, &v| {
            (f64::from(dist[u as usize]) + tb[u as usize]).total_cmp(&(f64::from(dist[v as usize]) + tb[v as usize]))
        });
        for c in 0..k {
            let u = self.candidates[i][c];
            if self.occupied_next[u as usize] != NONE {
                continue;
            }
            let ak = self.occupied_now[u as usize];
            // No swapping with an agent that is already moving into our cell.
            if ak != NONE && self.next[ak as usize] == here {
                continue;
            }
            self.occupied_next[u as usize] = i as u32;
            self.next[i] = u;
            if ak == NONE || u == here {
                return true;
            }
            // Priority inheritance: the occupant must move out, or we try the next cell.
            if self.next[ak as usize] == NONE && !self.step_agent(config, ak as usize) {
                continue;
            }
            return true;
        }
        self.occupied_next[here as usize] = i as u32;
        self.next[i] = here;
        false
    }

    /// The successor configuration of `config` that respects the low-level constraints, or
    /// `None` when PIBT cannot produce one.
    fn successor(&mut self, node: &HighNode, low: &LowNode) -> Option<Vec<u32>> {
        let config = &node.config;
        for (i, &c) in config.iter().enumerate() {
            self.occupied_now[c as usize] = i as u32;
        }
        let result = self.successor_inner(config, &node.order, low);
        // Clean the shared arrays for the next call (touching only what was set).
        for (i, &c) in config.iter().enumerate() {
            self.occupied_now[c as usize] = NONE;
            if self.next[i] != NONE {
                self.occupied_next[self.next[i] as usize] = NONE;
                self.next[i] = NONE;
            }
        }
        result
    }

    fn successor_inner(&mut self, config: &[u32], order: &[u32], low: &LowNode) -> Option<Vec<u32>> {
        for (&i, &l) in low.who.iter().zip(&low.where_) {
            let i = i as usize;
            if self.occupied_next[l as usize] != NONE {
                return None;
            }
            let previous = config[i];
            let onl = self.occupied_next[previous as usize];
            let own = self.occupied_now[l as usize];
            if onl != NONE && own != NONE && onl == own {
                return None;
            }
            self.next[i] = l;
            self.occupied_next[l as usize] = i as u32;
        }
        for &k in order {
            let k = k as usize;
            if self.next[k] == NONE && !self.step_agent(config, k) {
                return None;
            }
        }
        Some(self.next.clone())
    }
}

/// Outcome of a LaCAM run.
#[derive(Clone, Debug)]
pub struct LacamResult {
    /// The solution, when found within the time limit.
    pub paths: Option<Paths>,
    /// Configurations generated.
    pub configurations: usize,
}

/// LaCAM with PIBT; seeded (PIBT's tie-breaks and the low-level successor order).
pub fn solve_lacam(instance: &MapfInstance, time_limit_s: f64, seed: u64) -> LacamResult {
    let deadline = Instant::now() + std::time::Duration::from_secs_f64(time_limit_s.max(0.0));
    let n = instance.agents();
    let goals = instance.goals.clone();
    let mut pibt = Pibt::new(instance, seed);
    let mut rng = ferrobot_core::seeded_rng(seed ^ 0x5eed);
    let mut nodes: Vec<HighNode> = Vec::new();
    let mut explored: HashMap<Vec<u32>, u32> = HashMap::new();
    let make_node = |config: Vec<u32>, parent: u32, parent_priorities: Option<&[f64]>| -> HighNode {
        let priorities: Vec<f64> = (0..n)
            .map(|i| {
                let d = instance.distances[i][config[i] as usize];
                match parent_priorities {
                    None => f64::from(d) / n as f64,
                    Some(p) if d != 0 => p[i] + 1.0,
                    Some(p) => p[i] - p[i].floor(),
                }
            })
            .collect();
        let mut order: Vec<u32> = (0..n as u32).collect();
        order.sort_by(|&a, &b| priorities[b as usize].total_cmp(&priorities[a as usize]));
        let mut tree = VecDeque::new();
        tree.push_back(LowNode { who: Vec::new(), where_: Vec::new() });
        HighNode { config, parent, tree, order, priorities }
    };
    let start = make_node(instance.starts.clone(), NONE, None);
    explored.insert(start.config.clone(), 0);
    nodes.push(start);
    let mut open: Vec<u32> = vec![0];
    let mut configurations = 1;
    while let Some(&top) = open.last() {
        if Instant::now() > deadline {
            return LacamResult { paths: None, configurations };
        }
        let id = top as usize;
        if nodes[id].config == goals {
            // Backtrack through the parents into per-agent paths.
            let mut sequence = Vec::new();
            let mut k = top;
            while k != NONE {
                sequence.push(k);
                k = nodes[k as usize].parent;
            }
            sequence.reverse();
            let mut paths: Paths = vec![Vec::with_capacity(sequence.len()); n];
            for &s in &sequence {
                for (a, p) in paths.iter_mut().enumerate() {
                    p.push(nodes[s as usize].config[a]);
                }
            }
            trim_paths(&mut paths);
            return LacamResult { paths: Some(paths), configurations };
        }
        let Some(low) = nodes[id].tree.pop_front() else {
            open.pop();
            continue;
        };
        if low.who.len() < n {
            // Branch on where the next agent in priority order goes (all its moves, shuffled).
            let i = nodes[id].order[low.who.len()];
            let here = nodes[id].config[i as usize];
            let mut moves: Vec<u32> = std::iter::once(here).chain(instance.grid.neighbours(here)).collect();
            moves.shuffle(&mut rng);
            for v in moves {
                let mut who = low.who.clone();
                let mut where_ = low.where_.clone();
                who.push(i);
                where_.push(v);
                nodes[id].tree.push_back(LowNode { who, where_ });
            }
        }
        let Some(next) = pibt.successor(&nodes[id], &low) else { continue };
        if let Some(&known) = explored.get(&next) {
            open.push(known);
            continue;
        }
        let child = make_node(next, top, Some(&nodes[id].priorities));
        let child_id = nodes.len() as u32;
        explored.insert(child.config.clone(), child_id);
        nodes.push(child);
        open.push(child_id);
        configurations += 1;
    }
    LacamResult { paths: None, configurations }
}
