"""``tune``: planner parameters fitted to a robot and a world family (issue 15), with Optuna.

An Optuna study (TPE, or CMA-ES with ``--sampler cmaes``) searches a chosen set of planner parameters
(:data:`DEFAULT_SPACE`, or ``--param NAME=LOW:HIGH[:log]``) on the **training** seeds of a benchmark family
(:data:`~iapf_bringup.evaluation.worlds.FAMILIES`). A trial runs one headless episode per training world with
the local planner ``--planner`` (the episode harness, :mod:`iapf_bringup.evaluation.harness`) and scores:

* objective: the mean BARN score over the worlds (``barn``: ``success * OT / clip(AT, 2 OT, 8 OT)``, maximised);
* constraints (Optuna's ``Trial.set_constraint``: feasible when every value is <= 0; TPE ranks infeasible
  trials below the feasible ones, and the best trial is chosen feasible first): the number of collisions and
  the number of failed runs. A combination the parameter rules refuse (e.g. ``rho0_m`` not above ``S_m``) is
  not run: it scores 0 with every world counted failed, so the sampler learns to avoid it.

``--parallel K`` trials are asked at once (TPE's constant liar keeps them apart) and all their episodes go to
the engine together (``--jobs`` / ``--scheduler``: the Dask cluster of :mod:`iapf_bringup.evaluation.engine`);
each is told as its last episode finishes. The study lives in SQLite (Optuna's RDB storage, ``--storage``,
default ``<out>/study.db``): run the same command again and it continues to ``--trials`` complete trials
(trials an interruption left running are failed and their parameters asked again first).

The best trial (feasible first, then by score) is written as a ROS parameter file (``<out>/tuned.yaml``,
node ``iapf_planner``: the tuned values and the planner choice's own values) that the nodes
(``--ros-args --params-file``) and ``evaluate --params-file`` accept unchanged; it is validated before it is
written. Then the **held-out** seeds (never seen by the study) run with the defaults and with the tuned file,
and ``<out>/report.md`` puts them beside the training score, with Optuna's optimisation history and parameter
importances (PED-ANOVA) as plots.

Usage: ``tune --family dense [--planner iapf_guided] [--trials 40] [--parallel 2] [--limit 30]
[--held-out-limit 30] [--param k_rx=10:1000:log ...] [--jobs 2 | --scheduler tcp://HOST:8786] [--out
results/tune]``.
"""
from __future__ import annotations

import argparse
import math
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence

import yaml

from iapf_common.cli import UsageError, run_command, writable_dir
from iapf_common.parameters import ParameterError, load_ros_params_file, nest

from iapf_bringup.evaluation.engine import (Engine, add_engine_arguments, finished_outputs, in_this_process,
                                            open_engine, parallel_map)
from iapf_bringup.evaluation.harness import (Episode, add_override_arguments, episode_row, overrides_of, time_budget_s,
                                             with_references, world_references)
from iapf_bringup.evaluation.worlds import FAMILIES, family_sets, load_world
from iapf_bringup.headless import LOCAL_PLANNERS, PLANNER_VALUES, load_config

PLANNER_NODE = "iapf_planner"


@dataclass(frozen=True)
class Dimension:
    """One searched parameter: a float in [low, high], sampled on a log scale when ``log``."""

    name: str
    low: float
    high: float
    log: bool = False

    def suggest(self, trial) -> float:
        return trial.suggest_float(self.name, self.low, self.high, log=self.log)


DEFAULT_SPACE = (
    Dimension("k_rx", 10.0, 1000.0, log=True),
    Dimension("rho0_m", 0.7, 2.0),
    Dimension("guidance.lookahead_m", 0.5, 3.0),
    Dimension("guidance.clearance_penalty", 0.5, 20.0, log=True),
)
"""The parameters the issue's hand tuning changed (repulsion gain, influence range, carrot distance, path
clearance cost), over ranges that hold the compact robot (r 0.3 m, S 0.6 m) and the paper's (r 0.5 m)."""


def dimension(text: str) -> Dimension:
    """An argparse ``type`` for ``NAME=LOW:HIGH[:log]``."""
    name, _, bounds = text.partition("=")
    parts = bounds.split(":")
    try:
        low, high = float(parts[0]), float(parts[1])
    except (IndexError, ValueError):
        raise argparse.ArgumentTypeError(f"{text!r}: expected NAME=LOW:HIGH[:log]") from None
    if not name or not low < high or parts[2:] not in ([], ["log"]) or (parts[2:] and low <= 0.0):
        raise argparse.ArgumentTypeError(f"{text!r}: expected NAME=LOW:HIGH[:log] with LOW < HIGH (LOW > 0 for log)")
    return Dimension(name, low, high, log=parts[2:] == ["log"])


@dataclass(frozen=True)
class Score:
    """A set of episodes scored: mean BARN, runs, successes, collisions."""

    barn: float
    runs: int
    successes: int
    collisions: int

    @property
    def failures(self) -> int:
        return self.runs - self.successes

    @property
    def constraints(self) -> dict[str, float]:
        """Optuna's constraint values (feasible: all <= 0)."""
        return {"collisions": float(self.collisions), "failed_runs": float(self.failures)}


def score(rows: Sequence[Mapping[str, Any]]) -> Score:
    return Score(sum(row["barn"] for row in rows) / len(rows) if rows else 0.0, len(rows),
                 sum(bool(row["success"]) for row in rows), sum(bool(row["collision"]) for row in rows))


class Worlds:
    """The solvable worlds of a split, with their references (on ``engine``) and time budgets."""

    def __init__(self, names: Sequence[str], engine: Engine = in_this_process, progress: bool = False):
        references = parallel_map(world_references, list(names), engine, progress, "references")
        self.references = {name: r for name, r in zip(names, references) if r.solvable}
        self.scenarios = {name: load_world(name) for name in self.references}
        self.budgets_s = {name: time_budget_s(self.scenarios[name], r.shortest_m)
                          for name, r in self.references.items()}

    @property
    def names(self) -> list[str]:
        return list(self.references)

    def episodes(self, planner: str, overrides: Mapping[str, Any]) -> list[Episode]:
        return [Episode(name, planner, dict(overrides), timeout_s=self.budgets_s[name]) for name in self.names]

    def scored(self, row: Mapping[str, Any]) -> dict[str, Any]:
        """An episode's row with its world's reference columns (the BARN score)."""
        return with_references(row, self.references[row["world"]])

    def refusal(self, overrides: Mapping[str, Any]) -> Optional[str]:
        """Why the planner refuses ``overrides`` in these worlds (None: it accepts them)."""
        try:
            for scenario in self.scenarios.values():
                load_config(scenario, overrides)
        except ParameterError as error:
            return str(error)
        return None


def evaluate_rows(worlds: Worlds, planner: str, overrides: Mapping[str, Any], engine: Engine, progress: bool,
                  label: str) -> list[dict[str, Any]]:
    episodes = worlds.episodes(planner, overrides)
    rows: list = [None] * len(episodes)
    for index, row in finished_outputs(episode_row, episodes, engine, progress, label):
        rows[index] = worlds.scored(row)
    return rows


def violation(trial) -> float:
    """How far a finished trial is from feasible (0: feasible)."""
    return sum(max(0.0, value) for value in trial.constraints.values()) if trial.constraints else math.inf


def open_study(storage: str, name: str, sampler: str, seed: int):
    """The study ``name`` in ``storage`` (created, or loaded to resume), its interrupted trials failed and
    enqueued again."""
    import optuna

    samplers = {"tpe": lambda: optuna.samplers.TPESampler(seed=seed),
                "cmaes": lambda: optuna.samplers.CmaEsSampler(seed=seed)}
    study = optuna.create_study(storage=storage, study_name=name, direction="maximize",
                                sampler=samplers[sampler](), load_if_exists=True)
    for trial in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        study.tell(trial.number, state=optuna.trial.TrialState.FAIL)
        study.enqueue_trial(trial.params)
    return study


def completed(study) -> list:
    import optuna

    return study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))


def optimize(study, space: Sequence[Dimension], worlds: Worlds, planner: str, base: Mapping[str, Any], trials: int,
             parallel: int, engine: Engine, progress: bool) -> None:
    """Run trials until the study holds ``trials`` complete ones, ``parallel`` at a time, behind one progress
    bar over the episodes of every trial."""
    from tqdm import tqdm

    done = len(completed(study))
    with tqdm(total=trials * len(worlds.names), initial=min(done, trials) * len(worlds.names), unit="ep",
              desc="trials", disable=None if progress else True, file=sys.stderr) as bar:
        _run_trials(study, space, worlds, planner, base, trials, parallel, engine, bar)


def _run_trials(study, space: Sequence[Dimension], worlds: Worlds, planner: str, base: Mapping[str, Any],
                trials: int, parallel: int, engine: Engine, bar) -> None:
    while (remaining := trials - len(completed(study))) > 0:
        batch = {}
        for _ in range(min(parallel, remaining)):
            trial = study.ask()
            overrides = {**base, **{d.name: d.suggest(trial) for d in space}}
            reason = worlds.refusal(overrides)
            if reason is None:
                batch[trial.number] = (trial, overrides)
            else:
                _tell(study, trial, Score(0.0, len(worlds.names), 0, 0), refused=reason)
                bar.update(len(worlds.names))
        tasks = [(number, episode) for number, (_, overrides) in batch.items()
                 for episode in worlds.episodes(planner, overrides)]
        rows: dict[int, list] = {number: [] for number in batch}
        for index, row in finished_outputs(episode_row, [episode for _, episode in tasks], engine):
            bar.update()
            number = tasks[index][0]
            rows[number].append(worlds.scored(row))
            if len(rows[number]) == len(worlds.names):
                _tell(study, batch[number][0], score(rows[number]))


def _tell(study, trial, result: Score, refused: str = "") -> None:
    for key, value in result.constraints.items():
        trial.set_constraint(key, value)
    trial.set_user_attr("successes", result.successes)
    trial.set_user_attr("collisions", result.collisions)
    trial.set_user_attr("runs", result.runs)
    if refused:
        trial.set_user_attr("refused", refused)
    study.tell(trial, result.barn)


def best_trial(study):
    """The feasible trial with the best score, else the least infeasible one (fewest violations, then score)."""
    return min(completed(study), key=lambda t: (violation(t), -t.value, t.number))


def params_file_text(values: Mapping[str, Any], comment: str) -> str:
    """A ROS parameter file for the planner node with ``values`` (dotted names nested, as in config/)."""
    body = yaml.safe_dump({PLANNER_NODE: {"ros__parameters": nest(values)}}, sort_keys=False)
    return "".join(f"# {line}\n" for line in comment.splitlines()) + body


def write_params_file(path: Path, values: Mapping[str, Any], comment: str, worlds: Worlds) -> None:
    """Write ``values`` as a planner parameter file, after checking it reads back and validates in ``worlds``."""
    text = params_file_text(values, comment)
    path.write_text(text)
    reason = worlds.refusal(load_ros_params_file(path, PLANNER_NODE))
    if reason is not None:
        raise ParameterError(f"{path}: the tuned parameters do not validate: {reason}")


def save_plots(study, out: Path) -> list[str]:
    """Optuna's optimisation history and parameter importances (PED-ANOVA) as PNGs in ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import optuna
    from optuna.visualization import matplotlib as optuna_plots

    written = []
    plots = {"history.png": lambda: optuna_plots.plot_optimization_history(study),
             "importances.png": lambda: optuna_plots.plot_param_importances(
                 study, evaluator=optuna.importance.PedAnovaImportanceEvaluator())}
    for name, plot in plots.items():
        axes = plot()
        axes.figure.tight_layout()
        axes.figure.savefig(out / name, dpi=100)
        plt.close(axes.figure)
        written.append(name)
    return written


def _line(label: str, result: Score) -> str:
    return (f"| {label} | {result.runs} | {100.0 * result.successes / max(result.runs, 1):.0f} % | "
            f"{result.collisions} | {result.barn:.3f} |")


def report_text(family: str, planner: str, study, best, training: Score, held_out: dict[str, Score],
                space: Sequence[Dimension], plots: Sequence[str], command: str) -> str:
    rows = "\n".join(f"| `{d.name}` | {d.low:g} | {d.high:g} | {'log' if d.log else 'linear'} | "
                     f"{best.params[d.name]:.4g} |" for d in space)
    results = "\n".join([_line(f"training, trial {best.number}", training),
                         *(_line(f"held-out, {label}", result) for label, result in held_out.items())])
    figures = "\n".join(f"![{name}]({name})" for name in plots)
    return f"""# `tune`: {planner} on the {family} family

Produced by `{command}`: {len(completed(study))} complete trials of study `{study.study_name}`
({type(study.sampler).__name__}). Objective: mean BARN score on the training seeds; constraints: no collision,
no failed run. The held-out seeds were not seen by the study.

| parameter | low | high | scale | best |
|---|---|---|---|---|
{rows}

| seeds | runs | success | collisions | mean BARN |
|---|---|---|---|---|
{results}

{figures}
"""


def _main(argv: Optional[Sequence[str]]) -> int:
    parser = argparse.ArgumentParser(prog="tune", description=__doc__.split("\n\n")[0])
    parser.add_argument("--family", required=True, choices=list(FAMILIES), help="the benchmark family")
    parser.add_argument("--planner", default="iapf_guided", choices=[p for p in LOCAL_PLANNERS if p != "dwa"],
                        help="the local planner tuned (default iapf_guided)")
    parser.add_argument("--param", action="append", type=dimension, default=[], metavar="NAME=LOW:HIGH[:log]",
                        help="a searched parameter (repeat; default: " +
                             ", ".join(f"{d.name}={d.low:g}:{d.high:g}{':log' if d.log else ''}" for d in DEFAULT_SPACE) + ")")
    add_override_arguments(parser)  # fixed for every trial
    parser.add_argument("--trials", type=int, default=40, help="complete trials the study ends with (default 40)")
    parser.add_argument("--parallel", type=int, default=2, help="trials run at once (default 2)")
    parser.add_argument("--limit", type=int, default=30, help="training worlds (default 30)")
    parser.add_argument("--held-out-limit", type=int, default=30, help="held-out worlds reported (default 30)")
    parser.add_argument("--sampler", choices=("tpe", "cmaes"), default="tpe", help="Optuna sampler (default tpe)")
    parser.add_argument("--seed", type=int, default=0, help="the sampler's seed")
    parser.add_argument("--out", type=Path, default=Path("results/tune"), help="output directory")
    parser.add_argument("--storage", help="Optuna storage URL (default sqlite:///<out>/study.db)")
    parser.add_argument("--study-name", help="default <family>_<planner>")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_engine_arguments(parser)
    args = parser.parse_args(argv)
    if args.trials < 1 or args.parallel < 1 or args.limit < 1 or args.held_out_limit < 0:
        raise UsageError("--trials, --parallel and --limit must be at least 1, --held-out-limit at least 0")
    writable_dir(args.out, "--out")
    command = "tune " + " ".join(sys.argv[1:] if argv is None else argv)
    with open_engine(args.jobs, args.scheduler) as engine:
        report = run_tune(args, engine, command)
    print(report)
    return 0


def run_tune(args: argparse.Namespace, engine: Engine, command: str) -> str:
    """The study of the parsed ``args`` on ``engine``: optimise, write tuned.yaml, report the held-out seeds."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
    space, progress = args.param or list(DEFAULT_SPACE), not args.no_progress
    base = {**PLANNER_VALUES.get(args.planner, {}), **overrides_of(args)}
    training = Worlds(family_sets([args.family], "training", args.limit)[args.family], engine, progress)
    for d in space:  # a misspelt name fails here, with the planner's did-you-mean, before the first trial
        reason = training.refusal({**base, d.name: d.low})
        if reason is not None and "unknown" in reason:
            raise UsageError(f"--param {d.name}: {reason}")
    study = open_study(args.storage or f"sqlite:///{args.out.resolve() / 'study.db'}",
                       args.study_name or f"{args.family}_{args.planner}", args.sampler, args.seed)
    optimize(study, space, training, args.planner, base, args.trials, args.parallel, engine, progress)
    best = best_trial(study)
    tuned = {**base, **best.params}
    write_params_file(args.out / "tuned.yaml", tuned, f"Planner parameters fitted by `{command}`\n(study "
                      f"{study.study_name}, trial {best.number}, training mean BARN {best.value:.3f}); use with "
                      f"--ros-args --params-file or evaluate --params-file.", training)
    held_out = Worlds(family_sets([args.family], "held_out", args.held_out_limit)[args.family], engine, progress)
    held = {label: score(evaluate_rows(held_out, args.planner, overrides, engine, progress, f"held-out {label}"))
            for label, overrides in (("defaults", base), ("tuned", tuned))} if held_out.names else {}
    training_score = Score(best.value, best.user_attrs["runs"], best.user_attrs["successes"],
                           best.user_attrs["collisions"])
    plots = save_plots(study, args.out) if len(completed(study)) > 1 else []
    report = report_text(args.family, args.planner, study, best, training_score, held, space, plots, command)
    (args.out / "report.md").write_text(report)
    return report


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The ``tune`` command: 0, or one line and 2 for bad input, 130 on Ctrl-C."""
    return run_command("tune", _main, argv)


if __name__ == "__main__":
    sys.exit(main())
