"""The README's promises and the documentation's references: exactly two Quickstart commands,
the test command the one CI runs; every relative link of the README and docs/ names a file that
exists; every "docs/model.md N" / "docs/references.md N.M" citation in the code, the configs
and the tests names a section that exists."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
#: files whose comments still cite the specification documents outside the repository
#: (MODEL.md / REFERENCES.md); they are rewritten to docs/model.md and docs/references.md with
#: the same section numbers when those files are next changed
PENDING_CITATIONS: tuple[str, ...] = ()


def _quickstart() -> list[str]:
    section = README.split("## Quickstart", 1)[1].split("\n## ", 1)[0]
    return [ln.strip() for ln in section.splitlines() if ln.startswith("    ") and ln.strip()]


def test_quickstart_is_two_commands_and_ci_runs_the_test_command_verbatim():
    main, tests = _quickstart()
    assert main.startswith("python3 -m venv .venv && .venv/bin/pip install -e ")
    assert main.endswith("crash-env simulate configs/paper.yaml --out results/paper")
    assert tests.endswith(".venv/bin/python -m pytest -q -n 2")
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert tests in [ln.strip() for ln in ci]


def test_every_relative_link_of_the_docs_exists():
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    missing = []
    for page in pages:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text(encoding="utf-8")):
            if "://" not in target and not (page.parent / target).exists():
                missing.append(f"{page.relative_to(ROOT)} -> {target}")
    assert missing == []


def _sections(page: str) -> set[str]:
    text = (ROOT / "docs" / page).read_text(encoding="utf-8")
    return set(re.findall(r"^#{2,3} (\d+(?:\.\d+)?)[. ]", text, flags=re.M))


CITATION = re.compile(r"docs/(model|references)\.md(?: sections?)? (\d+(?:\.\d+)?)(?:-(\d+(?:\.\d+)?))?")


def _sources():
    for folder in ("src", "tests", "configs", "agents", "benchmarks", "tools"):
        for path in sorted((ROOT / folder).rglob("*")):
            if path.suffix in (".py", ".yaml") and "__pycache__" not in path.parts:
                yield path


def test_every_citation_of_the_model_docs_names_a_section():
    sections = {"model": _sections("model.md"), "references": _sections("references.md")}
    bad, seen = [], 0
    for path in _sources():
        for m in CITATION.finditer(path.read_text(encoding="utf-8")):
            seen += 1
            for number in filter(None, m.group(2, 3)):
                if number not in sections[m.group(1)]:
                    bad.append(f"{path.relative_to(ROOT)}: {m.group(0)}")
    assert bad == [] and seen > 40


def test_no_citation_of_documents_outside_the_repository():
    stale = []
    for path in _sources():
        rel = path.relative_to(ROOT).as_posix()
        if rel.startswith(PENDING_CITATIONS) or rel == "tests/test_docs.py":
            continue
        if re.search(r"(?<![\w/])(MODEL\.md|REFERENCES(\.md)?\b)", path.read_text(encoding="utf-8")):
            stale.append(rel)
    assert stale == []
