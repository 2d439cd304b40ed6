"""The evolution table: steps and wall time to success >= 0.8 on the target robot, and success on the stock robot.

One row per (method, target, seed, preset, Jacobian mode) in
``benchmarks/results/evolution.json`` (and ``evolution.md``, the same as a
table), written as each cell finishes. Cells run one after another, each with
``herd evolve`` settings; a cell whose run folder holds a checkpoint resumes it,
so the script can be stopped and started again at any time::

    python benchmarks/bench_evolution.py --cell sawyer:linear --cell sawyer:deps:on-failure \
        --preset default --max-steps 600000 --workers 2

The run folders live under ``benchmarks/results/evolution_runs/`` so that a long
run's latest checkpoint (a few hundred kB) can be committed and resumed on
another machine. Time nothing else on the machine while this runs.
"""
from __future__ import annotations

import argparse
import csv
import itertools
import json
import os
import shlex
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
from herd_robosuite.learning.serialization import write_json  # noqa: E402  (after MUJOCO_GL)

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
RUNS = RESULTS / "evolution_runs"
ROW_KEYS = ("method", "target", "seed", "preset", "jacobian", "jacobian_actions", "jacobian_designs", "step_metric", "min_steps", "gate", "gate_robots", "sample_range",
            "hold_new_inputs", "collapse_patience", "exploration_scale", "exploration_scales", "max_steps", "status", "steps",
            "wall_s", "rounds", "npg_updates", "restores", "success_target", "success_stock", "overhead_fraction",
            "switch_fraction", "morph_versions", "command")


DEFAULT_CAP = 600_000
UNNAMED_RANGE = 0.1  # the sample range of every run before the option: their folders and rows do not name it
CONTINUED = "continued.json"  # in a run folder that began as a copy of a capped run
MORPH_TAGS = {2: "fade", 3: "fade-noair", 4: "fade-noair-softlim"}  # version of the evolving robots (models/morph.py MORPH_VERSION) -> its folder tag; 1: none


def cell_name(target: str, method: str, jacobian: str | None, preset: str, seed: int, metric: str,
              gate: str = "sampled", max_steps: int = DEFAULT_CAP, held: bool = False,
              gate_robots: str = "neighbourhood", sample_range: float = UNNAMED_RANGE, collapse_patience: int = 0,
              morph_version: int = 1, exploration_scale: float = 1.0, jacobian_actions: str | None = None,
              min_step: float | None = None, jacobian_design: str = "random") -> str:
    """The run folder's name; ``held``: the inputs idle on the hand held (``hold_new_inputs``),
    ``gate_robots="alpha"`` (``on-alpha``), a sample range other than 0.1 (``r0.03``, as every
    run since 0.03 became the default), a collapsed policy put back (``restore3``), the robots'
    version where it is not the first (``fade``, :data:`MORPH_TAGS`) and a carried policy's exploration
    scale other than 1 (``std0.5``), a ``deps`` Jacobian on the mean action under the sampled gate
    (``jac-mean``), one robot per parameter for it (``jac-coord``) and the step control's smallest step
    (``minstep0.00375``), none of them in older names."""
    from herd_robosuite.evolution.evolve import STARTS_AT_GOAL

    on_alpha = gate_robots == "alpha" and method not in STARTS_AT_GOAL
    mean_jacobian = method == "deps" and jacobian_actions == "mean" and gate != "mean"  # gate-mean implies it
    parts = ([target, method] + ([jacobian] if method == "deps" else []) + (["jac-mean"] if mean_jacobian else [])
             + (["jac-coord"] if method == "deps" and jacobian_design == "coordinate" else [])
             + [preset, metric]
             + (["gate-mean"] if gate == "mean" else []) + (["on-alpha"] if on_alpha else [])
             + (["held"] if held else [])
             + ([f"r{sample_range:g}"] if sample_range != UNNAMED_RANGE and method not in STARTS_AT_GOAL else [])
             + ([f"restore{collapse_patience}"] if collapse_patience and method not in STARTS_AT_GOAL else [])
             + ([MORPH_TAGS[morph_version]] if morph_version in MORPH_TAGS else [])
             + ([f"std{exploration_scale:g}"] if exploration_scale != 1.0 and method != "scratch" else [])
             + ([f"minstep{min_step:g}"] if min_step is not None and method not in STARTS_AT_GOAL else [])
             + ([f"cap{max_steps // 1000}k"] if max_steps != DEFAULT_CAP else []) + [f"seed{seed}"])
    return "-".join(parts)


def continue_capped(run_dir: Path, uncapped_name: str, max_steps: int, before: list = (),
                    source: str | None = None) -> None:
    """A new run under a larger cap starts from the same cell's run capped under a smaller one, if any.

    ``uncapped_name`` is the cell's name under the default cap. The capped run's folder is copied,
    never changed, so its row stays as it was; the copy then resumes (``evolve`` goes on from a
    capped checkpoint when the cap is larger). The copy's ``continued.json`` names the run it
    continues, for this call and every later resume. ``before``: (uncapped name, collapse patience
    or None) of earlier forms of the same cell, tried in order after its own: without the policy
    restore, whose capped runs it may continue where the restore would never have acted on them
    (:func:`would_have_restored`: until it acts the two are the same run), and on an older version of
    the robots (``--accept-morph-change``; the checkpoint records where the version changed).
    ``source``: the folder to continue, one of those candidates, in place of the largest cap (a
    policy that fails on today's robots where its run stopped is better continued from earlier). A
    source named so may also be a run that has not reached its cap, of an earlier form of the cell (one
    without the step control, or with random Jacobian draws): the copy goes on from where it stands, under
    the new form's settings.
    """
    import re
    import shutil

    from herd_robosuite.learning.serialization import read_tensors

    if run_dir.exists():
        return
    sources = []  # (cap, folder, collapse patience or None, whether the folder is of this very cell), own cell first
    for name, patience in [(uncapped_name, None), *before]:
        stem, seed = name.rsplit("-seed", 1)
        found = {DEFAULT_CAP: RUNS / name}
        for folder in RUNS.glob(f"{stem}-cap*k-seed{seed}"):
            match = re.fullmatch(rf"{re.escape(stem)}-cap(\d+)k-seed{seed}", folder.name)
            if match:
                found[int(match.group(1)) * 1000] = folder
        sources += [(cap, folder, patience, name == uncapped_name)
                    for cap, folder in sorted(found.items(), reverse=True) if cap < max_steps]
    if source is not None:
        chosen = [s for s in sources if s[1].name == source]
        if not chosen:
            raise SystemExit(f"bench_evolution: error: --continues {source!r} is not a capped run of this cell under a "
                             f"smaller cap; candidates: {', '.join(s[1].name for s in sources if s[1].exists())}")
        sources = chosen
    for cap, folder, patience, own in sources:
        checkpoint = folder / "evolution.safetensors"
        if not checkpoint.exists():
            continue
        phase = read_tensors(checkpoint, kind="evolution-checkpoint")[1]["state"]["phase"]
        if not (phase == "capped" or (phase == "path" and source is not None and not own)):
            continue
        if patience is not None and would_have_restored(folder, patience):
            continue
        shutil.copytree(folder, run_dir)
        write_json(run_dir / CONTINUED, {"continues": folder.name, "cap": cap})
        return
    if source is not None:
        raise SystemExit(f"bench_evolution: error: {source} is not a capped run (or the restore would have acted "
                         "in it): nothing to continue")


def named_exploration_scale(folder: str) -> float:
    """The exploration scale a run folder's name gives (``std0.5``; none: 1, the expert's own)."""
    import re

    match = re.search(r"-std([0-9.]+)-", folder)
    return float(match.group(1)) if match else 1.0


def would_have_restored(run_dir: Path, patience: int) -> bool:
    """Whether a run without the policy restore had ``patience`` path batches in a row with no success on
    alpha nor ahead, in a round where a measurement had succeeded before them (``evolve``'s rule)."""
    with open(run_dir / "progress.csv", newline="") as handle:
        rows = [r for r in csv.DictReader(handle) if r["phase"] == "path"]
    best, barren, at_round = 0.0, 0, None
    for r in rows:
        if r["round"] != at_round:
            best, barren, at_round = 0.0, 0, r["round"]
        success = float(r["success_rate"])
        barren = barren + 1 if success == 0 and float(r["train_success"] or 0) == 0 else 0
        if barren >= patience and best > 0:
            return True
        best = max(best, success)
    return False


def path_success(run_dir: Path) -> tuple[float, int] | None:
    """The mean success of a run's batches on the path (probes and training batches, each judged by
    its gate), and how many there were; None for a run without any (``finetune``, ``scratch``).

    A round passes once one batch reaches q, so the rounds alone say little about the policy: at
    40 % per batch, a pass at 8 of 12 comes in about one batch in 13. This mean is what the policy
    did along the path.
    """
    progress = run_dir / "progress.csv"
    if not progress.exists():
        return None
    with open(progress, newline="") as handle:
        rates = [float(r["success_rate"]) for r in csv.DictReader(handle) if r["phase"] == "path" and r["success_rate"]]
    return (sum(rates) / len(rates), len(rates)) if rates else None


def _path_success_cell(run_dir: Path) -> str:
    found = path_success(run_dir)
    return "" if found is None else f"{found[0]:.2f} ({found[1]})"


def _alpha_cell(run_dir: Path) -> str:
    """Where a run's robot stands, as its checkpoint says: alpha's mean, and its range where it is not one value."""
    import numpy as np

    from herd_robosuite.learning.serialization import read_tensors

    checkpoint = run_dir / "evolution.safetensors"
    if not checkpoint.exists():
        return ""
    alpha = np.asarray(read_tensors(checkpoint, kind="evolution-checkpoint")[1]["state"]["alpha"])
    low, mean, high = alpha.min(), alpha.mean(), alpha.max()
    return f"{mean:.3f}" if high - low < 5e-4 else f"{mean:.3f} ({low:.3f}-{high:.3f})"


def _range_cell(row: dict) -> str:
    from herd_robosuite.evolution.evolve import STARTS_AT_GOAL

    return "n/a" if row["method"] in STARTS_AT_GOAL else f"{_sample_range(row):g}"


def _restore_cell(row: dict) -> str:
    from herd_robosuite.evolution.evolve import STARTS_AT_GOAL

    if row["method"] in STARTS_AT_GOAL:
        return "n/a"
    patience = _collapse_patience(row)
    return f"{patience} ({row.get('restores') or 0} put back)" if patience else "off"


def _new_inputs(row: dict) -> str:
    if row["method"] == "scratch":
        return "n/a"  # a fresh policy: every input is new to it
    return "held" if row.get("hold_new_inputs") else "free"


def row_folder(row: dict) -> Path:
    """The run folder of a finished row."""
    return RUNS / cell_name(row["target"], row["method"], row["jacobian"], row["preset"], row["seed"],
                            row["step_metric"], row.get("gate") or "sampled", row["max_steps"],
                            held=bool(row.get("hold_new_inputs")), gate_robots=_gate_robots(row),
                            sample_range=_sample_range(row), collapse_patience=_collapse_patience(row),
                            morph_version=_morph_version(row), exploration_scale=_exploration_scale(row),
                            jacobian_actions=_jacobian_actions(row), min_step=_min_step(row),
                            jacobian_design=_jacobian_designs(row)[-1][0])


def _jacobian_actions(row: dict) -> str | None:
    """A ``deps`` row's Jacobian actions (rows before the setting: the gate's); None for the other methods."""
    if row["method"] != "deps":
        return None
    return row.get("jacobian_actions") or row.get("gate") or "sampled"


def _morph_version(row: dict) -> int:
    """The version of the robots a row ended on (rows before versions were kept: 1)."""
    return (row.get("morph_versions") or [[1, 0]])[-1][0]


def _exploration_scale(row: dict) -> float:
    """A row's exploration scale (rows before the setting: 1; scratch refuses any other)."""
    return row.get("exploration_scale") or 1.0


def _jacobian_designs(row: dict) -> list:
    """A deps row's Jacobian designs, [design, first round] each (rows before the setting: random draws)."""
    return row.get("jacobian_designs") or [["random", 0]]


def _exploration_scales(row: dict) -> list:
    """A row's exploration scales, [scale, first round] each (rows before a resume could change it: its one)."""
    return row.get("exploration_scales") or [[_exploration_scale(row), 0]]


def _min_steps(row: dict) -> list:
    """A row's step controls, [min_step (None: fixed steps), first round] each (rows before the control: fixed)."""
    return row.get("min_steps") or [[None, 0]]


def _min_step(row: dict) -> float | None:
    """The step control a row ended with (its folder's name says it)."""
    return _min_steps(row)[-1][0]


def _step_cell(row: dict) -> str:
    from herd_robosuite.evolution.evolve import STARTS_AT_GOAL

    if row["method"] in STARTS_AT_GOAL:
        return "n/a"
    return ", ".join(("fixed" if m is None else f"min {m:g}") + (f" from round {r}" if r else "")
                     for m, r in _min_steps(row))


def _std_cell(row: dict) -> str:
    if row["method"] == "scratch":
        return "n/a"
    return ", ".join(f"{s:g}" + (f" from round {r}" if r else "") for s, r in _exploration_scales(row))


def _robots_cell(row: dict) -> str:
    versions = row.get("morph_versions") or [[1, 0]]
    return ", ".join(f"v{v}" + (f" from round {r}" if r else "") for v, r in versions)


def _gate_robots(row: dict) -> str:
    """Where a path method's row judged its policy (rows before the setting: the neighbourhood)."""
    from herd_robosuite.evolution.evolve import STARTS_AT_GOAL

    if row["method"] in STARTS_AT_GOAL:
        return ""
    return row.get("gate_robots") or "neighbourhood"


def _collapse_patience(row: dict) -> int:
    """A path method's ``collapse_patience`` (rows before the setting: 0, never); 0 for the methods that
    start at the goal, where it never acts."""
    from herd_robosuite.evolution.evolve import STARTS_AT_GOAL

    return 0 if row["method"] in STARTS_AT_GOAL else row.get("collapse_patience") or 0


def _sample_range(row: dict) -> float:
    """A row's starting sample range (rows before the column: 0.1)."""
    return row.get("sample_range") or UNNAMED_RANGE


def parse_cell(text: str) -> tuple[str, str, str | None]:
    """``TARGET:METHOD[:JACOBIAN]``, e.g. ``sawyer:deps:on-failure``."""
    parts = text.split(":")
    if len(parts) not in (2, 3):
        raise SystemExit(f"bench_evolution: error: a cell is TARGET:METHOD[:JACOBIAN], got {text!r}")
    target, method = parts[:2]
    jacobian = parts[2] if len(parts) == 3 else ("every-round" if method == "deps" else None)
    return target, method, jacobian


TARGETS = ("sawyer", "jaco")
METHODS = ("deps", "linear", "finetune", "scratch")


def cell_row(rows: list[dict], target: str, method: str, seed: int = 0) -> dict | None:
    """The finished row that stands for a (target, method) cell: the cheapest that reached success on the
    target robot, else the one on the newest robots, and of those the one that spent the most steps (a
    continuation holds its capped run). None where the cell has no finished row."""
    from herd_robosuite.evolution.evolve import EvolveConfig

    mine = [r for r in rows if (r["target"], r["method"], r["seed"]) == (target, method, seed)]
    if not mine:
        return None
    reached = [r for r in mine if (r["success_target"] or 0) >= EvolveConfig.goal_success]
    if reached:
        return min(reached, key=lambda r: r["steps"])
    return max(mine, key=lambda r: (_morph_version(r), r["steps"]))


def cell_lines(rows: list[dict], seed: int = 0) -> list[str]:
    """The table of the eight (target, method) cells at one seed, one finished row each (:func:`cell_row`)."""
    from herd_robosuite.evolution.evolve import EvolveConfig

    lines = [f"## The eight cells, seed {seed}", "",
             f"Each cell's run that reached success >= {EvolveConfig.goal_success:g} on the alpha = 1 robot with the fewest steps, else "
             "its run on the newest robots that spent the most (every run of a cell is in the table below).", "",
             "| target | method | preset | robots | cap | status | steps | wall (min) | alpha reached | "
             "success alpha=1 | success stock |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for target in TARGETS:
        for method in METHODS:
            r = cell_row(rows, target, method, seed)
            if r is None:
                lines.append(f"| {target} | {method} | | | | not finished (see In progress) | | | | | |")
                continue
            lines.append(f"| {target} | {method} | {r['preset']} | {_robots_cell(r)} | {r['max_steps']:,} | "
                         f"{r['status']} | {r['steps']:,} | {r['wall_s'] / 60:.1f} | {_alpha_cell(row_folder(r))} | "
                         f"{r['success_target']} | {r['success_stock']} |")
    return lines + [""]


def write_tables(rows: list[dict]) -> None:
    rows = sorted(rows, key=lambda r: (r["target"], r["preset"], r["method"], str(r["jacobian"]), r.get("gate") or "sampled",
                                         _gate_robots(r), _sample_range(r), bool(r.get("hold_new_inputs")), r["seed"],
                                         r["max_steps"]))
    write_json(RESULTS / "evolution.json", rows)
    lines = ["# Hand-to-robot evolution (default scene)", ""] + cell_lines(rows) + ["## Finished runs", "",
             "Steps count every simulated step: probes, Jacobian rollouts, training and evaluations. "
             "`success_target`: deterministic, on the alpha = 1 robot; `success_stock`: the same policy on "
             "robosuite's stock robot through the adapter. `status` capped: the run hit `max_steps` first. "
             "`gate`: what passes the thresholds, the sampled training batch or the policy's mean "
             "(`herd evolve --gate`). `step`: the evolution step xi of every round (fixed) or under the step "
             "control, where a step whose robot fails is taken back and halved down to its min, and one after a "
             "passed probe doubles (`--min-step`; fixed for every row before it). `jacobian`: when a deps run estimates it, and with (mean) on the policy's mean "
             "action (`--jacobian-actions`; the gate's actions for every row before it), and coordinate where its robots "
             "advance one parameter each (`--jacobian-design`; random draws for every row before it). `new inputs`: the carried policy's weights on the inputs idle on the hand "
             "held at zero (`--hold-new-inputs`, the default since it was added) or trained (free; every row "
             "before it; n/a for scratch's fresh policy). `judged on`: where a round's policy must reach q, the "
             "robot alpha itself or the training batch's robots drawn ahead of it (every row before "
             "`--gate-robots`). `r`: the sample range a run starts with, per parameter (`--sample-range`; n/a for "
             "the methods that start at the goal). `restore`: after how many batches without a success a collapsed "
             "policy is put back (`--collapse-patience`; off for every row before it). `robots`: the version of the "
             "evolving robots a run trained on (models/morph.py `MORPH_VERSION`; v1: contacts switched off at 1 mm, "
             "v2: they fade from 3 mm; v3: no air, whose drag diverged on a finger carrying the stock finger's inertia; v4: the synchronised joints' limits soften to the stock gripper's as they open). `std`: the factor on the carried policy's exploration std at the start "
             "(`--exploration-scale`; 1, the expert's own, for every row before it; n/a for scratch). `alpha reached`: the robot a run ended on, the mean of its D "
             "parameters (and their range where they differ). `path batches`: the mean success of the batches on the path (`bench_evolution.path_success`), "
             "and their number.", "",
             "| target | method | jacobian | preset | metric | step | gate | judged on | r | new inputs | restore | robots | std | seed | cap | "
             "status | steps | wall (min) | rounds | alpha reached | path batches | success alpha=1 | success stock | overhead |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    if not rows:
        lines.append("| (none yet) | | | | | | | | | | | | | | | | | | | | | | | |")
    for r in rows:
        designs = [d + (f" from round {n}" if n else "") for d, n in _jacobian_designs(r) if [d, n] != ["random", 0]]
        how = ", ".join(d for d in ["mean" if _jacobian_actions(r) == "mean" else ""] + designs if d)
        jacobian = (r["jacobian"] or "") + (f" ({how})" if how and r["method"] == "deps" else "")
        lines.append(f"| {r['target']} | {r['method']} | {jacobian} | {r['preset']} | {r['step_metric']} | "
                     f"{_step_cell(r)} | "
                     f"{r.get('gate') or 'sampled'} | {_gate_robots(r)} | {_range_cell(r)} | {_new_inputs(r)} | "
                     f"{_restore_cell(r)} | {_robots_cell(r)} | "
                     f"{_std_cell(r)} | "
                     f"{r['seed']} | {r['max_steps']:,}"
                     f"{' (continued)' if r.get('continues') else ''} | {r['status']} | {r['steps']:,} | "
                     f"{r['wall_s'] / 60:.1f} | {r['rounds']} | {_alpha_cell(row_folder(r))} | {_path_success_cell(row_folder(r))} | "
                     f"{r['success_target']} | {r['success_stock']} | {r['overhead_fraction']} |")
    lines += ["", "Commands: each row's `command` in evolution.json. A row marked continued resumed the same cell's "
              "run capped under a smaller cap (its `continues`), so its steps and wall time include that run's."]
    (RESULTS / "evolution.md").write_text("\n".join(lines) + "\n")


def in_progress() -> list[dict]:
    """Runs under ``evolution_runs/`` that have not finished, as their checkpoints stand."""
    import numpy as np

    from herd_robosuite.evolution.evolve import timing_fractions
    from herd_robosuite.learning.serialization import read_tensors

    out = []
    for checkpoint in sorted(RUNS.glob("*/evolution.safetensors")):
        _, meta = read_tensors(checkpoint, kind="evolution-checkpoint")
        st, cfg = meta["state"], meta["config"]
        if st["phase"] not in ("path", "goal"):
            continue
        alpha = np.asarray(st["alpha"])
        overhead, switch = timing_fractions(st["timings"], st["wall_s"], max(1, cfg["workers"] or 2))
        out.append({"run": checkpoint.parent.name, "method": cfg["method"], "target": cfg["target"],
                    "jacobian": cfg["jacobian"] if cfg["method"] == "deps" else None, "preset": cfg["preset"],
                    "gate": cfg.get("gate", "sampled"),
                    "step_metric": cfg["step_metric"], "seed": cfg["seed"], "phase": st["phase"],
                    "rounds": st["round"], "batches": st["batch"], "npg_updates": st["updates"], "steps": st["steps"],
                    "wall_s": round(st["wall_s"], 1), "distance": round(float(np.linalg.norm(1.0 - alpha)), 3),
                    "alpha_mean": round(float(alpha.mean()), 3), "alpha_min": round(float(alpha.min()), 3),
                    "alpha_max": round(float(alpha.max()), 3),
                    "overhead_fraction": round(overhead, 5), "switch_fraction": round(switch, 5),
                    "morph_versions": st.get("morph_versions", [[1, 0]])})
    return out


def latest_folders(holding: str) -> list[Path]:
    """The run folders that hold the file ``holding``, less those another folder continues under a
    larger cap (a continued folder is a prefix of its continuation)."""
    folders = [f for f in sorted(RUNS.iterdir()) if (f / holding).exists()]
    continued = {json.loads((f / CONTINUED).read_text())["continues"] for f in folders if (f / CONTINUED).exists()}
    return [f for f in folders if f.name not in continued]


def path_runs() -> dict[str, dict[str, Path]]:
    """target -> {label: run folder} of every run that has walked a path, each cell's latest folder only
    (a folder continued under a larger cap is a prefix of its continuation)."""
    runs: dict[str, dict[str, Path]] = {}
    for folder in latest_folders("path.csv"):
        with open(folder / "path.csv") as handle:
            rounds = sum(1 for _ in handle) - 1
        if rounds > 1:  # finetune and scratch have the goal as their one row
            target, label = folder.name.split("-", 1)
            runs.setdefault(target, {})[label] = folder
    return runs


# Where a deps run and its straight-line twin differ: the method, and the settings only a deps run uses.
DEPS_ONLY = ("method", "jacobian", "jacobian_samples", "direction_weight", "jacobian_actions")


def steps_within(path: list[dict], distance: float) -> int | None:
    """The steps a run had spent when it passed its first robot within ``distance`` of alpha = 1
    (``path``: its checkpoint's rounds), or None where it never came that close."""
    import numpy as np

    for row in path:
        if float(np.linalg.norm(1.0 - np.asarray(row["alpha"]))) <= distance + 1e-9:
            return row["steps"]
    return None


def linear_twin_key(config: dict, morph_versions: list, min_step: float | None = None,
                    exploration_scale: float | None = None) -> str:
    """What a deps run and its straight-line twin share: every path setting but the path search's,
    the restore's patience, the robots' versions given (:func:`against_linear` gives the first), and
    the step control and exploration scale they started with (None: the config's)."""
    from herd_robosuite.evolution.evolve import EvolveConfig

    shared = {k: config.get(k) for k in EvolveConfig.PATH_KEYS if k not in DEPS_ONLY}
    shared["collapse_patience"] = config.get("collapse_patience", 0)
    shared["min_step"] = min_step
    shared["exploration_scale"] = config.get("exploration_scale", 1.0) if exploration_scale is None else exploration_scale
    return json.dumps([shared, morph_versions], sort_keys=True)


def against_linear() -> list[dict]:
    """Each deps run beside the linear run of the same settings: the steps each had spent to pass a robot
    within the distance to alpha = 1 that both have reached (the nearer a run came, the later its
    steps; the issue's goal is deps <= 0.7x linear to success at the goal). Continued folders
    stand for the runs they continue. A run whose step control, Jacobian design, exploration scale or
    robots (``--accept-morph-change``) changed on a resume counts its rounds before the first change only,
    under the settings it started with."""
    import numpy as np

    from herd_robosuite.learning.serialization import read_tensors

    runs = {"deps": [], "linear": []}
    for folder in latest_folders("evolution.safetensors"):
        meta = read_tensors(folder / "evolution.safetensors", kind="evolution-checkpoint")[1]
        config, state = meta["config"], meta["state"]
        controls = state.get("min_steps") or [[None, 0]]
        scales = state.get("exploration_scales") or [[config.get("exploration_scale", 1.0), 0]]
        versions = state.get("morph_versions") or [[1, 0]]
        switches = [history[1][1] for history in (controls, scales, state.get("jacobian_designs") or [], versions)
                    if len(history) > 1]
        path = [r for r in state["path"] if not switches or r["round"] < min(switches)]
        if config["method"] in runs and len(path) > 1:
            key = linear_twin_key(config, versions[:1], controls[0][0], scales[0][0])
            runs[config["method"]].append((folder.name, key, path))

    def reached(path: list[dict]) -> float:
        return min(float(np.linalg.norm(1.0 - np.asarray(r["alpha"]))) for r in path)

    rows = []
    for deps_name, key, deps_path in runs["deps"]:
        for linear_name, linear_key, linear_path in runs["linear"]:
            if key != linear_key:
                continue
            distance = max(reached(deps_path), reached(linear_path))
            deps_steps, linear_steps = steps_within(deps_path, distance), steps_within(linear_path, distance)
            rows.append({"deps": deps_name, "linear": linear_name, "distance": round(distance, 3),
                         "deps_steps": deps_steps, "linear_steps": linear_steps,
                         "ratio": round(deps_steps / linear_steps, 3)})
    return rows


def plot_paths() -> list[Path]:
    """``evolution_paths_<target>.png``: mean alpha against steps for every run of :func:`path_runs`,
    with where its checkpoint stands now (x)."""
    import numpy as np

    from herd_robosuite.evolution.figures import plot_runs
    from herd_robosuite.learning.serialization import read_tensors

    written = []
    for target, runs in path_runs().items():
        ends = {}
        for label, folder in runs.items():
            state = read_tensors(folder / "evolution.safetensors", kind="evolution-checkpoint")[1]["state"]
            ends[label] = (state["steps"], float(np.mean(state["alpha"])))
        written.append(plot_runs({label: folder / "path.csv" for label, folder in runs.items()},
                                 RESULTS / f"evolution_paths_{target}.png", ends=ends,
                                 title=f"hand -> {target}: how far each run got (benchmarks/results/evolution.md)"))
    return written


def report() -> None:
    """Write the unfinished runs to ``evolution_in_progress.json``, each deps run against its linear twin
    (:func:`against_linear`) to ``evolution_against_linear.json``, both under the table in ``evolution.md``,
    and redraw the unfinished runs' figures (a killed run's are the last it drew)."""
    from herd_robosuite.evolution.evolve import draw_figures, render_run

    rows = in_progress()
    for r in rows:
        draw_figures(RUNS / r["run"])
        render_run(RUNS / r["run"])
    write_json(RESULTS / "evolution_in_progress.json", rows)
    finished = json.loads((RESULTS / "evolution.json").read_text()) if (RESULTS / "evolution.json").exists() else []
    write_tables(finished)
    figures = plot_paths()
    lines = ["", "How far each run got, mean alpha against steps (its last round, then dotted to where its "
             "checkpoint stands):", ""] + [f"![{f.stem}]({f.name})" for f in figures]
    lines += ["", "## In progress (resumable; the checkpoints are committed)", "",
             "| run | robots | rounds | NPG updates | steps | wall (min) | path batches | distance to alpha = 1 | "
             "alpha min / mean / max |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['run']} | {_robots_cell(r)} | {r['rounds']} | {r['npg_updates']} | {r['steps']:,} | {r['wall_s'] / 60:.1f} | "
                     f"{_path_success_cell(RUNS / r['run'])} | {r['distance']} | {r['alpha_min']} / {r['alpha_mean']} / {r['alpha_max']} |")
    pairs = against_linear()
    write_json(RESULTS / "evolution_against_linear.json", pairs)
    lines += ["", "## DEPS against the straight line, the same settings", "",
              "The steps each run had spent when it passed its first robot within the distance to alpha = 1 that "
              "both have reached (from their checkpoints' paths; `evolution_against_linear.json`). The goal is "
              "deps <= 0.7x linear to success on the target robot.", "",
              "| deps run | linear run | distance | deps steps | linear steps | deps / linear |",
              "|---|---|---|---|---|---|"]
    lines += [f"| {p['deps']} | {p['linear']} | {p['distance']} | {p['deps_steps']:,} | {p['linear_steps']:,} | "
              f"{p['ratio']} |" for p in pairs]
    with open(RESULTS / "evolution.md", "a") as handle:
        handle.write("\n".join(lines) + "\n")
    for r in rows + pairs:
        print(json.dumps(r))


def run_folder_name(config, cap: int, **earlier) -> str:
    """The run folder of ``config``'s cell under ``cap`` on today's robots. ``earlier``: :func:`cell_name`'s
    settings of an earlier form of the cell (``morph_version``, ``collapse_patience``, ``min_step``,
    ``jacobian_design``, ``exploration_scale``), in place of ``config``'s."""
    from herd_robosuite.models.morph import MORPH_VERSION

    settings = dict(held=config.hold_new_inputs, gate_robots=config.gate_robots, sample_range=config.sample_range,
                    collapse_patience=config.collapse_patience, morph_version=MORPH_VERSION,
                    exploration_scale=config.exploration_scale, jacobian_actions=config.jacobian_actions,
                    min_step=config.min_step, jacobian_design=config.jacobian_design)
    settings.update(earlier)
    return cell_name(config.target, config.method, config.jacobian if config.method == "deps" else None,
                     config.preset, config.seed, config.step_metric, config.gate, cap, **settings)


def earlier_forms(config, accept_morph_change: bool = False, continues: str | None = None) -> list:
    """The (uncapped folder name, collapse patience or None) of the earlier forms of ``config``'s cell that a
    new run may continue (:func:`continue_capped`'s ``before``), in the order they are tried: each version of
    the robots (older ones only with ``accept_morph_change``), with the restore and without it (continued
    only where the restore would not have acted). Only when a run to continue is named (``continues``):
    the cell with fixed steps, with random Jacobian draws or under that run's exploration scale."""
    from herd_robosuite.evolution.evolve import STARTS_AT_GOAL
    from herd_robosuite.models.morph import MORPH_VERSION

    restores = config.collapse_patience and config.method not in STARTS_AT_GOAL
    versions = [MORPH_VERSION] + (list(range(MORPH_VERSION - 1, 0, -1)) if accept_morph_change else [])
    before = []
    for version in versions:
        before.append((run_folder_name(config, DEFAULT_CAP, morph_version=version), None))
        if restores:
            before.append((run_folder_name(config, DEFAULT_CAP, morph_version=version, collapse_patience=0),
                           config.collapse_patience))
    if continues:
        own = (config.min_step, config.jacobian_design, config.exploration_scale)
        for form in itertools.product(dict.fromkeys([config.min_step, None]),
                                      dict.fromkeys([config.jacobian_design, "random"]),
                                      dict.fromkeys([config.exploration_scale, named_exploration_scale(continues)])):
            if form != own:
                min_step, design, scale = form
                before += [(run_folder_name(config, DEFAULT_CAP, morph_version=version, min_step=min_step,
                                            jacobian_design=design, exploration_scale=scale), None)
                           for version in versions]
    return before[1:]  # the first is the cell itself


def row_command(args: argparse.Namespace, config, continues: str | None) -> str:
    """The ``herd evolve`` command that reproduces a row: every path setting spelled out where defaults have
    changed over the table's life (a row must not change meaning when a default does)."""
    from herd_robosuite.evolution.evolve import STARTS_AT_GOAL

    method = config.method
    words = [f"herd evolve --target {config.target} --method {method} --preset {config.preset} --seed {config.seed}",
             f"--max-steps {args.max_steps} --workers {args.workers}"]
    if method == "deps":
        words.append(f"--jacobian {config.jacobian}")
    if args.step_metric:
        words.append(f"--step-metric {args.step_metric}")
    if args.gate:
        words.append(f"--gate {args.gate}")
    if args.free_inputs:
        words.append("--no-hold-new-inputs")
    if args.accept_morph_change and continues:
        words.append("--resume --accept-morph-change")
    if method not in STARTS_AT_GOAL:
        words.append(f"--gate-robots {config.gate_robots} --sample-range {config.sample_range:g} "
                     f"--collapse-patience {config.collapse_patience}")
    if config.exploration_scale != 1.0:
        words.append(f"--exploration-scale {config.exploration_scale:g}")
    if args.jacobian_actions:
        words.append(f"--jacobian-actions {args.jacobian_actions}")
    if args.min_step:
        words.append(f"--min-step {args.min_step:g}")
    if args.jacobian_design:
        words.append(f"--jacobian-design {args.jacobian_design}")
    if continues and not args.accept_morph_change:
        words.append("--resume")
    return " ".join(words)


SAME_CELL = ("method", "target", "seed", "preset", "jacobian", "step_metric", "gate", "max_steps")


def same_cell(a: dict, b: dict) -> bool:
    """Whether two rows are of the same cell under the same settings (a new row replaces such an old one).
    Settings that rows before them lack compare as they ran."""
    readings = (_gate_robots, _sample_range, _collapse_patience, _morph_version, _exploration_scale,
                _jacobian_actions, _min_steps, _jacobian_designs, _exploration_scales)
    return (all(a.get(k) == b.get(k) for k in SAME_CELL)
            and bool(a.get("hold_new_inputs")) == bool(b.get("hold_new_inputs"))
            and all(read(a) == read(b) for read in readings))


def build_parser() -> argparse.ArgumentParser:
    """The script's arguments (a row's ``bench`` field is a command line of them)."""
    from herd_robosuite.evolution.evolve import GATE_ROBOTS

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cell", action="append", help="TARGET:METHOD[:JACOBIAN] (repeatable)")
    parser.add_argument("--report", action="store_true",
                        help="only write the unfinished runs' state and each deps run against its linear twin "
                             "(evolution_in_progress.json, evolution_against_linear.json, evolution.md)")
    parser.add_argument("--preset", default="default")
    parser.add_argument("--step-metric", default=None, choices=("l2", "linf"))
    parser.add_argument("--gate", default=None, choices=("sampled", "mean"),
                        help="what passes the thresholds (herd evolve --gate; default: the preset's, sampled)")
    parser.add_argument("--seed", type=int, action="append", help="seeds (repeatable; default 0)")
    parser.add_argument("--max-steps", type=int, default=600_000)
    parser.add_argument("--gate-robots", default=None, choices=GATE_ROBOTS,
                        help="where a round's policy is judged (herd evolve --gate-robots; default alpha); "
                             "neighbourhood resumes the runs before the option, in their folders")
    parser.add_argument("--sample-range", type=float, default=None,
                        help="how far ahead robots are drawn at the start, per parameter (herd evolve --sample-range; "
                             "default 0.03); 0.1 resumes the runs before the option, in their folders")
    parser.add_argument("--free-inputs", action="store_true",
                        help="train the carried policy's weights on the inputs idle on the hand too (herd evolve "
                             "--no-hold-new-inputs), as the runs before hold_new_inputs did; their folders")
    parser.add_argument("--collapse-patience", type=int, default=None,
                        help="batches without a success after which a collapsed policy is put back (herd evolve "
                             "--collapse-patience; default 3); 0 resumes the runs before the option, in their folders")
    parser.add_argument("--exploration-scale", type=float, default=None,
                        help="factor on the carried policy's exploration std at the start (herd evolve "
                             "--exploration-scale; default 1, the expert's own)")
    parser.add_argument("--jacobian-actions", choices=("sampled", "mean"),
                        help="the actions of a deps run's Jacobian episodes (herd evolve --jacobian-actions; "
                             "default: the gate's)")
    parser.add_argument("--jacobian-design", choices=("random", "coordinate"),
                        help="a deps run's Jacobian robots (herd evolve --jacobian-design; default random); with "
                             "--continues, a run of the same cell with random draws goes on from where it stands")
    parser.add_argument("--min-step", type=float, default=None,
                        help="the step control's smallest step (herd evolve --min-step; default: off, fixed steps); "
                             "with --continues, a run of the same cell without it goes on from where it stands")
    parser.add_argument("--accept-morph-change", action="store_true",
                        help="continue a cell's capped run made on an older version of the robots (herd evolve "
                             "--accept-morph-change) where the cell has none on today's")
    parser.add_argument("--continues", metavar="FOLDER",
                        help="which of the cell's capped runs a new run continues (default: the largest cap)")
    parser.add_argument("--workers", type=int, default=2)
    return parser


def cell_config(args: argparse.Namespace, target: str, method: str, jacobian: str | None, seed: int):
    """The ``herd evolve`` settings of one cell and seed under the script's arguments (the run folder is set
    later, from them)."""
    from herd_robosuite.evolution.evolve import config_from_preset

    return config_from_preset(args.preset, target=target, method=method, seed=seed, jacobian=jacobian,
                              step_metric=args.step_metric, gate=args.gate, max_steps=args.max_steps,
                              hold_new_inputs=False if args.free_inputs else None, gate_robots=args.gate_robots,
                              sample_range=args.sample_range, collapse_patience=args.collapse_patience,
                              exploration_scale=args.exploration_scale, jacobian_actions=args.jacobian_actions,
                              min_step=args.min_step, jacobian_design=args.jacobian_design,
                              accept_morph_change=args.accept_morph_change, workers=args.workers, progress=True,
                              run_dir="unused")


def main() -> int:
    from herd_robosuite.evolution.evolve import evolve, render_run

    parser = build_parser()
    args = parser.parse_args()
    if args.report:
        report()
        return 0
    if not args.cell:
        parser.error("give at least one --cell, or --report")
    existing = json.loads((RESULTS / "evolution.json").read_text()) if (RESULTS / "evolution.json").exists() else []
    for text in args.cell:
        target, method, jacobian = parse_cell(text)
        for seed in args.seed or [0]:
            config = cell_config(args, target, method, jacobian, seed)
            run_dir = RUNS / run_folder_name(config, args.max_steps)
            before = earlier_forms(config, accept_morph_change=args.accept_morph_change, continues=args.continues)
            continue_capped(run_dir, run_folder_name(config, DEFAULT_CAP), args.max_steps, before,
                            source=args.continues)
            continues = (json.loads((run_dir / CONTINUED).read_text())["continues"]
                         if (run_dir / CONTINUED).exists() else None)
            config.run_dir, config.resume = str(run_dir), (run_dir / "evolution.safetensors").exists()
            how = f"continuing {continues}" if continues else "resuming" if config.resume else "new"
            print(f"== {run_dir.name} ({how})", flush=True)
            result = evolve(config)
            render_run(run_dir)
            row = {key: result.get(key) for key in ROW_KEYS}
            row.update(max_steps=args.max_steps, continues=continues, command=row_command(args, config, continues),
                       bench="python benchmarks/bench_evolution.py " + " ".join(shlex.quote(a) for a in sys.argv[1:]))
            existing = [r for r in existing if not same_cell(r, row)] + [row]
            write_tables(existing)
            print(json.dumps(row), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
