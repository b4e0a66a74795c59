//! The directed energy graph of §4.3.2 (Fig. 9): one layer of nodes per discrete point,
//! edges only between neighbouring layers, plus the virtual start and end nodes. Because
//! every edge goes from layer j to layer j + 1 the graph is a DAG, so the exact shortest
//! path is one forward dynamic-programming sweep; Dijkstra (the paper's choice) is kept to
//! show both give the same optimum.
//!
//! Edge costs are stored densely per layer pair (`n_j × n_{j+1}`, +∞ for "no edge"):
//! memory is Σ n_j n_{j+1} f64, bounded by the IK's solution count squared per layer.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// No feasible path: the first layer that cannot be reached from the start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("no feasible path: layer {layer} cannot be reached from layer {}", layer.saturating_sub(1))]
pub struct Disconnected {
    /// Index of the first unreachable layer (0 when a layer is empty).
    pub layer: usize,
}

/// A path through the graph: one node index per layer, and its total cost.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphPath {
    /// Node index in each layer.
    pub nodes: Vec<usize>,
    /// Sum of the edge costs.
    pub cost: f64,
}

/// A layered DAG with dense per-layer-pair edge costs.
#[derive(Debug, Clone, PartialEq)]
pub struct LayeredGraph {
    layer_sizes: Vec<usize>,
    /// Start of each layer pair's cost block in `costs`.
    offsets: Vec<usize>,
    costs: Vec<f64>,
}

impl LayeredGraph {
    /// A graph with the given layer sizes and no edges.
    pub fn new(layer_sizes: Vec<usize>) -> Self {
        let mut offsets = Vec::with_capacity(layer_sizes.len());
        let mut total = 0;
        for w in layer_sizes.windows(2) {
            offsets.push(total);
            total += w[0] * w[1];
        }
        Self { layer_sizes, offsets, costs: vec![f64::INFINITY; total] }
    }

    /// Builds every edge from `cost(j, a, b)`: `None` means no edge.
    pub fn from_fn(
        layer_sizes: Vec<usize>,
        mut cost: impl FnMut(usize, usize, usize) -> Option<f64>,
    ) -> Self {
        let mut g = Self::new(layer_sizes);
        for j in 0..g.n_layers().saturating_sub(1) {
            for a in 0..g.layer_sizes[j] {
                for b in 0..g.layer_sizes[j + 1] {
                    if let Some(c) = cost(j, a, b) {
                        g.set(j, a, b, c);
                    }
                }
            }
        }
        g
    }

    /// Number of layers (discrete points).
    pub fn n_layers(&self) -> usize {
        self.layer_sizes.len()
    }

    /// Number of nodes in layer `j`.
    pub fn layer_size(&self, j: usize) -> usize {
        self.layer_sizes[j]
    }

    /// Number of finite edges.
    pub fn n_edges(&self) -> usize {
        self.costs.iter().filter(|c| c.is_finite()).count()
    }

    #[inline]
    fn index(&self, j: usize, a: usize, b: usize) -> usize {
        self.offsets[j] + a * self.layer_sizes[j + 1] + b
    }

    /// Cost of the edge from node `a` of layer `j` to node `b` of layer `j + 1` (+∞: none).
    #[inline]
    pub fn cost(&self, j: usize, a: usize, b: usize) -> f64 {
        self.costs[self.index(j, a, b)]
    }

    /// Sets an edge cost (+∞ removes the edge).
    #[inline]
    pub fn set(&mut self, j: usize, a: usize, b: usize, cost: f64) {
        let i = self.index(j, a, b);
        self.costs[i] = cost;
    }

    /// The block of edge costs between layers `j` and `j + 1`, row-major by source node.
    pub fn layer_costs(&self, j: usize) -> &[f64] {
        let start = self.offsets[j];
        &self.costs[start..start + self.layer_sizes[j] * self.layer_sizes[j + 1]]
    }

    /// Mutable access to that block, for filling it in parallel.
    pub fn layer_costs_mut(&mut self, j: usize) -> &mut [f64] {
        let start = self.offsets[j];
        let len = self.layer_sizes[j] * self.layer_sizes[j + 1];
        &mut self.costs[start..start + len]
    }

    /// Cost of a given path (+∞ if it uses a missing edge).
    pub fn path_cost(&self, nodes: &[usize]) -> f64 {
        nodes.windows(2).enumerate().map(|(j, w)| self.cost(j, w[0], w[1])).sum()
    }

    /// The exact minimum-cost path from the start (any node of layer 0, cost 0) to the
    /// end (any node of the last layer, cost 0), by one forward DP sweep over the DAG.
    /// Ties go to the lowest node index, so the result is deterministic.
    pub fn shortest_path(&self) -> Result<GraphPath, Disconnected> {
        self.shortest_path_starting(None)
    }

    /// [`LayeredGraph::shortest_path`] from layer-0 node `start` only, if given: the other
    /// first-layer nodes start at +∞ instead of 0, which is what cutting their outgoing
    /// edges to +∞ did (no candidate through them is ever finite).
    fn shortest_path_starting(&self, start: Option<usize>) -> Result<GraphPath, Disconnected> {
        let n = self.n_layers();
        if n == 0 || self.layer_sizes[0] == 0 {
            return Err(Disconnected { layer: 0 });
        }
        let mut dist: Vec<f64> = (0..self.layer_sizes[0])
            .map(|a| if start.is_none_or(|s| s == a) { 0.0 } else { f64::INFINITY })
            .collect();
        let mut parents: Vec<Vec<usize>> = Vec::with_capacity(n);
        parents.push(vec![usize::MAX; self.layer_sizes[0]]);
        for j in 0..n - 1 {
            let next = self.layer_sizes[j + 1];
            let mut nd = vec![f64::INFINITY; next];
            let mut par = vec![usize::MAX; next];
            let block = self.layer_costs(j);
            for (a, &da) in dist.iter().enumerate() {
                if !da.is_finite() {
                    continue;
                }
                let row = &block[a * next..(a + 1) * next];
                for (b, &c) in row.iter().enumerate() {
                    let cand = da + c;
                    if cand < nd[b] {
                        nd[b] = cand;
                        par[b] = a;
                    }
                }
            }
            if nd.iter().all(|d| !d.is_finite()) {
                return Err(Disconnected { layer: j + 1 });
            }
            dist = nd;
            parents.push(par);
        }
        let (mut best, mut cost) = (usize::MAX, f64::INFINITY);
        for (b, &d) in dist.iter().enumerate() {
            if d < cost {
                (best, cost) = (b, d);
            }
        }
        let mut nodes = vec![0; n];
        nodes[n - 1] = best;
        for j in (1..n).rev() {
            nodes[j - 1] = parents[j][nodes[j]];
        }
        Ok(GraphPath { nodes, cost })
    }

    /// The same optimum by Dijkstra's algorithm over the explicit start/end graph (the
    /// paper's Step 5). Slower than [`LayeredGraph::shortest_path`]; kept as its check.
    pub fn dijkstra(&self) -> Result<GraphPath, Disconnected> {
        let n = self.n_layers();
        if n == 0 || self.layer_sizes[0] == 0 {
            return Err(Disconnected { layer: 0 });
        }
        // Global ids: layer offsets, then the end node.
        let mut first = Vec::with_capacity(n + 1);
        let mut total = 0;
        for &s in &self.layer_sizes {
            first.push(total);
            total += s;
        }
        first.push(total);
        let end = total;
        let mut dist = vec![f64::INFINITY; total + 1];
        let mut parent = vec![usize::MAX; total + 1];
        let mut heap = BinaryHeap::new();
        for a in 0..self.layer_sizes[0] {
            dist[a] = 0.0;
            heap.push(Entry { dist: 0.0, id: a });
        }
        let layer_of = |id: usize| first.partition_point(|&f| f <= id) - 1;
        while let Some(Entry { dist: d, id }) = heap.pop() {
            if d > dist[id] || id == end {
                if id == end {
                    break;
                }
                continue;
            }
            let j = layer_of(id);
            let a = id - first[j];
            if j == n - 1 {
                if d < dist[end] {
                    dist[end] = d;
                    parent[end] = id;
                    heap.push(Entry { dist: d, id: end });
                }
                continue;
            }
            for b in 0..self.layer_sizes[j + 1] {
                let c = self.cost(j, a, b);
                let nb = first[j + 1] + b;
                if d + c < dist[nb] {
                    dist[nb] = d + c;
                    parent[nb] = id;
                    heap.push(Entry { dist: d + c, id: nb });
                }
            }
        }
        if !dist[end].is_finite() {
            // Name the first layer nothing reached.
            let layer =
                (0..n).find(|&j| (first[j]..first[j + 1]).all(|i| !dist[i].is_finite())).unwrap_or(n - 1);
            return Err(Disconnected { layer });
        }
        let mut nodes = vec![0; n];
        let mut id = parent[end];
        for j in (0..n).rev() {
            nodes[j] = id - first[j];
            id = parent[id];
        }
        Ok(GraphPath { nodes, cost: dist[end] })
    }

    /// The paper's Step 6: set one edge of the best path at a time to +∞, re-solve, and
    /// keep the distinct results; returns up to `k` paths, best first, the optimum included.
    /// (Not Yen's algorithm: alternatives that differ from the optimum in two edges only
    /// appear if blocking one of those edges leads to them — as in the paper.)
    pub fn k_best_by_edge_blocking(&self, k: usize) -> Result<Vec<GraphPath>, Disconnected> {
        let identity: Vec<Vec<usize>> = self.layer_sizes.iter().map(|&n| (0..n).collect()).collect();
        self.k_best_by_class_blocking(k, &identity)
    }

    /// Step 6 over classes of physically identical nodes: `class[j][a]` names node a's
    /// class in layer j (for the planner: equal joint angles modulo 2π). Blocking an edge
    /// blocks every edge between the same two classes, and paths through the same classes
    /// count as one, so the alternatives are physically distinct motions rather than the
    /// optimum with a joint shifted by a full turn.
    ///
    /// Each re-solve runs over the finite edges only (collected once), so Step 6 costs
    /// N_dis sweeps over the real edges rather than over every node pair.
    pub fn k_best_by_class_blocking(
        &self,
        k: usize,
        class: &[Vec<usize>],
    ) -> Result<Vec<GraphPath>, Disconnected> {
        let best = self.shortest_path()?;
        let edges = self.finite_edges();
        let classes_of =
            |p: &GraphPath| -> Vec<usize> { p.nodes.iter().enumerate().map(|(j, &a)| class[j][a]).collect() };
        let mut found = vec![best.clone()];
        let mut seen = vec![classes_of(&best)];
        for j in 0..best.nodes.len().saturating_sub(1) {
            let blocked = (j, class[j][best.nodes[j]], class[j + 1][best.nodes[j + 1]]);
            let skip = |jj: usize, a: usize, b: usize| {
                jj == blocked.0 && class[jj][a] == blocked.1 && class[jj + 1][b] == blocked.2
            };
            if let Some(p) = self.sparse_shortest_path(&edges, skip) {
                let c = classes_of(&p);
                if !seen.contains(&c) {
                    seen.push(c);
                    found.push(p);
                }
            }
        }
        // Stable: among equal costs the optimum stays first, then the order found.
        found.sort_by(|x, y| x.cost.total_cmp(&y.cost));
        found.truncate(k.max(1));
        Ok(found)
    }

    /// The finite edges of each layer pair, as (from, to, cost) in row-major order.
    fn finite_edges(&self) -> Vec<Vec<(usize, usize, f64)>> {
        (0..self.n_layers().saturating_sub(1))
            .map(|j| {
                let next = self.layer_sizes[j + 1];
                self.layer_costs(j)
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| c.is_finite())
                    .map(|(i, &c)| (i / next, i % next, c))
                    .collect()
            })
            .collect()
    }

    /// The DP of [`LayeredGraph::shortest_path`] over `edges`, leaving out those `skip`
    /// names; same tie-breaking (edges visited in row-major order, strict improvement).
    fn sparse_shortest_path(
        &self,
        edges: &[Vec<(usize, usize, f64)>],
        skip: impl Fn(usize, usize, usize) -> bool,
    ) -> Option<GraphPath> {
        let n = self.n_layers();
        // One flat parent table and two distance rows for the whole DP: k-best runs it once
        // per layer of the optimum, and per-layer vectors were most of its cost.
        let widest = self.layer_sizes.iter().copied().max().unwrap_or(0);
        let mut start = Vec::with_capacity(n + 1);
        start.push(0);
        for &size in &self.layer_sizes {
            start.push(start[start.len() - 1] + size);
        }
        let mut parents = vec![usize::MAX; start[n]];
        let mut dist = vec![0.0; widest];
        let mut nd = vec![f64::INFINITY; widest];
        dist.truncate(self.layer_sizes[0]);
        for (j, layer) in edges.iter().enumerate() {
            let size = self.layer_sizes[j + 1];
            nd.clear();
            nd.resize(size, f64::INFINITY);
            let par = &mut parents[start[j + 1]..start[j + 2]];
            for &(a, b, c) in layer {
                let cand = dist[a] + c;
                if cand < nd[b] && !skip(j, a, b) {
                    nd[b] = cand;
                    par[b] = a;
                }
            }
            std::mem::swap(&mut dist, &mut nd);
        }
        let (best, cost) = dist
            .iter()
            .enumerate()
            .fold((usize::MAX, f64::INFINITY), |acc, (b, &d)| if d < acc.1 { (b, d) } else { acc });
        if !cost.is_finite() {
            return None;
        }
        let mut nodes = vec![0; n];
        nodes[n - 1] = best;
        for j in (1..n).rev() {
            nodes[j - 1] = parents[start[j] + nodes[j]];
        }
        Some(GraphPath { nodes, cost })
    }

    /// The cheapest path starting at node `start` of layer 0.
    pub fn shortest_path_from(&self, start: usize) -> Result<GraphPath, Disconnected> {
        // Only `start` may begin a path (the branch table asks once per start node, so the
        // graph is not copied to cut the others' edges). A single layer has no edges to cut.
        let p = if self.n_layers() > 1 {
            self.shortest_path_starting(Some(start))?
        } else {
            self.shortest_path()?
        };
        if p.nodes[0] != start {
            return Err(Disconnected { layer: 1 });
        }
        Ok(p)
    }
}

#[derive(Debug, PartialEq)]
struct Entry {
    dist: f64,
    id: usize,
}

impl Eq for Entry {}

impl Ord for Entry {
    // Min-heap on distance, then on id for determinism.
    fn cmp(&self, other: &Self) -> Ordering {
        other.dist.total_cmp(&self.dist).then_with(|| other.id.cmp(&self.id))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Every path by brute force: the reference optimum.
    fn brute_force(g: &LayeredGraph) -> Option<(f64, Vec<Vec<usize>>)> {
        let mut all = vec![vec![]];
        for j in 0..g.n_layers() {
            all = all
                .into_iter()
                .flat_map(|p: Vec<usize>| {
                    (0..g.layer_size(j)).map(move |b| {
                        let mut q = p.clone();
                        q.push(b);
                        q
                    })
                })
                .collect();
        }
        let mut paths: Vec<(f64, Vec<usize>)> = all.into_iter().map(|p| (g.path_cost(&p), p)).collect();
        paths.retain(|(c, _)| c.is_finite());
        paths.sort_by(|a, b| a.0.total_cmp(&b.0));
        let best = paths.first()?.0;
        Some((best, paths.into_iter().map(|(_, p)| p).collect()))
    }

    fn arb_graph() -> impl Strategy<Value = LayeredGraph> {
        (proptest::collection::vec(1usize..4, 2..6), any::<u64>()).prop_map(|(sizes, seed)| {
            let mut s = seed | 1;
            LayeredGraph::from_fn(sizes, |_, _, _| {
                // xorshift: a reproducible mix of missing and weighted edges.
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                if s % 5 == 0 { None } else { Some((s % 1000) as f64 / 10.0) }
            })
        })
    }

    proptest! {
        #[test]
        fn dp_and_dijkstra_agree_with_brute_force(g in arb_graph()) {
            match brute_force(&g) {
                None => {
                    prop_assert!(g.shortest_path().is_err());
                    prop_assert!(g.dijkstra().is_err());
                }
                Some((best, paths)) => {
                    let dp = g.shortest_path().unwrap();
                    let dj = g.dijkstra().unwrap();
                    prop_assert!((dp.cost - best).abs() < 1e-9);
                    prop_assert!((dj.cost - best).abs() < 1e-9);
                    prop_assert!((g.path_cost(&dp.nodes) - dp.cost).abs() < 1e-9);
                    prop_assert!((g.path_cost(&dj.nodes) - dj.cost).abs() < 1e-9);
                    let k = g.k_best_by_edge_blocking(5).unwrap();
                    prop_assert_eq!(&k[0].nodes, &dp.nodes);
                    for w in k.windows(2) {
                        prop_assert!(w[0].cost <= w[1].cost);
                    }
                    for p in &k {
                        prop_assert!(paths.contains(&p.nodes));
                    }
                }
            }
        }

        /// From each start node (and one past the last): the same result as the DP on a
        /// copy whose other first-layer edges are cut, as it used to be computed.
        #[test]
        fn shortest_path_from_is_the_dp_with_the_other_starts_cut(g in arb_graph()) {
            for start in 0..=g.layer_sizes[0] {
                let mut cut = g.clone();
                let next = g.layer_sizes[1];
                for a in (0..g.layer_sizes[0]).filter(|&a| a != start) {
                    cut.layer_costs_mut(0)[a * next..(a + 1) * next].fill(f64::INFINITY);
                }
                let want = cut.shortest_path().and_then(|p| {
                    if p.nodes[0] == start { Ok(p) } else { Err(Disconnected { layer: 1 }) }
                });
                prop_assert_eq!(g.shortest_path_from(start), want);
            }
        }
    }

    #[test]
    fn disconnection_names_the_first_unreachable_layer() {
        let g = LayeredGraph::from_fn(vec![2, 2, 2, 2], |j, _, _| if j == 1 { None } else { Some(1.0) });
        assert_eq!(g.shortest_path(), Err(Disconnected { layer: 2 }));
        assert_eq!(g.dijkstra(), Err(Disconnected { layer: 2 }));
    }

    #[test]
    fn second_best_differs_by_a_blocked_edge() {
        // Two parallel lanes; lane 0 is cheaper by 1.
        let g = LayeredGraph::from_fn(vec![2, 2, 2], |_, a, b| {
            (a == b).then_some(if a == 0 { 1.0 } else { 1.5 })
        });
        let k = g.k_best_by_edge_blocking(3).unwrap();
        assert_eq!(k.len(), 2);
        assert_eq!(k[0].nodes, vec![0, 0, 0]);
        assert_eq!(k[1].nodes, vec![1, 1, 1]);
        assert!((k[1].cost - 3.0).abs() < 1e-12);
    }
}
