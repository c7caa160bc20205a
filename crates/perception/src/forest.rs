//! Classification trees (CART with Gini impurity), random forests of them, and a k-nearest-
//! neighbour baseline, for small tabular data such as terrain features.

use crate::error::{PerceptionError, Result};
use crate::kmeans::Scaler;
use rand::Rng;
use rand::seq::SliceRandom;
use rayon::prelude::*;
use serde::Serialize;

/// How many features a split may look at.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum MaxFeatures {
    /// Every feature (a plain CART tree).
    All,
    /// `⌈√d⌉` of `d` features, drawn anew at every node (the usual random-forest choice).
    Sqrt,
    /// A fixed number (clamped to `1..=d`).
    Count(usize),
}

impl MaxFeatures {
    fn resolve(self, d: usize) -> usize {
        match self {
            Self::All => d,
            Self::Sqrt => ((d as f64).sqrt().ceil() as usize).clamp(1, d),
            Self::Count(n) => n.clamp(1, d),
        }
    }
}

/// Growth limits of one tree.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TreeParams {
    /// Depth limit (the root has depth 0).
    pub max_depth: usize,
    /// A node with fewer samples than this becomes a leaf.
    pub min_samples_split: usize,
    /// Each child of a split keeps at least this many samples.
    pub min_samples_leaf: usize,
    /// Features considered per split.
    pub max_features: MaxFeatures,
}

impl Default for TreeParams {
    /// Fully grown CART trees over all features, as scikit-learn's defaults.
    fn default() -> Self {
        Self { max_depth: 32, min_samples_split: 2, min_samples_leaf: 1, max_features: MaxFeatures::All }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
enum Node {
    /// Class probabilities of the training samples that reached the leaf.
    Leaf(Vec<f64>),
    /// `x[feature] <= threshold` goes left.
    Split { feature: usize, threshold: f64, left: usize, right: usize },
}

/// A CART classification tree grown by Gini impurity.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DecisionTree {
    nodes: Vec<Node>,
    n_classes: usize,
    n_features: usize,
    /// Unnormalized impurity decrease per feature, weighted by the samples at each split.
    importance: Vec<f64>,
}

fn check_data(rows: &[Vec<f64>], labels: &[usize], what: &'static str) -> Result<(usize, usize)> {
    if rows.is_empty() {
        return Err(PerceptionError::TooFewPoints { what, needed: 1, got: 0 });
    }
    if labels.len() != rows.len() {
        return Err(PerceptionError::Degenerate { what, reason: "one label per row is needed" });
    }
    let d = rows[0].len();
    if d == 0 || rows.iter().any(|r| r.len() != d || r.iter().any(|x| !x.is_finite())) {
        return Err(PerceptionError::Degenerate { what, reason: "rows must be non-empty, of one width, finite" });
    }
    let n_classes = labels.iter().max().map_or(0, |m| m + 1);
    Ok((d, n_classes))
}

fn check_row(row: &[f64], d: usize, what: &'static str) -> Result<()> {
    if row.len() != d || row.iter().any(|x| !x.is_finite()) {
        return Err(PerceptionError::Degenerate {
            what,
            reason: "query row must be finite and as wide as the training rows",
        });
    }
    Ok(())
}

fn gini(counts: &[f64], total: f64) -> f64 {
    if total <= 0.0 {
        return 0.0;
    }
    1.0 - counts.iter().map(|c| (c / total).powi(2)).sum::<f64>()
}

struct Grower<'a, R: Rng> {
    rows: &'a [Vec<f64>],
    labels: &'a [usize],
    n_classes: usize,
    params: TreeParams,
    rng: &'a mut R,
    nodes: Vec<Node>,
    importance: Vec<f64>,
}

impl<R: Rng> Grower<'_, R> {
    fn counts(&self, idx: &[usize]) -> Vec<f64> {
        let mut c = vec![0.0; self.n_classes];
        for &i in idx {
            c[self.labels[i]] += 1.0;
        }
        c
    }

    fn leaf(&mut self, counts: &[f64]) -> usize {
        let total: f64 = counts.iter().sum();
        self.nodes.push(Node::Leaf(counts.iter().map(|c| c / total).collect()));
        self.nodes.len() - 1
    }

    /// Grows the subtree of the samples `idx` (a bootstrap may repeat indices) and returns its root.
    fn grow(&mut self, idx: &mut [usize], depth: usize) -> usize {
        let counts = self.counts(idx);
        let n = idx.len() as f64;
        let impurity = gini(&counts, n);
        if depth >= self.params.max_depth || idx.len() < self.params.min_samples_split.max(2) || impurity <= 0.0 {
            return self.leaf(&counts);
        }
        let d = self.rows[0].len();
        let mut features: Vec<usize> = (0..d).collect();
        features.shuffle(&mut *self.rng);
        let k = self.params.max_features.resolve(d);
        let min_leaf = self.params.min_samples_leaf.max(1);
        // (weighted child impurity, feature, threshold)
        let mut best: Option<(f64, usize, f64)> = None;
        // As in scikit-learn, keep drawing features past `k` while none of them could split.
        for (tried, &f) in features.iter().enumerate() {
            if tried >= k && best.is_some() {
                break;
            }
            idx.sort_by(|&a, &b| self.rows[a][f].total_cmp(&self.rows[b][f]));
            let mut left = vec![0.0; self.n_classes];
            let mut right = counts.clone();
            for s in 1..idx.len() {
                let moved = self.labels[idx[s - 1]];
                left[moved] += 1.0;
                right[moved] -= 1.0;
                let (lo, hi) = (self.rows[idx[s - 1]][f], self.rows[idx[s]][f]);
                if lo >= hi || s < min_leaf || idx.len() - s < min_leaf {
                    continue;
                }
                let (nl, nr) = (s as f64, n - s as f64);
                let child = (nl * gini(&left, nl) + nr * gini(&right, nr)) / n;
                // Strictly better only: ties keep the earlier candidate, so the draw order decides.
                if best.is_none_or(|(b, _, _)| child < b) {
                    // The midpoint, unless rounding lands it on `hi`.
                    let mid = lo + (hi - lo) / 2.0;
                    best = Some((child, f, if mid < hi { mid } else { lo }));
                }
            }
        }
        let Some((child, feature, threshold)) = best else {
            return self.leaf(&counts);
        };
        self.importance[feature] += n * (impurity - child);
        let split_at = partition_front(idx, |&i| self.rows[i][feature] <= threshold);
        let me = self.nodes.len();
        self.nodes.push(Node::Split { feature, threshold, left: 0, right: 0 });
        let (l, r) = idx.split_at_mut(split_at);
        let left = self.grow(l, depth + 1);
        let right = self.grow(r, depth + 1);
        self.nodes[me] = Node::Split { feature, threshold, left, right };
        me
    }
}

/// Moves the elements satisfying `pred` to the front (keeping their order) and returns their count.
fn partition_front(idx: &mut [usize], pred: impl Fn(&usize) -> bool) -> usize {
    let (yes, no): (Vec<usize>, Vec<usize>) = idx.iter().partition(|i| pred(i));
    let k = yes.len();
    for (slot, v) in idx.iter_mut().zip(yes.into_iter().chain(no)) {
        *slot = v;
    }
    k
}

impl DecisionTree {
    /// Grows a tree on `rows` with class `labels` (`0..n_classes`), drawing feature subsets from
    /// `seed`.
    pub fn fit(rows: &[Vec<f64>], labels: &[usize], params: TreeParams, seed: u64) -> Result<Self> {
        let (d, n_classes) = check_data(rows, labels, "decision tree")?;
        let mut idx: Vec<usize> = (0..rows.len()).collect();
        let mut rng = ferrobot_core::seeded_rng(seed);
        Ok(Self::grow(rows, labels, &mut idx, d, n_classes, params, &mut rng))
    }

    fn grow<R: Rng>(
        rows: &[Vec<f64>],
        labels: &[usize],
        idx: &mut [usize],
        d: usize,
        n_classes: usize,
        params: TreeParams,
        rng: &mut R,
    ) -> Self {
        let mut g = Grower { rows, labels, n_classes, params, rng, nodes: Vec::new(), importance: vec![0.0; d] };
        g.grow(idx, 0);
        Self { nodes: g.nodes, n_classes, n_features: d, importance: g.importance }
    }

    /// Class probabilities of `row` (the class shares of its leaf's training samples).
    pub fn predict_proba(&self, row: &[f64]) -> Result<Vec<f64>> {
        check_row(row, self.n_features, "decision tree")?;
        Ok(self.leaf_of(row).to_vec())
    }

    fn leaf_of(&self, row: &[f64]) -> &[f64] {
        let mut at = 0;
        loop {
            match &self.nodes[at] {
                Node::Leaf(p) => return p,
                Node::Split { feature, threshold, left, right } => {
                    at = if row[*feature] <= *threshold { *left } else { *right };
                }
            }
        }
    }

    /// The most probable class of `row` (the lowest index on ties).
    pub fn predict(&self, row: &[f64]) -> Result<usize> {
        Ok(argmax(&self.predict_proba(row)?))
    }

    /// Number of nodes (splits and leaves).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Depth of the deepest leaf.
    pub fn depth(&self) -> usize {
        fn walk(nodes: &[Node], at: usize) -> usize {
            match &nodes[at] {
                Node::Leaf(_) => 0,
                Node::Split { left, right, .. } => 1 + walk(nodes, *left).max(walk(nodes, *right)),
            }
        }
        walk(&self.nodes, 0)
    }

    /// Mean decrease in impurity per feature, normalized to sum to 1 (all zeros for a lone leaf).
    pub fn feature_importances(&self) -> Vec<f64> {
        normalized(&self.importance)
    }
}

fn normalized(v: &[f64]) -> Vec<f64> {
    let total: f64 = v.iter().sum();
    if total > 0.0 { v.iter().map(|x| x / total).collect() } else { vec![0.0; v.len()] }
}

fn argmax(p: &[f64]) -> usize {
    let mut best = 0;
    for (i, v) in p.iter().enumerate() {
        if *v > p[best] {
            best = i;
        }
    }
    best
}

/// Settings of a random forest.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ForestParams {
    /// Number of trees.
    pub trees: usize,
    /// Growth limits of every tree; `max_features` is the per-split feature subsample.
    pub tree: TreeParams,
    /// Grow each tree on a bootstrap sample (n draws with replacement) rather than all rows.
    pub bootstrap: bool,
}

impl Default for ForestParams {
    /// 100 fully grown trees on bootstrap samples, √d features per split (scikit-learn's defaults).
    fn default() -> Self {
        Self {
            trees: 100,
            tree: TreeParams { max_features: MaxFeatures::Sqrt, ..TreeParams::default() },
            bootstrap: true,
        }
    }
}

/// A random forest: bagged CART trees with per-split feature subsampling, soft voting.
///
/// ```
/// use ferrobot_perception::{ForestParams, RandomForest};
///
/// // Class 1 where x + y > 1 on a 10 × 10 grid.
/// let rows: Vec<Vec<f64>> = (0..100).map(|i| vec![f64::from(i % 10) / 9.0, f64::from(i / 10) / 9.0]).collect();
/// let labels: Vec<usize> = rows.iter().map(|r| usize::from(r[0] + r[1] > 1.0)).collect();
/// let forest = RandomForest::fit(&rows, &labels, ForestParams { trees: 25, ..ForestParams::default() }, 1)?;
/// assert_eq!(forest.predict(&[0.1, 0.2])?, 0);
/// assert_eq!(forest.predict(&[0.9, 0.8])?, 1);
/// # Ok::<(), ferrobot_perception::PerceptionError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RandomForest {
    trees: Vec<DecisionTree>,
    n_classes: usize,
    n_features: usize,
}

impl RandomForest {
    /// Grows `params.trees` trees in parallel. Tree `t` draws its bootstrap and feature subsets
    /// from its own stream of `seed`, so the forest is the same for a seed whatever the thread
    /// count or scheduling.
    pub fn fit(rows: &[Vec<f64>], labels: &[usize], params: ForestParams, seed: u64) -> Result<Self> {
        let (d, n_classes) = check_data(rows, labels, "random forest")?;
        if params.trees == 0 {
            return Err(PerceptionError::InvalidParameter { field: "trees", value: 0.0, reason: "must be ≥ 1" });
        }
        let n = rows.len();
        let trees = (0..params.trees)
            .into_par_iter()
            .map(|t| {
                let mut rng = ferrobot_core::seeded_stream(seed, t as u64);
                let mut idx: Vec<usize> =
                    if params.bootstrap { (0..n).map(|_| rng.random_range(0..n)).collect() } else { (0..n).collect() };
                DecisionTree::grow(rows, labels, &mut idx, d, n_classes, params.tree, &mut rng)
            })
            .collect();
        Ok(Self { trees, n_classes, n_features: d })
    }

    /// Mean of the trees' class probabilities for `row`.
    pub fn predict_proba(&self, row: &[f64]) -> Result<Vec<f64>> {
        check_row(row, self.n_features, "random forest")?;
        let mut p = vec![0.0; self.n_classes];
        for tree in &self.trees {
            for (acc, v) in p.iter_mut().zip(tree.leaf_of(row)) {
                *acc += v;
            }
        }
        let k = self.trees.len() as f64;
        Ok(p.into_iter().map(|v| v / k).collect())
    }

    /// The class with the highest mean probability (the lowest index on ties).
    pub fn predict(&self, row: &[f64]) -> Result<usize> {
        Ok(argmax(&self.predict_proba(row)?))
    }

    /// Predictions for many rows, in parallel.
    pub fn predict_all(&self, rows: &[Vec<f64>]) -> Result<Vec<usize>> {
        rows.par_iter().map(|r| self.predict(r)).collect()
    }

    /// The trees.
    pub fn trees(&self) -> &[DecisionTree] {
        &self.trees
    }

    /// Mean over trees of each tree's normalized impurity decrease, normalized to sum to 1.
    pub fn feature_importances(&self) -> Vec<f64> {
        let mut sum = vec![0.0; self.n_features];
        for tree in &self.trees {
            for (acc, v) in sum.iter_mut().zip(tree.feature_importances()) {
                *acc += v;
            }
        }
        normalized(&sum)
    }
}

/// k-nearest-neighbour classification on standardized features (the baseline a forest must beat).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KNearest {
    scaler: Scaler,
    rows: Vec<Vec<f64>>,
    labels: Vec<usize>,
    n_classes: usize,
    k: usize,
}

impl KNearest {
    /// Stores the standardized training rows.
    pub fn fit(rows: &[Vec<f64>], labels: &[usize], k: usize) -> Result<Self> {
        let (_, n_classes) = check_data(rows, labels, "k-NN")?;
        if k == 0 {
            return Err(PerceptionError::InvalidParameter { field: "k", value: 0.0, reason: "must be ≥ 1" });
        }
        let scaler = Scaler::fit(rows)?;
        let scaled = rows.iter().map(|r| scaler.transform(r)).collect();
        Ok(Self { scaler, rows: scaled, labels: labels.to_vec(), n_classes, k })
    }

    /// The majority class among the `k` nearest training rows; ties go to the class whose
    /// nearest member is closest.
    pub fn predict(&self, row: &[f64]) -> Result<usize> {
        check_row(row, self.scaler.mean.len(), "k-NN")?;
        let q = self.scaler.transform(row);
        let mut dist: Vec<(f64, usize)> = self
            .rows
            .iter()
            .zip(&self.labels)
            .map(|(r, &l)| (r.iter().zip(&q).map(|(a, b)| (a - b).powi(2)).sum::<f64>(), l))
            .collect();
        let k = self.k.min(dist.len());
        dist.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut near = dist[..k].to_vec();
        near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut votes = vec![0usize; self.n_classes];
        for (_, l) in &near {
            votes[*l] += 1;
        }
        let top = votes.iter().copied().max().unwrap_or(0);
        Ok(near.iter().find(|(_, l)| votes[*l] == top).map_or(0, |(_, l)| *l))
    }

    /// Predictions for many rows, in parallel.
    pub fn predict_all(&self, rows: &[Vec<f64>]) -> Result<Vec<usize>> {
        rows.par_iter().map(|r| self.predict(r)).collect()
    }
}
