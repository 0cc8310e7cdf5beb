"""Old code against new, side by side: what the benchmarks here share.

The old code is a commit unpacked once with ``git archive`` into the temporary folder. A
benchmark runs one worker process per code tree (``script --worker ...``), which answers
JSON requests on stdin, one line each, so that the requests can alternate between old and
new (old, new, old, ...) and both see the same load.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
OLD_COMMIT = "3642243"  # the commit before the speed-up work


def old_tree(commit: str) -> Path:
    """``code/`` of ``commit`` unpacked (once) into the temporary folder, via ``git archive``."""
    root = Path(tempfile.gettempdir()) / f"windswarm_bench_{commit}"
    if not (root / "code" / "windswarm").is_dir():
        root.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(
            ["git", "-C", str(REPO), "archive", commit, "code"], check=True, capture_output=True
        )
        subprocess.run(["tar", "-x", "-C", str(root)], input=archive.stdout, check=True)
    return root


class Worker:
    """``script --worker *args`` in a subprocess that stays up and answers JSON lines.

    Its first line is a JSON object, kept as :attr:`ready`; ``ready["ready"]`` names the
    ``windswarm`` module the worker imported (:attr:`module`), so the output says which
    code tree ran.
    """

    def __init__(self, script: str | Path, *args: str) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, str(script), "--worker", *args],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env={**os.environ, "PYTHONPATH": ""},
        )
        self.ready = json.loads(self.proc.stdout.readline())
        self.module = self.ready["ready"]

    def ask(self, **req) -> dict:
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait()
