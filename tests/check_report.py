"""Check a Snakemake HTML report: every figure and table of the workflow is in it, captioned.

    python tests/check_report.py report.html [--figures figures] [--description]

Reads the results and categories that ``snakemake --report`` embeds in the HTML (the
``var results = {...}`` and ``var categories = {...}`` scripts) and checks that

- every figure or table in ``--figures`` (the workflow's build folder; a PDF and its PNG
  twin count as one figure; the folder's README is not a result) has an entry in the
  report, with its file embedded;
- every entry has a caption that says what it shows and how it was made (a "How it
  was made" paragraph) and sits in one of the experiment groups of :data:`GROUPS`;
- with ``--description``, the report opens with the workflow description
  (``report/workflow.rst``, the Snakefile's ``report:`` directive).

Exits 1 listing every problem, 0 when there is none (and prints what it found).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

# the report's categories, in order: the experiments of the paper, then the rest
GROUPS = (
    "1 Winds",
    "2 Experiment 1: wind compensation",
    "3 Experiment 2: sensitivity",
    "4 Experiment 3: ablation",
    "5 Beyond the paper",
)
RESULT_SUFFIXES = (".pdf", ".png", ".svg", ".md", ".csv", ".tex", ".html")


def embedded(html: str, name: str, script: str) -> object:
    """The JSON value of ``var <name> = ...;`` in the report's ``<script id=...>``."""
    match = re.search(rf'<script id="{script}">\s*var {name} = (.*?);\s*</script>', html, re.S)
    if match is None:
        raise ValueError(f"no 'var {name}' in the report: not a Snakemake HTML report?")
    return json.loads(match.group(1))


def expected_results(figures: Path) -> dict[str, list[str]]:
    """Figure or table stem -> its files in ``figures`` (PDF and PNG of one figure together)."""
    stems: dict[str, list[str]] = {}
    for path in sorted(figures.iterdir()):
        if path.is_file() and path.suffix in RESULT_SUFFIXES and path.stem != "README":
            stems.setdefault(path.stem, []).append(path.name)
    return stems


def check(report: Path, figures: Path, description: bool = False) -> list[str]:
    """Problems found in ``report`` against the files in ``figures`` (empty: none)."""
    html = report.read_text(encoding="utf-8")
    results = embedded(html, "results", "results")
    categories = embedded(html, "categories", "categories")
    problems = []
    by_name = {entry["name"]: (path, entry) for path, entry in results.items()}
    for stem, files in expected_results(figures).items():
        if not any(name in by_name for name in files):
            problems.append(f"{stem}: none of {files} is in the report")
    for name, (path, entry) in sorted(by_name.items()):
        caption = entry.get("caption") or ""
        if "How it was made" not in caption:
            problems.append(f"{name}: caption without a 'How it was made' paragraph")
        if not entry.get("data_uri", "").startswith("data:"):
            problems.append(f"{name}: file not embedded in the report")
        groups = [c for c, subs in categories.items() if any(path in v for v in subs.values())]
        if not groups or any(g not in GROUPS for g in groups):
            problems.append(f"{name}: in {groups or 'no category'}, not one of {list(GROUPS)}")
    if description:
        desc = embedded(html, "workflow_desc", "workflow-desc")
        if "windswarm" not in str(desc):
            problems.append("no workflow description (report/workflow.rst) at the top")
    print(f"{report}: {len(by_name)} entries in {len(categories)} categories")
    for group in GROUPS:
        names = sorted(results[p]["name"] for s in categories.get(group, {}).values() for p in s)
        print(f"  {group}: {', '.join(names) or '-'}")
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("report", type=Path, help="report.html built by snakemake --report")
    parser.add_argument("--figures", type=Path, default=Path("figures"), help="build folder")
    parser.add_argument("--description", action="store_true", help="require the description")
    args = parser.parse_args(argv)
    for path in (args.report, args.figures):
        if not path.exists():
            print(f"check_report: {path} does not exist", file=sys.stderr)
            return 1
    problems = check(args.report, args.figures, args.description)
    for problem in problems:
        print(f"check_report: {problem}", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
