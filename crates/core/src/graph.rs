//! Weighted directed graphs for graph search (road maps, floor-line graphs, roadmaps).

use crate::error::{CoreError, Result, shorten};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A weighted directed graph with named nodes and optional positions (m).
///
/// ```
/// use ferrobot_core::Graph;
/// let mut g = Graph::new();
/// let a = g.add_node("dock", Some((0.0, 0.0)));
/// let b = g.add_node("bin", Some((3.0, 4.0)));
/// g.add_edge(a, b, 5.0)?;
/// assert_eq!(g.neighbors(a), &[(b, 5.0)]);
/// # Ok::<(), ferrobot_core::CoreError>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Graph {
    names: Vec<String>,
    positions: Vec<Option<(f64, f64)>>,
    adjacency: Vec<Vec<(usize, f64)>>,
    index: HashMap<String, usize>,
    edge_count: usize,
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// A graph of `n` nodes named `0`…`n−1` with the given directed edges `(from, to, cost)`.
    pub fn from_edges(n: usize, edges: &[(usize, usize, f64)]) -> Result<Self> {
        let mut graph = Self::new();
        for i in 0..n {
            graph.add_node(&i.to_string(), None);
        }
        for &(u, v, w) in edges {
            graph.add_edge(u, v, w)?;
        }
        Ok(graph)
    }

    /// Adds a node (or returns the existing one with that name) and its index.
    pub fn add_node(&mut self, name: &str, position: Option<(f64, f64)>) -> usize {
        if let Some(&i) = self.index.get(name) {
            if position.is_some() {
                self.positions[i] = position;
            }
            return i;
        }
        let i = self.names.len();
        self.names.push(name.to_string());
        self.positions.push(position);
        self.adjacency.push(Vec::new());
        self.index.insert(name.to_string(), i);
        i
    }

    /// Adds a directed edge; the cost must be finite and non-negative.
    pub fn add_edge(&mut self, from: usize, to: usize, cost: f64) -> Result<()> {
        let n = self.names.len();
        if from >= n || to >= n {
            return Err(CoreError::UnknownNode {
                path: PathBuf::from("<memory>"),
                line: 0,
                node: if from >= n { from.to_string() } else { to.to_string() },
            });
        }
        if !(cost.is_finite() && cost >= 0.0) {
            return Err(CoreError::Invalid {
                path: PathBuf::from("<memory>"),
                line: 0,
                message: format!("edge cost must be finite and ≥ 0, found {cost}"),
            });
        }
        self.adjacency[from].push((to, cost));
        self.edge_count += 1;
        Ok(())
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.names.len()
    }

    /// Number of directed edges.
    pub fn edge_count(&self) -> usize {
        self.edge_count
    }

    /// Outgoing edges of `node` as `(target, cost)`.
    pub fn neighbors(&self, node: usize) -> &[(usize, f64)] {
        &self.adjacency[node]
    }

    /// The name of a node.
    pub fn name(&self, node: usize) -> &str {
        &self.names[node]
    }

    /// The position of a node (m), when the file gave one.
    pub fn position(&self, node: usize) -> Option<(f64, f64)> {
        self.positions[node]
    }

    /// The index of the node with this name.
    pub fn node(&self, name: &str) -> Option<usize> {
        self.index.get(name).copied()
    }

    /// Reads a graph from `.csv` (lines `from,to,cost[,both]`) or `.json`
    /// (`{"nodes":[{"id","x","y"}], "edges":[{"from","to","cost","bidirectional"}]}`).
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = crate::read_text(path)?;
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")) {
            Self::parse_json(&text, path)
        } else {
            Self::parse_csv(&text, path)
        }
    }

    /// Parses CSV edges: `from,to,cost` with an optional fourth column `both`/`true`/`1` for an
    /// undirected edge; `#` starts a comment; a first line starting with `from` is a header.
    pub fn parse_csv(text: &str, path: &Path) -> Result<Self> {
        let mut graph = Self::new();
        for (n, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("").trim();
            if line.is_empty() || (n == 0 && line.to_ascii_lowercase().starts_with("from")) {
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            let syntax = |expected: &str| CoreError::Syntax {
                path: path.to_path_buf(),
                line: n + 1,
                expected: expected.to_string(),
                found: shorten(line),
            };
            if !(3..=4).contains(&fields.len()) || fields[0].is_empty() || fields[1].is_empty() {
                return Err(syntax("`from,to,cost[,both]`"));
            }
            let cost: f64 = fields[2].parse().map_err(|_| syntax("a number in the cost column"))?;
            if !(cost.is_finite() && cost >= 0.0) {
                return Err(syntax("a finite, non-negative cost"));
            }
            let both = match fields.get(3).map(|s| s.to_ascii_lowercase()) {
                None => false,
                Some(s) if matches!(s.as_str(), "both" | "true" | "1" | "yes") => true,
                Some(s) if matches!(s.as_str(), "" | "false" | "0" | "no") => false,
                Some(_) => return Err(syntax("`both`/`true` or `false` in column 4")),
            };
            let u = graph.add_node(fields[0], None);
            let v = graph.add_node(fields[1], None);
            graph.adjacency[u].push((v, cost));
            graph.edge_count += 1;
            if both {
                graph.adjacency[v].push((u, cost));
                graph.edge_count += 1;
            }
        }
        Ok(graph)
    }

    /// Parses the JSON form; every edge must name declared nodes when a node list is given.
    pub fn parse_json(text: &str, path: &Path) -> Result<Self> {
        let file: GraphFile = serde_json::from_str(text).map_err(|e| CoreError::Invalid {
            path: path.to_path_buf(),
            line: e.line(),
            message: e.to_string(),
        })?;
        let mut graph = Self::new();
        let declared = !file.nodes.is_empty();
        for node in &file.nodes {
            let position = match (node.x, node.y) {
                (Some(x), Some(y)) => Some((x, y)),
                _ => None,
            };
            graph.add_node(&node.id, position);
        }
        let line_of = |needle: &str| text.find(needle).map_or(0, |at| text[..at].lines().count().max(1));
        for edge in &file.edges {
            let mut endpoint = |name: &str| -> Result<usize> {
                match graph.node(name) {
                    Some(i) => Ok(i),
                    None if declared => Err(CoreError::UnknownNode {
                        path: path.to_path_buf(),
                        line: line_of(&format!("\"{name}\"")),
                        node: name.to_string(),
                    }),
                    None => Ok(graph.add_node(name, None)),
                }
            };
            let u = endpoint(&edge.from)?;
            let v = endpoint(&edge.to)?;
            let cost = match edge.cost {
                Some(c) => c,
                None => match (graph.position(u), graph.position(v)) {
                    (Some(a), Some(b)) => (a.0 - b.0).hypot(a.1 - b.1),
                    _ => {
                        return Err(CoreError::Invalid {
                            path: path.to_path_buf(),
                            line: line_of(&format!("\"{}\"", edge.to)),
                            message: format!(
                                "edge {} → {} has no cost and its nodes have no positions",
                                edge.from, edge.to
                            ),
                        });
                    }
                },
            };
            let with_line = |e: CoreError| match e {
                CoreError::Invalid { message, .. } => CoreError::Invalid {
                    path: path.to_path_buf(),
                    line: line_of(&format!("\"{}\"", edge.from)),
                    message,
                },
                other => other,
            };
            graph.add_edge(u, v, cost).map_err(with_line)?;
            if edge.bidirectional {
                graph.add_edge(v, u, cost).map_err(with_line)?;
            }
        }
        Ok(graph)
    }

    /// The JSON form of the graph (round-trips through [`Graph::parse_json`]).
    pub fn to_json(&self) -> serde_json::Value {
        let nodes: Vec<NodeEntry> = (0..self.node_count())
            .map(|i| NodeEntry {
                id: self.names[i].clone(),
                x: self.positions[i].map(|p| p.0),
                y: self.positions[i].map(|p| p.1),
            })
            .collect();
        let edges: Vec<EdgeEntry> = (0..self.node_count())
            .flat_map(|u| {
                self.adjacency[u].iter().map(move |&(v, c)| EdgeEntry {
                    from: self.names[u].clone(),
                    to: self.names[v].clone(),
                    cost: Some(c),
                    bidirectional: false,
                })
            })
            .collect();
        serde_json::json!({ "nodes": nodes, "edges": edges })
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GraphFile {
    #[serde(default)]
    nodes: Vec<NodeEntry>,
    edges: Vec<EdgeEntry>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct NodeEntry {
    id: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    x: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    y: Option<f64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct EdgeEntry {
    from: String,
    to: String,
    #[serde(default)]
    cost: Option<f64>,
    #[serde(default)]
    bidirectional: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_with_header_and_undirected_edges() {
        let g = Graph::parse_csv("from,to,cost\na,b,2\nb,c,1.5,both\n", Path::new("g.csv")).unwrap();
        assert_eq!((g.node_count(), g.edge_count()), (3, 3));
        let c = g.node("c").unwrap();
        assert_eq!(g.neighbors(c), &[(g.node("b").unwrap(), 1.5)]);
    }

    #[test]
    fn csv_errors_name_the_line() {
        let err = Graph::parse_csv("a,b,1\na,b,x\n", Path::new("g.csv")).unwrap_err();
        assert_eq!(err.to_string(), "g.csv:2: expected a number in the cost column, found `a,b,x`");
        let err = Graph::parse_csv("a,b,-1\n", Path::new("g.csv")).unwrap_err();
        assert_eq!(err.to_string(), "g.csv:1: expected a finite, non-negative cost, found `a,b,-1`");
    }

    #[test]
    fn json_round_trips_and_fills_costs_from_positions() {
        let text = r#"{"nodes":[{"id":"a","x":0,"y":0},{"id":"b","x":3,"y":4}],
                       "edges":[{"from":"a","to":"b","bidirectional":true}]}"#;
        let g = Graph::parse_json(text, Path::new("g.json")).unwrap();
        assert_eq!(g.neighbors(0), &[(1, 5.0)]);
        let again = Graph::parse_json(&g.to_json().to_string(), Path::new("g.json")).unwrap();
        assert_eq!(again, g);
    }

    #[test]
    fn json_edge_to_undeclared_node_names_it_and_its_line() {
        let text = "{\"nodes\":[{\"id\":\"a\"}],\n\"edges\":[{\"from\":\"a\",\"to\":\"zz\",\"cost\":1}]}";
        let err = Graph::parse_json(text, Path::new("g.json")).unwrap_err();
        assert_eq!(err.to_string(), "g.json:2: unknown node `zz`");
    }
}
