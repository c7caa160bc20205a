"""py_trees baseline for `ferrobot bt bench`: ns per node tick on the same two trees.

deep: 200 nested Sequences (memory=False) with one Success leaf at the bottom (201 nodes).
wide: one Sequence (memory=False) over 1,000 Success leaves (1,001 nodes).
Prints one JSON object. Usage: python3 py_trees_baseline.py [--seconds 0.3]
"""

import argparse
import json
import time

import py_trees


def deep_tree(depth):
    node = py_trees.behaviours.Success(name="leaf")
    for i in range(depth):
        node = py_trees.composites.Sequence(name=f"s{i}", memory=False, children=[node])
    return node, depth + 1


def wide_tree(width):
    children = [py_trees.behaviours.Success(name=f"l{i}") for i in range(width)]
    return py_trees.composites.Sequence(name="root", memory=False, children=children), width + 1


def measure(root, nodes, seconds):
    root.tick_once()
    assert root.status == py_trees.common.Status.SUCCESS
    iterations = 0
    start = time.perf_counter()
    while True:
        for _ in range(10):
            root.tick_once()
        iterations += 10
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            break
    assert root.status == py_trees.common.Status.SUCCESS
    return elapsed * 1e9 / (iterations * nodes)


def version():
    try:
        from importlib.metadata import version as package_version

        return package_version("py_trees")
    except Exception:  # noqa: BLE001 - the figure matters more than the label
        return "unknown"


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=0.3)
    args = parser.parse_args()
    deep, deep_nodes = deep_tree(200)
    wide, wide_nodes = wide_tree(1000)
    print(json.dumps({
        "py_trees_version": version(),
        "deep_ns_per_node_tick": measure(deep, deep_nodes, args.seconds),
        "wide_ns_per_node_tick": measure(wide, wide_nodes, args.seconds),
    }))


if __name__ == "__main__":
    main()
