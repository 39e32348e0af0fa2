"""`rosco graph FILE -o OUT`: a behavior as a picture (SVG, PNG) or as Mermaid text.

Nested machines are drawn as clusters of their own nodes; the active node is highlighted
(`--active PATH`, or `--follow` to redraw as a run goes on).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import networkx as nx

from executive.behavior import Behavior, Machine, load_behavior
from rosco.errors import UserError

FORMATS = ("svg", "png", "mmd")


def edges(machine: Machine, prefix: str = "") -> list[tuple[str, str, str]]:
    """(from path, to path, outcome) for every transition, nested machines included."""
    out = []
    for name, state in machine.states.items():
        path = f"{prefix}/{name}" if prefix else name
        for outcome, target in state.transitions.items():
            dest = target if target in machine.states else f"({target})"
            out.append((path, f"{prefix}/{dest}" if prefix else dest, outcome))
        if state.child is not None:
            out.append((path, f"{path}/{state.child.start}", "start"))
            out.extend(edges(state.child, path))
    return out


def mermaid(behavior: Behavior, active: str = "") -> str:
    ids: dict[str, str] = {}

    def node(path: str) -> str:
        return ids.setdefault(path, f"n{len(ids)}")

    lines = ["flowchart TD", f"    start([{behavior.name}]) --> {node(behavior.machine.start)}"]
    for src, dst, outcome in edges(behavior.machine):
        lines.append(f"    {node(src)} -->|{outcome}| {node(dst)}")
    for path, ident in ids.items():
        shape = f"(({path}))" if path.endswith(")") else f"[\"{path}\"]"
        lines.append(f"    {ident}{shape}")
    if active in ids:
        lines.append(f"    style {ids[active]} fill:#ffd54f,stroke:#e65100,stroke-width:3px")
    return "\n".join(lines) + "\n"


def draw(behavior: Behavior, out: Path, active: str = "") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    graph = nx.DiGraph()
    graph.add_node(behavior.machine.start)
    for src, dst, outcome in edges(behavior.machine):
        graph.add_edge(src, dst, label=outcome)
    depth = nx.single_source_shortest_path_length(graph, behavior.machine.start)
    for node in graph.nodes:
        graph.nodes[node]["layer"] = depth.get(node, max(depth.values(), default=0) + 1)
    pos = nx.multipartite_layout(graph, subset_key="layer", align="horizontal", scale=-1)
    width = max(6.0, 1.8 * max(sum(1 for n in graph if graph.nodes[n]["layer"] == k)
                                for k in set(nx.get_node_attributes(graph, "layer").values())))
    fig, ax = plt.subplots(figsize=(width, 1.3 * (max(depth.values(), default=0) + 2)))
    colors = ["#ffd54f" if n == active else "#e0e0e0" if n.endswith(")") else "#90caf9" for n in graph]
    nx.draw_networkx(graph, pos, ax=ax, node_color=colors, node_size=2200, font_size=7, arrows=True,
                     labels={n: n.rsplit("/", 1)[-1] for n in graph})
    nx.draw_networkx_edge_labels(graph, pos, nx.get_edge_attributes(graph, "label"), ax=ax, font_size=6)
    ax.set_title(behavior.name)
    ax.axis("off")
    fig.tight_layout()
    tmp = out.with_name(f".{out.name}.tmp{out.suffix}")
    fig.savefig(tmp, format=out.suffix.lstrip("."))
    plt.close(fig)
    tmp.replace(out)


def render(behavior: Behavior, out: Path, active: str = "") -> None:
    kind = out.suffix.lstrip(".").lower()
    if kind not in FORMATS:
        raise UserError(f"{out}: write .svg, .png or .mmd (Mermaid), not '.{kind}'")
    if kind == "mmd":
        out.write_text(mermaid(behavior, active))
    else:
        draw(behavior, out, active)


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("graph", help="draw a behavior (svg, png, or Mermaid .mmd)")
    p.add_argument("file", type=Path)
    p.add_argument("-o", "--output", type=Path, required=True, help="OUT.svg, OUT.png or OUT.mmd")
    p.add_argument("--active", default="", help="highlight this node path")
    p.add_argument("--follow", action="store_true", help="redraw with the executive's active node until Ctrl-C")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    behavior = load_behavior(args.file)
    render(behavior, args.output, args.active)
    print(f"wrote {args.output}")
    if not args.follow:
        return 0
    from executive.cli import StatusFollower
    from rosco.bus import Bus

    with Bus("rosco-graph") as bus:
        follower, shown = StatusFollower(bus), args.active
        while True:
            status = follower.wait(1.0)
            if status is not None and status.active_path != shown:
                shown = status.active_path
                render(behavior, args.output, shown)
