"""README.md and docs/ stand alone: every relative link resolves to a file (and heading) in the repository."""
from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FENCE = re.compile(r"^(```|~~~).*?^\1", re.MULTILINE | re.DOTALL)
CODE_SPAN = re.compile(r"`[^`\n]*`")
INLINE_LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
REFERENCE_DEFINITION = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s|$)", re.MULTILINE)
HEADING = re.compile(r"^#{1,6}\s+(.+?)\s*#*\s*$", re.MULTILINE)
SCHEME = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")


def _documents() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _prose(text: str) -> str:
    """The text outside code blocks and code spans (links there are examples, not links)."""
    return CODE_SPAN.sub("", FENCE.sub("", text))


def _anchors(path: Path) -> set[str]:
    """GitHub's heading anchors: lower case, punctuation dropped, spaces to '-', repeats numbered."""
    seen: dict[str, int] = {}
    anchors = set()
    for heading in HEADING.findall(FENCE.sub("", path.read_text(encoding="utf-8"))):
        text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading).replace("`", "")
        slug = re.sub(r"[^\w\- ]", "", text.lower()).replace(" ", "-")
        count = seen.get(slug, 0)
        seen[slug] = count + 1
        anchors.add(slug if count == 0 else f"{slug}-{count}")
    return anchors


def _problems(document: Path) -> list[str]:
    prose = _prose(document.read_text(encoding="utf-8"))
    targets = INLINE_LINK.findall(prose) + REFERENCE_DEFINITION.findall(prose)
    name = document.relative_to(ROOT)
    problems = []
    for target in targets:
        if SCHEME.match(target):
            continue  # a web address
        path_part, _, anchor = target.partition("#")
        resolved = (document.parent / path_part).resolve() if path_part else document
        if not resolved.is_relative_to(ROOT):
            problems.append(f"{name}: link '{target}' points outside the repository")
        elif not resolved.exists():
            problems.append(f"{name}: link '{target}': no such file {resolved.relative_to(ROOT)}")
        elif anchor and resolved.suffix == ".md" and anchor not in _anchors(resolved):
            problems.append(f"{name}: link '{target}': {resolved.relative_to(ROOT)} has no heading '#{anchor}'")
    return problems


def test_every_relative_link_in_readme_and_docs_resolves_inside_the_repository() -> None:
    problems = [problem for document in _documents() for problem in _problems(document)]
    assert not problems, "\n".join(problems)


def test_the_readme_says_how_to_set_up_and_every_make_target_it_names_exists():
    """Regression (issue 13): the README never mentioned `make venv`."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    makefile = (ROOT / "Makefile").read_text(encoding="utf-8")
    targets = set(re.findall(r"^([a-z][a-z-]*):", makefile, re.MULTILINE))
    named = set(re.findall(r"`make ([a-z][a-z-]*)", readme))
    assert "venv" in named
    assert named <= targets, f"README names make targets the Makefile lacks: {sorted(named - targets)}"
