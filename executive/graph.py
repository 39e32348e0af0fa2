"""`rosco graph FILE -o OUT`: a behavior as a picture (SVG, PNG, by Graphviz's dot) or as Mermaid text.

A picture is read top to bottom in execution order: the start state first, the success path
straight down. Each nested machine is a labelled box holding its own states and its own outcome
nodes, from which the arrows go on to what the parent does with that outcome. Failures are dashed
so that the success path stands out; an arrow's label is left off where the node it ends at
already says it ("aborted" into the aborted outcome). The active node is highlighted
(`--active PATH`, or `--follow` to redraw as a run goes on).
"""
from __future__ import annotations

import argparse
import html
import re
from dataclasses import dataclass, field
from pathlib import Path

import graphviz

from executive.behavior import Behavior, Machine, State, load_behavior
from rosco.errors import UserError

FORMATS = ("svg", "png", "mmd")
FAILURES = frozenset({"aborted", "preempted"})
FONT = "Helvetica,Arial,sans-serif"
ACTIVE_FILL, ACTIVE_PEN, ACTIVE_BOX_FILL = "#ffd54f", "#e65100", "#fff8e1"
DETAIL_COLOR = "#616161"
FAILURE_COLOR = "#c62828"
RAIL_FROM = 3   # arrows into one outcome node from this many states or more join a rail
OUTCOME_FILL = {"succeeded": "#c8e6c9", "aborted": "#ffcdd2", "preempted": "#ffe0b2"}

StateKey = tuple[str, str]          # ("state", path)
OutcomeKey = tuple[str, str, str]   # ("outcome", path of its machine, outcome)
Key = StateKey | OutcomeKey


@dataclass
class Box:
    """One machine: the behavior itself (path "") or a nested one (the path of the state holding it)."""

    path: str
    name: str
    kind: str                                            # what the state holding it is, e.g. "state_machine: x.yaml"
    members: list[tuple[str, State] | Box] = field(default_factory=list)  # execution order
    outcomes: list[str] = field(default_factory=list)    # those drawn: reached by a transition
    start: str = ""                                      # path of the state entered first (innermost)


@dataclass
class Edge:
    tail: Key
    head: Key
    outcomes: list[str]
    leaves: str = ""   # a container's own outcome: the path of the box the arrow leaves as a whole

    @property
    def failure(self) -> bool:
        """Drawn dashed: it ends the machine in a failure, or only failures take it."""
        into_failure = self.head[0] == "outcome" and self.head[2] in FAILURES
        return into_failure or set(self.outcomes) <= FAILURES

    @property
    def label(self) -> list[str]:
        """The outcomes neither end of the arrow names already."""
        said = {key[2] for key in (self.tail, self.head) if key[0] == "outcome"}
        return [o for o in self.outcomes if o not in said]


def _join(prefix: str, name: str) -> str:
    return f"{prefix}/{name}" if prefix else name


def _in_order(transitions: dict[str, str]) -> list[tuple[str, str]]:
    """The file's order with failures last, so the success path is laid out first."""
    return sorted(transitions.items(), key=lambda item: item[0] in FAILURES)


def _execution_order(machine: Machine) -> list[str]:
    """The states breadth first from the start (successes first), then any the walk missed."""
    order: list[str] = []
    todo = [machine.start]
    while todo:
        name = todo.pop(0)
        if name in machine.states and name not in order:
            order.append(name)
            todo.extend(target for _, target in _in_order(machine.states[name].transitions))
    return order + [name for name in machine.states if name not in order]


def _kind(state: State) -> str:
    file = state.params.get("file") if state.block.name == "state_machine" else None
    return f"{state.block.name}: {file}" if file else state.block.name


def layout(behavior: Behavior) -> tuple[Box, list[Edge]]:
    """The behavior as nested boxes of states and outcome nodes, and the arrows between them."""
    edges: dict[tuple[Key, Key, str], Edge] = {}

    def connect(tail: Key, head: Key, outcome: str, leaves: str = "") -> None:
        edges.setdefault((tail, head, leaves), Edge(tail, head, [], leaves)).outcomes.append(outcome)

    def build(machine: Machine, box: Box) -> Box:
        inner: dict[str, Box] = {}
        order = _execution_order(machine)
        for name in order:
            state, path = machine.states[name], _join(box.path, name)
            if state.child is not None:
                inner[name] = build(state.child, Box(path, name, _kind(state)))
            box.members.append(inner.get(name) or (path, state))
        box.start = inner[machine.start].start if machine.start in inner else _join(box.path, machine.start)
        reached = set()
        for name in order:
            path, child = _join(box.path, name), inner.get(name)
            for outcome, target in _in_order(machine.states[name].transitions):
                if target in machine.states:
                    head: Key = ("state", inner[target].start if target in inner else _join(box.path, target))
                else:
                    head = ("outcome", box.path, target)
                    reached.add(target)
                if child is None:
                    connect(("state", path), head, outcome)
                elif outcome in child.outcomes:
                    connect(("outcome", path, outcome), head, outcome)
                else:
                    last = child.members[-1]
                    connect(("state", last.start if isinstance(last, Box) else last[0]), head, outcome, path)
        declared = [o for o in machine.outcomes if o != "preempted"] if not box.path else []
        box.outcomes = [o for o in machine.outcomes if o in reached or o in declared]
        return box

    top = build(behavior.machine, Box("", behavior.name, ""))
    return top, list(edges.values())


# -- Graphviz -----------------------------------------------------------------------------------
def _html(text: str) -> str:
    return html.escape(text).replace("\n", "<BR/>")


def _two_lines(name: str, detail: str, size: int, align: str = "CENTER") -> str:
    """A name over a smaller grey detail (a state's block, a machine's file), as a dot HTML label."""
    brk = f'<BR ALIGN="{align}"/>'
    return f'<{_html(name)}{brk}<FONT POINT-SIZE="{size}" COLOR="{DETAIL_COLOR}">{_html(detail)}</FONT>{brk}>'


def _edge_style(edge: Edge) -> dict[str, str]:
    words = "\n".join(edge.label)
    label = {"label": f"<{_html(words)}>"} if words else {}
    if edge.failure:
        return {"style": "dashed", "color": FAILURE_COLOR, "fontcolor": FAILURE_COLOR, "weight": "0", **label}
    return {"weight": "40" if "succeeded" in edge.outcomes else "2", **label}


def dot(behavior: Behavior, active: str = "") -> graphviz.Digraph:
    """The behavior for Graphviz's dot: nested machines as clusters, ranks in execution order.

    An outcome node that many states lead to (every state's `aborted`) is reached by a rail: each
    state's short stub joins one line beside the states, which ends in a single arrow, instead of
    a fan of long arrows crossing the picture."""
    top, edges = layout(behavior)
    ids: dict[Key | str, str] = {}

    def ident(key: Key | str) -> str:
        return ids.setdefault(key, f"n{len(ids)}")

    into: dict[Key, list[Edge]] = {}
    for edge in edges:
        into.setdefault(edge.head, []).append(edge)
    rails = {head: group for head, group in into.items() if head[0] == "outcome" and len(group) >= RAIL_FROM}
    title = _two_lines(behavior.name, behavior.description, 10) if behavior.description \
        else f"<{_html(behavior.name)}>"
    graph = graphviz.Digraph(behavior.name, graph_attr={
        "rankdir": "TB", "compound": "true", "newrank": "true", "fontname": FONT, "fontsize": "14",
        "label": title, "labelloc": "t", "nodesep": "0.3", "ranksep": "0.3", "pad": "0.2"},
        node_attr={"fontname": FONT, "fontsize": "11", "shape": "box", "style": "rounded,filled",
                   "fillcolor": "#e3f2fd", "color": "#1565c0", "margin": "0.12,0.04", "height": "0.4"},
        edge_attr={"fontname": FONT, "fontsize": "9", "color": "#212121", "arrowsize": "0.7"})
    graph.node("start", "", shape="point", style="filled", fillcolor="#212121", width="0.16", id="start")
    graph.edge("start", ident(("state", top.start)), weight="40")

    def rail(sub: graphviz.Digraph, head: Key, group: list[Edge]) -> None:
        joints = [f"{ident(head)}_{n}" for n in range(len(group))]
        for joint, edge in zip(joints, group):
            with sub.subgraph() as level:
                level.attr(rank="same")
                level.node(joint, "", shape="point", width="0.05", color=FAILURE_COLOR, fillcolor=FAILURE_COLOR)
                level.node(ident(edge.tail))
            ltail = {"ltail": f"cluster_{ident(edge.leaves)}"} if edge.leaves else {}
            sub.edge(ident(edge.tail), joint, dir="none", **{**_edge_style(edge), "weight": "1"}, **ltail)
        for upper, lower in zip(joints, joints[1:]):
            sub.edge(upper, lower, dir="none", style="dashed", color=FAILURE_COLOR, weight="20")
        sub.edge(joints[-1], ident(head), style="dashed", color=FAILURE_COLOR, weight="20")

    def add(sub: graphviz.Digraph, box: Box) -> None:
        for member in box.members:
            if isinstance(member, Box):
                with sub.subgraph(name=f"cluster_{ident(member.path)}") as cluster:
                    lit = member.path == active
                    cluster.attr(label=_two_lines(member.name, member.kind, 9, "LEFT"), id=f"machine:{member.path}",
                                 style="rounded,filled", color=ACTIVE_PEN if lit else "#78909c",
                                 fillcolor=ACTIVE_BOX_FILL if lit else "#f5f7f8", penwidth="2.5" if lit else "1",
                                 fontsize="11", labeljust="l")
                    add(cluster, member)
                continue
            path, state = member
            lit = {"fillcolor": ACTIVE_FILL, "color": ACTIVE_PEN, "penwidth": "3"} if path == active else {}
            sub.node(ident(("state", path)), _two_lines(state.name, state.block.name, 8), id=f"state:{path}",
                     tooltip=graphviz.escape(f"{path} ({state.block.name})"), **lit)
        if box.path:
            for outcome in box.outcomes:
                sub.node(ident(("outcome", box.path, outcome)), f"<{_html(outcome)}>",
                         id=f"outcome:{box.path}/{outcome}", shape="box", style="rounded,dashed,filled",
                         fillcolor=OUTCOME_FILL.get(outcome, "#eeeeee"), color=DETAIL_COLOR, fontsize="9",
                         height="0.25", margin="0.08,0.02")
        else:
            with sub.subgraph(name="outcomes") as bottom:
                bottom.attr(rank="sink")
                for outcome in box.outcomes:
                    bottom.node(ident(("outcome", "", outcome)), f"<{_html(outcome)}>", id=f"outcome:{outcome}",
                                shape="doublecircle", fillcolor=OUTCOME_FILL.get(outcome, "#eeeeee"),
                                color="#424242", style="filled", fontsize="10", width="0.6", margin="0.02")
        for head, group in rails.items():
            if head[1] == box.path:
                rail(sub, head, group)

    add(graph, top)
    for edge in edges:
        if edge.head not in rails:
            ltail = {"ltail": f"cluster_{ident(edge.leaves)}"} if edge.leaves else {}
            graph.edge(ident(edge.tail), ident(edge.head), **_edge_style(edge), **ltail)
    return graph


# -- Mermaid ------------------------------------------------------------------------------------
def _mermaid_text(text: str) -> str:
    """Text for inside Mermaid's quotes: the quote, '#' and HTML's brackets as Mermaid's entity codes."""
    for char, code in (("#", "#35;"), ('"', "#quot;"), ("<", "#lt;"), (">", "#gt;"), ("\n", " ")):
        text = text.replace(char, code)
    return text


def _quoted(text: str) -> str:
    return f'"{_mermaid_text(text)}"'


def _two_lines_quoted(name: str, detail: str) -> str:
    return f'"{_mermaid_text(name)}<br/><i>{_mermaid_text(detail)}</i>"'


def mermaid(behavior: Behavior, active: str = "") -> str:
    """A Mermaid flowchart: every label quoted, nested machines as subgraphs, ids made safe."""
    top, edges = layout(behavior)
    ids: dict[Key | str, str] = {}
    used: set[str] = set()

    def ident(key: Key | str, kind: str, path: str) -> str:
        if key not in ids:
            base = f"{kind}_" + re.sub(r"\W", "_", path.replace("/", "__"), flags=re.ASCII)
            name, count = base, 1
            while name in used:
                count += 1
                name = f"{base}_{count}"
            used.add(name)
            ids[key] = name
        return ids[key]

    def node(key: Key) -> str:
        return ident(key, "s", key[1]) if key[0] == "state" else ident(key, "t", _join(key[1], key[2]))

    lines = ["flowchart TD", f"    start([{_quoted(behavior.name)}]):::start --> {node(('state', top.start))}"]

    def add(box: Box, indent: str) -> None:
        for member in box.members:
            if isinstance(member, Box):
                box_id = ident(member.path, "m", member.path)
                lines.append(f"{indent}subgraph {box_id} [{_two_lines_quoted(member.name, member.kind)}]")
                add(member, indent + "    ")
                lines.append(f"{indent}end")
                if member.path == active:
                    lines.append(f"{indent}style {box_id} fill:{ACTIVE_BOX_FILL},stroke:{ACTIVE_PEN},stroke-width:3px")
                continue
            path, state = member
            lines.append(f"{indent}{node(('state', path))}[{_two_lines_quoted(state.name, state.block.name)}]"
                         + (":::active" if path == active else ""))
        for outcome in box.outcomes:
            kind = "inner" if box.path else "outcome"
            lines.append(f"{indent}{node(('outcome', box.path, outcome))}([{_quoted(outcome)}]):::{kind}")

    add(top, "    ")
    for edge in edges:
        arrow = "-.->" if edge.failure else "-->"
        label = f"|{_quoted(', '.join(edge.label))}|" if edge.label else ""
        tail = ident(edge.leaves, "m", edge.leaves) if edge.leaves else node(edge.tail)
        lines.append(f"    {tail} {arrow}{label} {node(edge.head)}")
    lines += ["    classDef start fill:#212121,color:#ffffff,stroke:#212121",
              "    classDef outcome fill:#eeeeee,stroke:#424242,stroke-width:2px",
              "    classDef inner fill:#ffffff,stroke:#616161,stroke-dasharray:3 3",
              f"    classDef active fill:{ACTIVE_FILL},stroke:{ACTIVE_PEN},stroke-width:3px"]
    return "\n".join(lines) + "\n"


# -- the command --------------------------------------------------------------------------------
def render(behavior: Behavior, out: Path, active: str = "") -> None:
    """Writes the picture or the Mermaid text whole (a viewer following the file never sees half)."""
    kind = out.suffix.lstrip(".").lower()
    if kind not in FORMATS:
        raise UserError(f"{out}: write .svg, .png or .mmd (Mermaid), not '.{kind}'")
    if kind == "mmd":
        data = mermaid(behavior, active).encode()
    else:
        try:
            data = dot(behavior, active).pipe(format=kind)
        except graphviz.ExecutableNotFound:
            raise UserError(f"{out}: drawing .{kind} needs Graphviz's `dot`: `apt-get install graphviz` "
                            "(`make venv` does), or write .mmd") from None
    tmp = out.with_name(f".{out.name}.tmp")
    try:
        tmp.write_bytes(data)
    except OSError as err:
        raise UserError(f"{out}: cannot write it: {err.strerror}") from None
    tmp.replace(out)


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
