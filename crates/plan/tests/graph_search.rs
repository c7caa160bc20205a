//! Graph search: Floyd–Warshall agrees with Dijkstra from every source.

use ferrobot_core::Graph;
use ferrobot_plan::graph::{bidirectional_dijkstra, dijkstra, dijkstra_all_pairs, floyd_warshall};
use proptest::prelude::*;

fn graph_strategy() -> impl Strategy<Value = Graph> {
    (1usize..12).prop_flat_map(|n| {
        proptest::collection::vec((0..n, 0..n, 0.0f64..10.0), 0..40)
            .prop_map(move |edges| Graph::from_edges(n, &edges).unwrap())
    })
}

proptest! {
    #[test]
    fn floyd_warshall_equals_dijkstra_per_source(graph in graph_strategy()) {
        let all = floyd_warshall(&graph);
        let trees = dijkstra_all_pairs(&graph);
        for (u, tree) in trees.iter().enumerate() {
            for v in 0..graph.node_count() {
                let fw = all.distance(u, v);
                let dj = tree.distance[v];
                prop_assert!(fw == dj || (fw - dj).abs() < 1e-9, "{u}->{v}: {fw} vs {dj}");
                // Both reconstructions are real paths of that length.
                for path in [all.path(u, v), tree.path_to(v)].into_iter().flatten() {
                    prop_assert_eq!(path[0], u);
                    prop_assert_eq!(*path.last().unwrap(), v);
                    let mut length = 0.0;
                    for w in path.windows(2) {
                        let best = graph.neighbors(w[0]).iter().filter(|e| e.0 == w[1]).map(|e| e.1).fold(f64::INFINITY, f64::min);
                        prop_assert!(best.is_finite(), "missing edge {}->{}", w[0], w[1]);
                        length += best;
                    }
                    prop_assert!((length - fw).abs() < 1e-9);
                }
                prop_assert_eq!(all.path(u, v).is_some(), fw.is_finite());
                let meet = bidirectional_dijkstra(&graph, u, v).unwrap();
                prop_assert_eq!(meet.is_some(), fw.is_finite());
                if let Some(found) = meet {
                    prop_assert!((found.distance - fw).abs() < 1e-9, "bidirectional {u}->{v}: {} vs {fw}", found.distance);
                    prop_assert_eq!(found.path[0], u);
                    prop_assert_eq!(*found.path.last().unwrap(), v);
                    let mut length = 0.0;
                    for w in found.path.windows(2) {
                        let best = graph.neighbors(w[0]).iter().filter(|e| e.0 == w[1]).map(|e| e.1).fold(f64::INFINITY, f64::min);
                        length += best;
                    }
                    prop_assert!((length - fw).abs() < 1e-9, "bidirectional path {:?} costs {length}", found.path);
                }
            }
        }
    }
}

#[test]
fn pick_and_sort_style_graph_reconstructs_paths() {
    let csv = "from,to,cost\nA,B,2,both\nB,C,2,both\nA,D,5,both\nD,C,1,both\n";
    let g = Graph::parse_csv(csv, "roads.csv".as_ref()).unwrap();
    let all = floyd_warshall(&g);
    let (a, c) = (g.node("A").unwrap(), g.node("C").unwrap());
    assert_eq!(all.distance(a, c), 4.0);
    let names: Vec<&str> = all.path(a, c).unwrap().iter().map(|&i| g.name(i)).collect();
    assert_eq!(names, ["A", "B", "C"]);
    assert!(dijkstra(&g, 99).is_err());
}
