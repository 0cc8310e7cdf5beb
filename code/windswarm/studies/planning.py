"""What the studies run (:mod:`windswarm.studies.planning`)
=========================================================

The planning of ``rules/studies.smk``: which checkpoints a study trains, which evaluation
records each row of its table reads, and where they are. The rules call these methods and
stay declarative; the paths are those of the workflow (``results_dir`` and
``checkpoint_dir`` of the running profile).

Conditions study. A condition changes dotted keys of the profile (``set``) beyond the
study's common ones. It trains and evaluates the models it applies to only where it
changes something; otherwise its rows read the baseline's records (``ours``), and those
are the main pipeline's when the study has no common keys. A classical controller has no
training, so it is evaluated again only where the condition changes the simulator or the
evaluation (``swarm.*``, ``evaluation.*`` keys).

Budget study. One run per model and seed trains to the model's largest multiple of the
profile's budget and keeps a snapshot at each smaller multiple; every snapshot is scored.

.. autosummary::

   ConditionsPlan   the conditions study's runs, records and checkpoints
   BudgetPlan       the budget study's
   StudiesPlan      the studies a profile builds (workflow.studies), together
   study_file       the path of a study file, relative to the working directory if inside
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from windswarm.studies.profiles import load_study

BASELINE = "ours"  # the conditions study's baseline condition
# keys that change what a controller meets: the simulator, the protocol and the winds
SIMULATOR_SECTIONS = ("swarm", "evaluation", "wind", "wind_dir")
CONDITION_OUTPUTS = ["figures/conditions.pdf", "figures/conditions_table.md"]
BUDGET_OUTPUTS = ["figures/budget.pdf", "figures/budget_table.md"]
RELEASES_FIGURE = "figures/re_evolution_releases.pdf"  # Re(t) of every wind release


def study_file(config_dir: str | Path, name: str) -> str:
    """``config_dir/studies/name.yaml``, relative to the working directory where inside it."""
    path = Path(config_dir) / "studies" / f"{name}.yaml"
    return str(path.relative_to(Path.cwd()) if path.is_relative_to(Path.cwd()) else path)


def _touches_simulator(changes: dict[str, Any]) -> bool:
    return any(key.split(".")[0] in SIMULATOR_SECTIONS for key in changes)


@dataclass(frozen=True)
class ConditionsPlan:
    """The conditions study's runs.

    Parameters
    ----------
    study : dict
        The study file as :func:`~windswarm.studies.profiles.load_study` reads it.
    results_dir, checkpoint_dir : str
        The running profile's folders (``results_dir``, ``checkpoint_dir``).
    """

    study: dict[str, Any]
    results_dir: str
    checkpoint_dir: str
    study_winds: tuple[str, ...] = ()
    """The releases of the study's ``winds`` the profile runs (``workflow.study_winds``)."""

    @property
    def folder(self) -> str:
        """The study's results folder: profiles and evaluations of its own runs."""
        return f"{self.results_dir}/studies/conditions"

    @property
    def conditions(self) -> list[str]:
        """The conditions the profile runs: those in its own winds or a listed release."""
        specs = self.study["conditions"].items()
        return [c for c, s in specs if s.get("winds") is None or s["winds"] in self.study_winds]

    def changes(self, condition: str) -> dict[str, Any]:
        """The keys ``condition`` changes beyond the study's common ones: those of its winds
        (``winds``, a release other than the profile's), then its own."""
        spec = self.study["conditions"][condition]
        winds = self.study.get("winds", {}).get(spec.get("winds"), {})
        return {**winds.get("set", {}), **spec.get("set", {})}

    def winds(self, condition: str) -> str | None:
        """The name of the wind release ``condition`` runs in; None: the profile's own."""
        return self.study["conditions"][condition].get("winds")

    def wind_dir(self, condition: str) -> str | None:
        """The wind folder of ``condition``'s release; None: the profile's ``wind_dir``."""
        return self.changes(condition).get("wind_dir")

    def wind_dirs(self) -> dict[str, str]:
        """Wind folder of every release the study adds -> the first condition that runs in it
        (whose profile generates its files)."""
        out: dict[str, str] = {}
        for c in self.conditions:
            if self.wind_dir(c):
                out.setdefault(self.wind_dir(c), c)
        return out

    def verified(self, condition: str, ids: list[str]) -> list[str]:
        """Markers of ``condition``'s wind fields ``ids`` checked against their release's
        manifests: the main pipeline's (``results_dir/verified``) in the profile's winds,
        the study's (``folder/verified/<wind folder>``) in a release it adds."""
        winds = self.wind_dir(condition)
        if winds is None:
            return [f"{self.results_dir}/verified/wind_{i}.ok" for i in ids]
        return [f"{self.folder}/verified/{winds}/wind_{i}.ok" for i in ids]

    def robots(self, condition: str) -> str:
        """The robots ``condition`` scores: ``all`` or ``interior``."""
        return self.study["conditions"][condition].get("robots", "all")

    def export_records(self, condition: str) -> list[str]:
        """``condition:method:record`` of ``condition``'s cells (``windswarm export-results``)."""
        return [f"{c}:{m}:{path}" for c, m, path in self.records() if c == condition]

    def seeds(self, condition: str) -> list[int]:
        """The training seeds of ``condition``'s models (default: the study's)."""
        return list(self.study["conditions"][condition].get("seeds", self.study["seeds"]))

    def baselines(self, condition: str) -> list[str]:
        """The section-1 baseline rows scored under ``condition`` (its winds' ``baselines``)."""
        winds = self.study.get("winds", {}).get(self.winds(condition), {})
        return list(winds.get("baselines", []))

    def baseline_level(self, condition: str) -> str:
        """The noise level of ``windswarm.evaluation.baselines`` that ``condition`` runs at:
        the as-run noise where it sets the sensor noise, the paper's otherwise."""
        return "as_run" if "swarm.noise_position" in self.changes(condition) else "paper"

    def baseline_result(self, condition: str, row: str) -> str:
        """Evaluation record of baseline row ``row`` under ``condition``."""
        return f"{self.folder}/{condition}/eval/baselines/{row}.nc"

    def models(self, condition: str) -> list[str]:
        """The learned models ``condition`` applies to (default: the study's)."""
        return list(self.study["conditions"][condition].get("models", self.study["models"]))

    def skipped(self, condition: str, method: str) -> bool:
        """Whether ``condition`` leaves ``method`` out (its table shows it as not run)."""
        return method in self.study["conditions"][condition].get("skip", [])

    def served_by(self, condition: str, method: str, learned: bool = True) -> str | None:
        """The condition whose run of ``method`` ``condition`` scores; None: the main pipeline's.

        A condition without keys of its own (or a model it does not apply to) scores the
        baseline's runs, and a controller the baseline's unless the condition changes the
        simulator; the baseline is the main pipeline's run when the study has no common keys.
        """
        common, own = self.study.get("set", {}), self.changes(condition)
        if learned:
            if not own or method not in self.models(condition):
                condition = BASELINE
            baseline_is_main = not common
        else:
            if not _touches_simulator(own):
                condition = BASELINE
            baseline_is_main = not _touches_simulator(common)
        return None if condition == BASELINE and baseline_is_main else condition

    def trains_models(self, condition: str) -> bool:
        """Whether ``condition`` trains models of its own (into checkpoints/conditions/...)."""
        return any(self.served_by(condition, m) == condition for m in self.models(condition))

    def result(self, condition: str, method: str, seed: int | None = None) -> str:
        """Evaluation record of ``method`` (with a seed: a learned model) under ``condition``."""
        source = self.served_by(condition, method, learned=seed is not None)
        folder = f"{self.results_dir}/eval" if source is None else f"{self.folder}/{source}/eval"
        if seed is None:
            return f"{folder}/classical/{method}.nc"
        return f"{folder}/{method}/seed{seed}.nc"

    def records(self) -> list[tuple[str, str, str]]:
        """(condition, method, record) of every cell of the table, learned models first."""
        learned = [
            (c, m, self.result(c, m, s))
            for c in self.conditions
            for m in self.study["models"]
            for s in self.seeds(c)
            if not self.skipped(c, m)
        ]
        classical = [(c, m, self.result(c, m)) for c in self.conditions for m in self.controllers]
        baselines = [
            (c, row, self.baseline_result(c, row)) for c in self.conditions
            for row in self.baselines(c)
        ]  # fmt: skip
        return learned + classical + baselines

    @property
    def controllers(self) -> list[str]:
        return list(self.study["controllers"])

    def results(self) -> list[str]:
        """Every evaluation record the table reads, once each, sorted."""
        return sorted({path for _, _, path in self.records()})

    def record_args(self) -> list[str]:
        """``condition:method:record`` of each cell (``windswarm conditions-table --record``)."""
        return [f"{c}:{m}:{path}" for c, m, path in self.records()]

    def own_results(self) -> list[str]:
        """The records of the study's own runs (under :attr:`folder`), sorted."""
        return [r for r in self.results() if r.startswith(f"{self.folder}/")]

    def checkpoints(self) -> list[str]:
        """The checkpoints the study trains."""
        return [
            f"{self.checkpoint_dir}/conditions/{c}/{m}/seed{s}.pt"
            for c in self.conditions
            if self.trains_models(c)
            for m in self.models(c)
            if not self.skipped(c, m)
            for s in self.seeds(c)
        ]


@dataclass(frozen=True)
class BudgetPlan:
    """The budget study's runs.

    Parameters
    ----------
    study : dict
        The study file as :func:`~windswarm.studies.profiles.load_study` reads it.
    results_dir, checkpoint_dir : str
        The running profile's folders.
    budget : int
        The profile's training budget (``train.total_timesteps``), team-steps: multiple 1.
    """

    study: dict[str, Any]
    results_dir: str
    checkpoint_dir: str
    budget: int

    @property
    def folder(self) -> str:
        """The study's results folder: profiles and evaluations."""
        return f"{self.results_dir}/studies/budget"

    @property
    def runs(self) -> dict[str, dict[str, Any]]:
        """Model -> its run (``seeds``, ``up_to``)."""
        return self.study["runs"]

    def multiples(self, model: str) -> list[int]:
        """The multiples of the budget at which ``model`` is scored, the largest last."""
        return [m for m in self.study["multiples"] if m <= self.runs[model]["up_to"]]

    def checkpoint(self, model: str, seed: int, multiple: int) -> str:
        """The run's final checkpoint at its top multiple, a snapshot below it."""
        stem = f"{self.checkpoint_dir}/budget/{model}/seed{seed}"
        if multiple == self.runs[model]["up_to"]:
            return f"{stem}.pt"
        return f"{stem}.step{multiple * self.budget}.pt"

    def snapshots(self, model: str) -> list[str]:
        """The snapshots of ``model``'s run below its top multiple, with a ``{seed}`` field."""
        stem = f"{self.checkpoint_dir}/budget/{model}/seed{{seed}}"
        return [f"{stem}.step{m * self.budget}.pt" for m in self.multiples(model)[:-1]]

    def records(self) -> list[tuple[str, int, str]]:
        """(method, multiple, record) of every cell of the table; controllers at multiple 0."""
        learned = [
            (m, x, f"{self.folder}/eval/{m}/x{x}/seed{s}.nc")
            for m, run in self.runs.items()
            for s in run["seeds"]
            for x in self.multiples(m)
        ]
        classical = [
            (c, 0, f"{self.folder}/eval/classical/{c}.nc") for c in self.study["controllers"]
        ]
        return learned + classical

    def results(self) -> list[str]:
        """Every evaluation record the table reads, in table order."""
        return [path for _, _, path in self.records()]

    def record_args(self) -> list[str]:
        """``method:multiple:record`` of each cell (``windswarm budget-table --record``)."""
        return [f"{m}:{x}:{path}" for m, x, path in self.records()]

    def checkpoints(self) -> list[str]:
        """The study's checkpoints, snapshots included."""
        return [
            self.checkpoint(m, s, x)
            for m, run in self.runs.items()
            for s in run["seeds"]
            for x in self.multiples(m)
        ]


@dataclass(frozen=True)
class StudiesPlan:
    """The studies a profile builds (``workflow.studies``), as the workflow sees them.

    Parameters
    ----------
    studies : list of str
        ``workflow.studies``: any of ``conditions``, ``budget``.
    conditions : ConditionsPlan
    budget : BudgetPlan
    """

    studies: list[str]
    conditions: ConditionsPlan
    budget: BudgetPlan

    @classmethod
    def from_config(cls, config: dict[str, Any], config_dir: str | Path) -> StudiesPlan:
        """The plan of a validated profile; the study files are read from ``config_dir``."""
        results, ckpt = config["results_dir"], config["checkpoint_dir"]
        cond = load_study(study_file(config_dir, "conditions"))
        budget = load_study(study_file(config_dir, "budget"))
        return cls(
            list(config["workflow"]["studies"]),
            ConditionsPlan(cond, results, ckpt, tuple(config["workflow"].get("study_winds", ()))),
            BudgetPlan(budget, results, ckpt, int(config["train"]["total_timesteps"])),
        )

    def results(self) -> list[str]:
        """Every evaluation record the built studies' tables read."""
        out = self.conditions.results() if "conditions" in self.studies else []
        return out + (self.budget.results() if "budget" in self.studies else [])

    def learned_results(self) -> list[str]:
        """Evaluations of the studies' own checkpoints (the committed reference covers them)."""
        out = self.conditions.own_results() if "conditions" in self.studies else []
        out += self.budget.results() if "budget" in self.studies else []
        # the classical controllers and the section-1 baselines have no checkpoint
        return sorted({r for r in out if "/classical/" not in r and "/baselines/" not in r})

    def checkpoints(self) -> list[str]:
        """The built studies' checkpoints, snapshots included."""
        out = self.conditions.checkpoints() if "conditions" in self.studies else []
        return out + (self.budget.checkpoints() if "budget" in self.studies else [])

    def outputs(self, reference_check: str | None = None) -> list[str]:
        """The figures and tables of the built studies, and ``reference_check`` (the report
        of their fresh evaluations against a committed reference) if given."""
        out = {"conditions": CONDITION_OUTPUTS, "budget": BUDGET_OUTPUTS}
        paths = [path for study in self.studies for path in out[study]]
        if reference_check and self.studies:
            paths.append(reference_check)
        return paths

    def targets(self, reference_check: str | None = None) -> list[str]:
        """Everything the ``studies`` target builds: :meth:`outputs`, the compact results and
        the wind releases the conditions study adds."""
        return self.outputs(reference_check) + self.compact_outputs() + self.wind_outputs()

    def compact_outputs(self) -> list[str]:
        """The built studies' compact per-episode results (``results_dir/compact``): one
        folder per condition (each its own protocol), one for the budget."""
        out = []
        if "conditions" in self.studies:
            cond = self.conditions
            out += [f"{cond.results_dir}/compact/conditions/{c}/position_error.csv"
                    for c in cond.conditions]  # fmt: skip
        if "budget" in self.studies:
            out.append(f"{self.budget.results_dir}/compact/budget/position_error.csv")
        return out

    def wind_outputs(self) -> list[str]:
        """The wind releases the conditions study adds, verified, and their Re figure."""
        if "conditions" not in self.studies or not self.conditions.wind_dirs():
            return []
        folders = self.conditions.wind_dirs()
        verified = [f"{self.conditions.folder}/verified/{d}/all.txt" for d in folders]
        return verified + [RELEASES_FIGURE]
