//! A grid world with terrain costs: the tutorial's Exercise 1 (terrain-adaptive navigation).

use crate::env::{Env, Info, Space, Step};
use crate::error::EnvError;
use crate::mdp::{FiniteMdp, QTable, Transition};
use crate::wrappers::TimeLimit;
use std::path::PathBuf;

/// What a grid cell is made of, and what entering it costs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Terrain {
    /// Cost 1 (`r` or `.`).
    Road,
    /// Cost 3 (`g`).
    Grass,
    /// Cost 5 (`s`).
    Sand,
    /// Impassable (`w`).
    Water,
    /// Impassable (`#`).
    Obstacle,
}

impl Terrain {
    /// The cost of entering a cell of this terrain; `None` where it cannot be entered.
    pub fn cost(self) -> Option<f64> {
        match self {
            Terrain::Road => Some(1.0),
            Terrain::Grass => Some(3.0),
            Terrain::Sand => Some(5.0),
            Terrain::Water | Terrain::Obstacle => None,
        }
    }

    fn from_char(ch: char) -> Option<Self> {
        Some(match ch {
            'r' | '.' => Terrain::Road,
            'g' => Terrain::Grass,
            's' => Terrain::Sand,
            'w' => Terrain::Water,
            '#' => Terrain::Obstacle,
            _ => return None,
        })
    }
}

/// The four moves: row −1, row +1, column −1, column +1.
pub const GRID_MOVES: [(isize, isize); 4] = [(-1, 0), (1, 0), (0, -1), (0, 1)];

/// A 4-connected grid: the agent enters a neighbouring cell and pays its terrain cost
/// (reward `-cost`); a move into water, an obstacle or off the grid leaves it in place and costs
/// [`bump_cost`](GridWorld::bump_cost). Reaching the goal terminates the episode.
///
/// Observations are cell indices `row * width + column` (row 0 on top); actions index
/// [`GRID_MOVES`] (0 up, 1 down, 2 left, 3 right).
#[derive(Debug, Clone, PartialEq)]
pub struct GridWorld {
    width: usize,
    height: usize,
    cells: Vec<Terrain>,
    start: (usize, usize),
    goal: (usize, usize),
    bump_cost: f64,
    position: (usize, usize),
}

impl GridWorld {
    /// The tutorial's 5×5 grid (obstacles at (1,1), (2,3), (3,1); start (0,0), goal (4,4)) with
    /// terrain added so that the cheapest path (10 road cells, cost 10) is longer than the
    /// fewest-moves path (8 moves, cheapest cost 14).
    pub fn exercise() -> Self {
        // Rows top to bottom: r road, g grass, s sand, w water, # obstacle.
        let text = "rssss\nr#rrr\nrrr#r\nw#gsr\nwwssr\n";
        Self::parse(text, (0, 0), (4, 4)).unwrap_or_else(|_| unreachable!("the built-in grid parses"))
    }

    /// Parses rows of terrain characters (`r`/`.` road, `g` grass, `s` sand, `w` water,
    /// `#` obstacle); `start` and `goal` are `(row, column)` and must be passable.
    pub fn parse(text: &str, start: (usize, usize), goal: (usize, usize)) -> Result<Self, EnvError> {
        let path = PathBuf::from("<grid>");
        let mut cells = Vec::new();
        let mut width = 0;
        let mut height = 0;
        for (line_index, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() {
                continue;
            }
            let row: Option<Vec<Terrain>> = line.chars().map(Terrain::from_char).collect();
            let row = row.ok_or_else(|| EnvError::Parse {
                path: path.clone(),
                line: line_index + 1,
                message: format!("unknown terrain in `{line}` (use r . g s w #)"),
            })?;
            if height == 0 {
                width = row.len();
            } else if row.len() != width {
                return Err(EnvError::Parse {
                    path: path.clone(),
                    line: line_index + 1,
                    message: format!("row has {} cells, the first row {width}", row.len()),
                });
            }
            cells.extend(row);
            height += 1;
        }
        if height == 0 {
            return Err(EnvError::Parse { path, line: 1, message: "the grid is empty".into() });
        }
        let world = Self { width, height, cells, start, goal, bump_cost: 5.0, position: start };
        for (name, cell) in [("start", start), ("goal", goal)] {
            if cell.0 >= height || cell.1 >= width || world.terrain(cell).cost().is_none() {
                return Err(EnvError::Parameter {
                    name,
                    message: format!("cell {cell:?} is off the {height}×{width} grid or impassable"),
                });
            }
        }
        Ok(world)
    }

    /// With a time limit of `max_steps` per episode (tabular learners need one: an untrained
    /// policy may wander for ever).
    pub fn with_time_limit(self, max_steps: usize) -> TimeLimit<Self> {
        TimeLimit::new(self, max_steps)
    }

    /// Grid width (columns).
    pub fn width(&self) -> usize {
        self.width
    }

    /// Grid height (rows).
    pub fn height(&self) -> usize {
        self.height
    }

    /// The start cell `(row, column)`.
    pub fn start(&self) -> (usize, usize) {
        self.start
    }

    /// The goal cell `(row, column)`.
    pub fn goal(&self) -> (usize, usize) {
        self.goal
    }

    /// The cost of a move that does not leave the cell (5 unless changed).
    pub fn bump_cost(&self) -> f64 {
        self.bump_cost
    }

    /// The terrain at `(row, column)`.
    pub fn terrain(&self, cell: (usize, usize)) -> Terrain {
        self.cells[cell.0 * self.width + cell.1]
    }

    /// The cell index used as observation.
    pub fn index(&self, cell: (usize, usize)) -> usize {
        cell.0 * self.width + cell.1
    }

    /// The `(row, column)` of a cell index.
    pub fn cell(&self, index: usize) -> (usize, usize) {
        (index / self.width, index % self.width)
    }

    /// Where `action` leads from `cell` and what it costs (the cell itself on a bump).
    pub fn move_from(&self, cell: (usize, usize), action: usize) -> ((usize, usize), f64) {
        let (dr, dc) = GRID_MOVES[action];
        let row = cell.0 as isize + dr;
        let col = cell.1 as isize + dc;
        if row < 0 || col < 0 || row >= self.height as isize || col >= self.width as isize {
            return (cell, self.bump_cost);
        }
        let next = (row as usize, col as usize);
        match self.terrain(next).cost() {
            Some(cost) => (next, cost),
            None => (cell, self.bump_cost),
        }
    }

    /// The cells the greedy policy of `q` visits from the start, ending at the goal, or `None`
    /// if it does not reach the goal within `width × height` moves.
    pub fn greedy_path(&self, q: &QTable) -> Option<Vec<(usize, usize)>> {
        let mut cell = self.start;
        let mut path = vec![cell];
        for _ in 0..self.width * self.height {
            if cell == self.goal {
                return Some(path);
            }
            cell = self.move_from(cell, q.greedy(self.index(cell))).0;
            path.push(cell);
        }
        (cell == self.goal).then_some(path)
    }

    /// The cost of walking `path` (cells after the first, each entered once).
    pub fn path_cost(&self, path: &[(usize, usize)]) -> f64 {
        path.windows(2)
            .map(|pair| {
                if pair[0] == pair[1] { self.bump_cost } else { self.terrain(pair[1]).cost().unwrap_or(f64::INFINITY) }
            })
            .sum()
    }
}

impl Env for GridWorld {
    type Observation = usize;
    type Action = usize;

    fn reset(&mut self, _seed: Option<u64>) -> (usize, Info) {
        // Deterministic: the seed has nothing to randomize.
        self.position = self.start;
        (self.index(self.position), Info::new())
    }

    fn step(&mut self, action: &usize) -> Step<usize> {
        assert!(*action < 4, "grid action {action} is not in Discrete(4)");
        let (next, cost) = self.move_from(self.position, *action);
        self.position = next;
        Step {
            obs: self.index(next),
            reward: -cost,
            terminated: next == self.goal,
            truncated: false,
            info: Info::new(),
        }
    }

    fn observation_space(&self) -> Space {
        Space::discrete(self.width * self.height)
    }

    fn action_space(&self) -> Space {
        Space::discrete(4)
    }
}

impl FiniteMdp for GridWorld {
    fn n_states(&self) -> usize {
        self.width * self.height
    }

    fn n_actions(&self) -> usize {
        4
    }

    fn transitions(&self, state: usize, action: usize) -> Vec<Transition> {
        let cell = self.cell(state);
        if cell == self.goal {
            // The goal is absorbing: nothing more to pay.
            return vec![Transition { probability: 1.0, next_state: state, reward: 0.0, terminal: true }];
        }
        let (next, cost) = self.move_from(cell, action);
        vec![Transition { probability: 1.0, next_state: self.index(next), reward: -cost, terminal: next == self.goal }]
    }
}
