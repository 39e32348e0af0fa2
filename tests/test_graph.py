"""`rosco graph`: pictures drawn by the real `dot` and read back from their SVG, and Mermaid text
held to the grammar (a small checker here; Mermaid's own parser when one is installed)."""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from executive.behavior import load_behavior
from executive.graph import ACTIVE_BOX_FILL, ACTIVE_FILL, mermaid, render
from rosco.errors import UserError

REPO = Path(__file__).resolve().parents[1]
SHIPPED = sorted((REPO / "behaviors").glob("*.yaml"))
SVG = "{http://www.w3.org/2000/svg}"
NUMBER = re.compile(r"-?\d+(?:\.\d+)?")
OPEN_DRAWER_SUCCESS = ["situate/tuck_arms", "situate/drive_there", "situate/refine", "situate/untuck_right",
                       "situate/look", "stand_back", "open_gripper", "pregrasp", "approach", "reach", "grasp",
                       "hold_here", "pull", "let_go", "back_off", "tuck_arms"]
ODD_NAMES = """\
format: 1
name: 'odd (names) "here"'
outcomes: [succeeded, aborted]
start: wait (1)
states:
  wait (1):
    block: sleep
    params: {seconds: 1}
    transitions: {succeeded: 'say "hi" #2 <b>', aborted: aborted}
  'say "hi" #2 <b>':
    block: sleep
    params: {seconds: 1}
    transitions: {succeeded: end, aborted: aborted}
  end:
    block: sleep
    params: {seconds: 1}
    transitions: {succeeded: succeeded, aborted: wait (1)}
"""


# -- reading an SVG back ------------------------------------------------------------------------
class Picture:
    """What `dot` drew: nodes and clusters by their id, with their box and texts; edges by title."""

    def __init__(self, path: Path) -> None:
        root = ET.parse(path).getroot()
        self.groups = {g.get("id"): g for g in root.iter(f"{SVG}g") if g.get("class") in ("node", "cluster")}
        self.edges = [g for g in root.iter(f"{SVG}g") if g.get("class") == "edge"]

    def of_class(self, kind: str) -> dict[str, ET.Element]:
        return {ident: g for ident, g in self.groups.items() if g.get("class") == kind}

    @staticmethod
    def texts(group: ET.Element) -> list[str]:
        return [t.text or "" for t in group.iter(f"{SVG}text")]

    def box(self, ident: str) -> tuple[float, float, float, float]:
        """x0, y0, x1, y1 of the shapes of a node or cluster (y grows downward)."""
        xs, ys = [], []
        for shape in self.groups[ident].iter():
            tag = shape.tag.removeprefix(SVG)
            if tag in ("path", "polygon"):
                values = [float(v) for v in NUMBER.findall(shape.get("d") or shape.get("points") or "")]
                xs += values[0::2]
                ys += values[1::2]
            elif tag == "ellipse":
                cx, cy, rx, ry = (float(shape.get(k)) for k in ("cx", "cy", "rx", "ry"))
                xs += [cx - rx, cx + rx]
                ys += [cy - ry, cy + ry]
        return min(xs), min(ys), max(xs), max(ys)

    def centre(self, ident: str) -> tuple[float, float]:
        x0, y0, x1, y1 = self.box(ident)
        return (x0 + x1) / 2, (y0 + y1) / 2

    def inside(self, ident: str, cluster: str) -> bool:
        x0, y0, x1, y1 = self.box(ident)
        c0, d0, c1, d1 = self.box(cluster)
        return c0 <= x0 and x1 <= c1 and d0 <= y0 and y1 <= d1

    def title(self, ident: str) -> str:
        return self.groups[ident].find(f"{SVG}title").text

    def arrows_into(self, ident: str) -> list[ET.Element]:
        return [e for e in self.edges if e.find(f"{SVG}title").text.endswith(f"->{self.title(ident)}")]

    def fill(self, ident: str) -> str:
        return next(s.get("fill") for s in self.groups[ident].iter() if s.get("fill") not in (None, "none")
                    and s.tag.removeprefix(SVG) in ("path", "polygon", "ellipse"))


def draw(behavior: Path, tmp_path: Path, active: str = "") -> Picture:
    out = tmp_path / f"{behavior.stem}.svg"
    render(load_behavior(behavior), out, active)
    return Picture(out)


@pytest.fixture
def open_drawer(tmp_path: Path) -> Picture:
    return draw(REPO / "behaviors" / "open_drawer.yaml", tmp_path)


@pytest.mark.parametrize("name, label", [("light_switch", "state_machine: stubs/situate.yaml"),
                                         ("open_drawer", "state_machine: stubs/situate.yaml"),
                                         ("handoff", "gripper_event")])
def test_each_nested_machine_is_a_box_labelled_with_its_state_and_what_it_runs(tmp_path, name, label):
    picture = draw(REPO / "behaviors" / f"{name}.yaml", tmp_path)
    clusters = picture.of_class("cluster")
    nested = "wait_for_take" if name == "handoff" else "situate"
    assert list(clusters) == [f"machine:{nested}"]
    assert picture.texts(clusters[f"machine:{nested}"]) == [nested, label]
    states = [i for i in picture.of_class("node") if i.startswith(f"state:{nested}/")]
    assert states and all(picture.inside(i, f"machine:{nested}") for i in states)


@pytest.mark.parametrize("name", ["light_switch", "open_drawer"])
def test_every_machine_has_its_own_outcome_nodes_inside_its_box(tmp_path, name):
    picture = draw(REPO / "behaviors" / f"{name}.yaml", tmp_path)
    nodes = picture.of_class("node")
    aborted = sorted(i for i, g in nodes.items() if picture.texts(g) == ["aborted"])
    assert aborted == ["outcome:aborted", "outcome:situate/aborted"]
    assert picture.inside("outcome:situate/aborted", "machine:situate")
    assert picture.inside("outcome:situate/succeeded", "machine:situate")
    assert not picture.inside("outcome:aborted", "machine:situate")
    lowest_state = max(picture.box(i)[3] for i in nodes if i.startswith("state:"))
    assert all(picture.box(f"outcome:{o}")[1] > lowest_state for o in ("succeeded", "aborted"))


def test_a_nested_outcome_goes_on_to_what_the_parent_does_with_it(open_drawer):
    into_stand_back = open_drawer.arrows_into("state:stand_back")
    assert [e.find(f"{SVG}title").text.split("->")[0] for e in into_stand_back] == \
        [open_drawer.title("outcome:situate/succeeded")]


def test_edge_labels_are_whole_outcome_names(open_drawer):
    labels = [t for edge in open_drawer.edges for t in Picture.texts(edge)]
    assert {"succeeded", "timed_out"} <= set(labels)
    assert set(labels) <= {"succeeded", "aborted", "timed_out"}


def test_the_success_path_runs_straight_down_in_execution_order(open_drawer):
    ys = [open_drawer.centre(f"state:{path}")[1] for path in OPEN_DRAWER_SUCCESS]
    ys.append(open_drawer.centre("outcome:succeeded")[1])
    assert ys == sorted(ys) and len(set(ys)) == len(ys)
    xs = [open_drawer.centre(f"state:{path}")[0] for path in OPEN_DRAWER_SUCCESS if "/" not in path]
    assert max(xs) - min(xs) < 2, "the top-level success path is one straight column"


def test_many_failures_reach_their_outcome_by_one_dashed_arrow(open_drawer):
    for outcome in ("outcome:aborted", "outcome:situate/aborted"):
        arrows = open_drawer.arrows_into(outcome)
        assert len(arrows) == 1, f"{outcome}: {len(arrows)} arrows instead of one rail"
        assert arrows[0].find(f"{SVG}path").get("stroke-dasharray")


def test_the_active_node_or_machine_is_highlighted(tmp_path):
    behavior = REPO / "behaviors" / "open_drawer.yaml"
    picture = draw(behavior, tmp_path, active="situate/refine")
    assert picture.fill("state:situate/refine") == ACTIVE_FILL
    assert picture.fill("state:situate/look") != ACTIVE_FILL
    assert picture.fill("machine:situate") != ACTIVE_BOX_FILL
    assert draw(behavior, tmp_path, active="situate").fill("machine:situate") == ACTIVE_BOX_FILL


def test_odd_state_names_are_drawn_as_written(tmp_path):
    odd = tmp_path / "odd.yaml"
    odd.write_text(ODD_NAMES)
    picture = draw(odd, tmp_path)
    texts = {t for g in picture.of_class("node").values() for t in Picture.texts(g)}
    assert {"wait (1)", 'say "hi" #2 <b>', "end"} <= texts


def test_a_picture_without_dot_is_a_one_line_error(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(UserError, match=r"needs Graphviz's `dot`: `apt-get install graphviz`"):
        render(load_behavior(REPO / "behaviors" / "light_switch.yaml"), tmp_path / "x.png")
    assert not list(tmp_path.glob("*.png"))


# -- Mermaid ------------------------------------------------------------------------------------
ID = r"[A-Za-z][A-Za-z0-9_]*"
QUOTED = r'"[^"\n]*"'
SHAPE = rf'(?:\[{QUOTED}\]|\(\[{QUOTED}\]\))'
NODE = rf"(?P<id>{ID})(?P<shape>{SHAPE})?(?::::{ID})?"
ARROW = rf"(?:-->|-\.->)(?:\|{QUOTED}\|)?"


def mermaid_problems(text: str) -> list[str]:
    """What breaks the grammar points these files rely on: a flowchart, every label quoted (so no
    bare parenthesis in one), every edge label quoted, subgraphs closed, every edge end declared."""
    lines = text.splitlines()
    problems = [] if lines[:1] == ["flowchart TD"] else ["line 1: not 'flowchart TD'"]
    declared: set[str] = set()
    ends: list[tuple[int, str]] = []
    depth = 0
    for number, raw in enumerate(lines[1:], start=2):
        line = raw.strip()
        if subgraph := re.fullmatch(rf"subgraph ({ID}) \[{QUOTED}\]", line):
            declared.add(subgraph[1])
            depth += 1
        elif line == "end":
            depth -= 1
            if depth < 0:
                problems.append(f"line {number}: 'end' closes no subgraph")
        elif re.fullmatch(rf"(?:classDef {ID}|style {ID}) [a-z-]+:[^,;]+(?:,[a-z-]+:[^,;]+)*", line):
            continue
        elif node := re.fullmatch(NODE, line):
            if not node["shape"]:
                problems.append(f"line {number}: a node without a quoted label: {line}")
            declared.add(node["id"])
        elif edge := re.fullmatch(rf"{NODE} {ARROW} (?P<head>{ID})", line):
            if edge["shape"]:
                declared.add(edge["id"])
            ends += [(number, edge["id"]), (number, edge["head"])]
        else:
            problems.append(f"line {number}: not in the grammar (an unquoted label?): {line}")
    if depth > 0:
        problems.append(f"{depth} subgraph(s) not closed by 'end'")
    problems += [f"line {n}: edge to undeclared '{end}'" for n, end in ends if end not in declared]
    return problems


def test_the_checker_rejects_what_mermaid_rejects():
    old = "flowchart TD\n    start([light_switch]) --> n0\n    n0 -->|succeeded| n1\n    n5((situate/(aborted)))\n"
    assert len(mermaid_problems(old)) == 3
    assert mermaid_problems('flowchart TD\n    subgraph m ["x"]\n    a["x"]\n') == ["1 subgraph(s) not closed by 'end'"]


@pytest.mark.parametrize("behavior", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_mermaid_of_every_shipped_behavior_keeps_to_the_grammar(behavior):
    text = mermaid(load_behavior(behavior))
    assert mermaid_problems(text) == []
    assert "((" not in text, "the old bug: an outcome drawn as ((name)), its parentheses unquoted"


def test_mermaid_nests_machines_with_one_set_of_outcomes_each():
    text = mermaid(load_behavior(REPO / "behaviors" / "open_drawer.yaml"), active="situate/refine")
    inside = text.split("    subgraph m_situate ")[1].split("\n    end\n")[0]
    outside = text.replace(inside, "")
    assert inside.startswith('["situate<br/><i>state_machine: stubs/situate.yaml</i>"]')
    assert 't_situate__aborted(["aborted"]):::inner' in inside and 't_aborted(' not in inside
    assert 't_aborted(["aborted"]):::outcome' in outside
    assert "t_situate__succeeded -->|" not in text and "t_situate__succeeded --> s_stand_back" in text
    assert 's_situate__refine -.->|"timed_out"| t_situate__aborted' in text
    assert 's_situate__refine["refine<br/><i>navigate_refined</i>"]:::active' in text


def test_odd_names_become_safe_ids_and_quoted_labels(tmp_path):
    odd = tmp_path / "odd.yaml"
    odd.write_text(ODD_NAMES)
    text = mermaid(load_behavior(odd))
    assert mermaid_problems(text) == []
    assert 's_say__hi___2__b_["say #quot;hi#quot; #35;2 #lt;b#gt;<br/><i>sleep</i>"]' in text
    assert 's_end["end<br/><i>sleep</i>"]' in text
