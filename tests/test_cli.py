"""The command line: every command's help has its own name, description and example."""

from __future__ import annotations

import subprocess

import pytest

from windswarm import cli


def _normal(text: str) -> str:
    return " ".join(text.split())


@pytest.mark.parametrize("name", list(cli.COMMANDS))
def test_every_command_helps_with_its_own_name_description_and_example(name, capsys):
    assert name in cli.DETAILS, f"describe {name} in windswarm.cli.DETAILS"
    with pytest.raises(SystemExit) as exit_:
        cli.main([name, "--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    description, example = cli.DETAILS[name]
    assert out.startswith(f"usage: windswarm {name} ")
    assert _normal(description) in _normal(out)  # the whole paragraph, not its first words
    assert f"example:\n  {example}" in out and example.startswith(f"windswarm {name} ")
    assert "``" not in out and ":mod:" not in out and ":func:" not in out  # plain text


def test_version_usage_and_unknown_command(capsys):
    assert cli.main(["--version"]) == 0
    assert capsys.readouterr().out.startswith("windswarm 0.")
    assert cli.main([]) == 0
    assert "windswarm --version" in capsys.readouterr().out
    assert cli.main(["plot-everything"]) == 2
    assert "unknown command 'plot-everything'" in capsys.readouterr().err


def test_the_installed_console_script():
    done = subprocess.run(
        ["windswarm", "ablation-table", "--help"], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0 and done.stdout.startswith("usage: windswarm ablation-table")
    done = subprocess.run(["windswarm", "--version"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stdout.startswith("windswarm ")
