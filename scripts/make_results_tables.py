"""Write docs/results.md, the project's measured figures, from the committed data.

Why this exists: the figures used to be typed into the README by hand, and a typed
number drifts from the data it came from. This script reads only what the benchmark
scripts committed under ``benchmarks/results/`` (their JSON, and the CSV and JSON in
each evolution run folder) and formats it. No figure on the page is typed here; each
table names the command that produced its data and links the raw file.

    python scripts/make_results_tables.py            # (re)write docs/results.md
    python scripts/make_results_tables.py --check    # exit 1 if docs/results.md is stale

Only the standard library is used, so the check runs anywhere, without the package.
"""
import argparse
import csv
import json
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = "benchmarks/results"  # relative to the repository root
PAGE = "docs/results.md"  # relative to the repository root
TARGETS = ("sawyer", "jaco")
METHODS = ("deps", "linear", "finetune", "scratch")
# `herd evolve --goal-success`'s default: a cell whose run reaches this success on the
# alpha = 1 robot is represented by its cheapest such run (the rule of evolution.md).
GOAL_SUCCESS = 0.8


# ---------------------------------------------------------------- helpers


def load(root: Path, name: str):
    """The JSON file ``benchmarks/results/<name>``."""
    return json.loads((root / RESULTS / name).read_text())


def link(name: str) -> str:
    """A link from docs/ to the raw file ``benchmarks/results/<name>``."""
    return f"[`{RESULTS}/{name}`](../{RESULTS}/{name})"


def table(header: list, rows: list) -> list:
    """Markdown table lines."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join("" if c is None else str(c) for c in row) + " |" for row in rows]
    return lines


def section(title: str, intro: str, command: str, sources: list, body: list) -> list:
    """One table's section: what it is, the command that wrote its data, the raw files, the table."""
    lines = [f"## {title}", ""]
    if intro:
        lines += [intro, ""]
    if command:
        lines += [f"Command: `{command}`", ""]
    lines += ["Data: " + ", ".join(link(s) for s in sources), ""]
    return lines + body + [""]


def thousands(n) -> str:
    return f"{n:,}"


def minutes(seconds) -> str:
    return f"{seconds / 60:.1f}"


def small(x) -> str:
    """A figure that may be tiny (a residual): two significant digits."""
    return f"{x:.2g}"


def yes_no(flag) -> str:
    return "yes" if flag else "no"


def versions(morph_versions) -> str:
    """``[[2, 0], [3, 241]]`` -> ``v2, v3 from round 241``."""
    return ", ".join(f"v{v}" + (f" from round {r}" if r else "") for v, r in (morph_versions or [[1, 0]]))


def alpha_cell(alpha: list) -> str:
    """The mean of alpha, and its range where the parameters differ."""
    low, high, mean = min(alpha), max(alpha), sum(alpha) / len(alpha)
    return f"{mean:.3f}" if high - low < 5e-4 else f"{mean:.3f} ({low:.3f}-{high:.3f})"


# ---------------------------------------------------------------- evolution


def run_folders(root: Path) -> dict:
    """(target, method, steps, wall_s) -> folder, for each run folder whose evolution.json is its own
    (a folder continued from another starts as a copy of the other's file)."""
    found = {}
    for path in sorted((root / RESULTS / "evolution_runs").glob("*/evolution.json")):
        run = json.loads(path.read_text())
        if Path(run.get("run_dir", "")).name == path.parent.name:
            found[(run["target"], run["method"], run["steps"], run["wall_s"])] = path.parent
    return found


def path_batches(folder: Path) -> str:
    """The mean success of a run's batches on the path (its progress.csv), and their number."""
    progress = folder / "progress.csv"
    if not progress.exists():
        return ""
    with open(progress, newline="") as handle:
        rates = [float(r["success_rate"]) for r in csv.DictReader(handle) if r["phase"] == "path" and r["success_rate"]]
    return f"{sum(rates) / len(rates):.2f} ({len(rates)})" if rates else ""


def cell_row(rows: list, target: str, method: str):
    """The finished run that stands for a (target, method) cell: the cheapest that reached the goal
    success on the alpha = 1 robot, else the one on the newest robots that spent the most steps."""
    mine = [r for r in rows if (r["target"], r["method"], r["seed"]) == (target, method, 0)]
    if not mine:
        return None
    reached = [r for r in mine if (r["success_target"] or 0) >= GOAL_SUCCESS]
    if reached:
        return min(reached, key=lambda r: r["steps"])
    return max(mine, key=lambda r: ((r.get("morph_versions") or [[1, 0]])[-1][0], r["steps"]))


def evolution_cells_table(root: Path) -> list:
    rows = load(root, "evolution.json")
    folders = run_folders(root)
    body, commands = [], []
    for target in TARGETS:
        for method in METHODS:
            r = cell_row(rows, target, method)
            if r is None:
                body.append([target, method, "not finished"] + [""] * 10)
                continue
            folder = folders.get((r["target"], r["method"], r["steps"], r["wall_s"]))
            run = json.loads((folder / "evolution.json").read_text()) if folder else {}
            body.append([target, method, r["preset"], versions(r.get("morph_versions")), thousands(r["max_steps"]),
                         r["status"], thousands(r["steps"]), minutes(r["wall_s"]), r["rounds"],
                         alpha_cell(run["alpha_final"]) if run.get("alpha_final") else "",
                         path_batches(folder) if folder else "", r["success_target"], r["success_stock"]])
            commands.append(f"- {target} {method}: `{r.get('bench') or r['command']}`"
                            + (f" (run folder `{folder.name}`)" if folder else ""))
    intro = ("One finished run per (target, method) at seed 0: the cheapest that reached success "
             f"{GOAL_SUCCESS:g} on the alpha = 1 robot, else the one on the newest robots that spent the most "
             "steps. `alpha reached`: the mean of the robot's parameters where the run ended (their range where "
             "they differ). `path batches`: the mean success of the batches on the path, and their number. "
             "`success stock`: the same policy on robosuite's stock robot. Every finished run, with all its "
             f"settings, is in {link('evolution.md')}; why the runs stop where they do is in "
             "[design.md](design.md#evolution-carrying-the-expert-from-the-hand-to-the-robot-herd-evolve).")
    header = ["target", "method", "preset", "robots", "cap", "status", "steps", "wall (min)", "rounds",
              "alpha reached", "path batches", "success alpha = 1", "success stock"]
    return section("Evolution: the eight cells", intro, "python benchmarks/bench_evolution.py --cell TARGET:METHOD ...",
                   ["evolution.json", "evolution_runs/"], table(header, body) + ["", "Commands:", ""] + commands)


def evolution_against_linear_table(root: Path) -> list:
    pairs = load(root, "evolution_against_linear.json")
    body = [[p["deps"].split("-", 1)[0], f"`{p['deps']}`", f"`{p['linear']}`", p["distance"],
             thousands(p["deps_steps"]), thousands(p["linear_steps"]), p["ratio"]] for p in pairs]
    intro = ("Steps each run had spent when it first passed a robot within the distance to alpha = 1 that both "
             "runs of a pair (the same settings) have reached, read from their checkpoints' paths.")
    return section("Evolution: DEPS against the straight line", intro, "python benchmarks/bench_evolution.py --report",
                   ["evolution_against_linear.json"],
                   table(["target", "deps run", "linear run", "distance", "deps steps", "linear steps", "deps / linear"],
                         body))


def evolution_in_progress_table(root: Path) -> list:
    runs = load(root, "evolution_in_progress.json")
    body = [[f"`{r['run']}`", versions(r.get("morph_versions")), r["rounds"], r["npg_updates"], thousands(r["steps"]),
             minutes(r["wall_s"]), r["distance"], f"{r['alpha_min']} / {r['alpha_mean']} / {r['alpha_max']}"]
            for r in runs]
    intro = "Unfinished runs as their committed checkpoints stand; each resumes with the command that started it."
    return section("Evolution: runs in progress", intro, "python benchmarks/bench_evolution.py --report",
                   ["evolution_in_progress.json"],
                   table(["run", "robots", "rounds", "NPG updates", "steps", "wall (min)", "distance to alpha = 1",
                          "alpha min / mean / max"], body))


# ---------------------------------------------------------------- the expert and continuity


def expert_table(root: Path) -> list:
    files = sorted((root / RESULTS).glob("expert_*.json"))
    body, commands, plots = [], [], []
    for path in files:
        data = json.loads(path.read_text())
        for key, label in (("expert", "reverse curriculum (the shipped expert)"), ("scratch", "from scratch")):
            evaluation = data[key]
            body.append([data["scene"], evaluation["target"], label, data["iterations"][key],
                         thousands(data["env_steps"][key]), data["best_iteration_success"][key], evaluation["success"],
                         evaluation["episodes"], evaluation["length_mean"]])
        scratch_run = Path(data["scratch"]["policy"]).parent
        commands.append(f"- `python benchmarks/bench_expert.py --scene {data['scene']} --target "
                        f"{data['expert']['target']} --scratch {scratch_run.as_posix()}` → {link(path.name)}")
        if data.get("plot"):
            plots.append(f"[{Path(data['plot']).stem}](../{RESULTS}/{Path(data['plot']).name})")
    intro = ("The alpha = 0 robot of the target (the Adroit hand on its frozen arm), trained with the reverse "
             "curriculum along the demonstration and from scratch; evaluation: deterministic episodes from the "
             "demonstration's first frame. Learning curves: " + ", ".join(plots) + ". Commands:\n\n"
             + "\n".join(commands))
    return section("The expert on the hand: reverse curriculum against scratch", intro, None,
                   [f.name for f in files],
                   table(["scene", "target", "training", "NPG iterations", "env steps", "best iteration's success",
                          "evaluation success", "episodes", "mean episode length"], body))


SENSITIVITY_ORDER = ("before", "after", "after-jaco-fix", "after-larger")


def _sensitivity_files(root: Path) -> list:
    files = sorted((root / RESULTS / "sensitivity").glob("*.json"))
    data = [(f, json.loads(f.read_text())) for f in files]

    def order(item):
        d = item[1]
        label = d["label"]
        return (TARGETS.index(d["target"]) if d["target"] in TARGETS else len(TARGETS),
                SENSITIVITY_ORDER.index(label) if label in SENSITIVITY_ORDER else len(SENSITIVITY_ORDER), label)

    return sorted(data, key=order)


def _sensitivity_command(d: dict) -> str:
    command = (f"python benchmarks/bench_sensitivity.py --target {d['target']} --label {d['label']} "
               f"--levels {','.join(f'{v:g}' for v in d['levels'])} --groups {','.join(g for g in d['groups'] if g != 'base')}")
    if "base" in d:
        command += f" --base {d['base']:g} --episodes {d['episodes']} --policy {d['policy']}"
        if not d.get("deterministic", True):
            command += " --stochastic"
    return command


def sensitivity_table(root: Path) -> list:
    files = [(f, d) for f, d in _sensitivity_files(root) if "base" not in d]
    columns = [(d, level) for _, d in files for level in d["levels"]]
    groups = []
    for _, d in files:
        groups += [g for g in d["groups"] if g not in groups]
    body = []
    for group in groups:
        row = [group]
        for d, level in columns:
            cell = d["cells"].get(f"{group}@{level:g}") or d["cells"].get(f"{group}@{level}")
            row.append("—" if cell is None else f"{cell['success']:.2f}")
        body.append(row)
    header = ["group"] + [f"{d['target']} {d['label']}, {level:g}" for d, level in columns]
    episodes = sorted({d["episodes"] for _, d in files})
    intro = ("Success of the shipped experts (no retraining) with one parameter group at the level and the rest at "
             f"0; {', '.join(map(str, episodes))} deterministic episodes from frame 0 per cell (identical from one "
             "start, so each cell is all or nothing). The labels name the code each file was measured on "
             "([design.md](design.md#continuity-along-α-the-expert-on-robots-near-the-hand-and-on-the-stock-robot) "
             "says which). Commands, one per file:")
    commands = [f"- `{_sensitivity_command(d)}` → {link('sensitivity/' + f.name)}" for f, d in files]
    return section("Sensitivity of the experts near the hand", intro + "\n\n" + "\n".join(commands), None,
                   ["sensitivity/"],
                   table(header, body))


def sensitivity_based_table(root: Path) -> list:
    """Sensitivity files measured around a robot other than the hand (``--base``)."""
    lines = []
    for f, d in _sensitivity_files(root):
        if "base" not in d:
            continue
        kind = "deterministic" if d.get("deterministic", True) else "sampled"
        body = [[c["group"], f"{c['level']:g}", f"{c['success']:.3f}", f"{c['return_mean']:.2f}",
                 f"{c['length_mean']:.1f}"] for c in d["cells"].values()]
        intro = (f"Policy `{d['policy']}` at alpha {d['base']:g} for every parameter (`base`), then one group at a "
                 f"level, the rest at the base; {d['episodes']} {kind} episodes from frame 0 per cell.")
        lines += section(f"Sensitivity around alpha {d['base']:g} ({d['label']})", intro, _sensitivity_command(d),
                         ["sensitivity/" + f.name],
                         table(["group", "level", "success", "mean return", "mean length"], body))
    return lines


def continuity_table(root: Path) -> list:
    data = load(root, "continuity.json")
    body = []
    for target, t in data["targets"].items():
        for frame, palm in t["palm"].items():
            alphas = palm["alphas"]
            body.append([target, frame.replace("frame_", ""), f"{alphas[0]:g}-{alphas[-1]:g} ({len(alphas)} values)",
                         small(palm["max_mm"]), small(palm["max_deg"])])
    stock = [[target, t["stock_vs_alpha1"]["steps"], f"{t['stock_vs_alpha1']['eef_max_mm']:.2f}",
              f"{t['stock_vs_alpha1']['eef_final_mm']:.2f}", small(t["stock_vs_alpha1"]["sync_joint_max_diff"])]
             for target, t in data["targets"].items()]
    intro = (f"Scene `{data['scene']}`. Palm: how far `reset_to_state` puts the palm from where the state mapping "
             "says, over the alphas. Stock against alpha = 1: robosuite's stock robot and the alpha = 1 robot from the "
             "same start under the same random actions.")
    return section("Continuity along alpha: palm placement, stock robot against alpha = 1", intro, data["command"],
                   ["continuity.json"],
                   table(["target", "frame", "alpha", "palm off, max (mm)", "palm turned, max (deg)"], body) + [""]
                   + table(["target", "steps", "end effectors apart, max (mm)", "at the end (mm)",
                            "synchronised joints apart, max"], stock))


def stock_adapter_table(root: Path) -> list:
    name = "stock_adapter_alpha1_policy.json"
    data = load(root, name)
    body = [[r["robot"], r["start_frame"], r["success"], r["return_mean"], r["length_mean"], r["episodes"],
             f"`{r['command']}`"] for r in data["runs"]]
    intro = f"Policy: {data['policy']}. Trained with: {data['trained_with']}."
    return section("A policy trained on the alpha = 1 robot, on it and on the stock Sawyer", intro,
                   None, [name],
                   table(["robot", "start frame", "success", "mean return", "mean length", "episodes", "command"], body))


def start_geometry_table(root: Path) -> list:
    name = "start_geometry.json"
    data = load(root, name)
    body = []
    for r in data["rows"]:
        above = [100 * (z - r["object_top_z"]) for z in r["tips_z"].values()]
        body.append([r["target"], f"{r['alpha']:g}", r["frame"], ", ".join(f"{v:g}" for v in r["approach"]),
                     r["jaw_axis_from_vertical_deg"], f"{100 * r['object_extent_along_jaws']:.1f}",
                     f"{min(above):.1f} to {max(above):.1f}", r["goal_angle_deg"]])
    intro = (f"Scene `{data['scene']}`: the gripper's grasp frame at the episode's start (world frame; an approach "
             "along minus z points straight down), the object's extent along the jaw axis, and how far the tips "
             "start above the object's top.")
    return section("Where the gripper starts", intro, "python benchmarks/bench_start_geometry.py", [name],
                   table(["target", "alpha", "frame", "approach", "jaws from vertical (deg)",
                          "object along the jaws (cm)", "tips above the object (cm)", "goal angle (deg)"], body))


# ---------------------------------------------------------------- the evolving robots


def models_table(root: Path) -> list:
    name = "bench_models_full.json"
    d = load(root, name)
    body = [["full rebuild / stock `make('Lift', robots='Sawyer')`", f"{d['rebuild_vs_stock_make']:.2f}×",
             f"{d['rebuild_s']:.3f} s against {d['stock_make_s']:.3f} s"],
            ["in-place alpha update, median", f"{d['inplace_update_ms']:.2f} ms", ""]]
    for target in TARGETS:
        body.append([f"`env.step` herd / stock, {target}", f"{d[f'step_ratio_{target}']:.3f}×",
                     f"{d[f'steps_per_s_herd_{target}']:.1f} against {d[f'steps_per_s_stock_{target}']:.1f} steps/s"])
    body.append(["stability sweep failures", d["stability_sweep_failures"], "the next table"])
    intro = ("The last full run of the model benchmark (`herd bench models --json` prints the same figures; "
             "`env.step` in Lift under OSC_POSE, interleaved chunks). Timings depend on the machine's load: "
             "[design.md](design.md#the-evolving-robot) gives the earlier runs, the robot's alpha and the robots' "
             "version.")
    return section("The evolving robots: build, update and step cost", intro,
                   "python benchmarks/bench_models.py > benchmarks/results/bench_models_full.json", [name],
                   table(["figure", "measured", "detail"], body))


def _failure_summary(failures: list, target: str) -> list:
    mine = [f for f in failures if f["target"] == target]
    diverged = [f for f in mine if "mjWARN" in f["why"]]
    depths = [float(f["why"].split()[1]) for f in mine if f["why"].startswith("penetration")]
    distal = [f for f in mine if "distal_collision" in f["why"]]
    return [len(mine), len(diverged), len(depths),
            f"{min(depths):.1f}-{max(depths):.1f}" if depths else "", len(distal)]


def stability_table(root: Path) -> list:
    body = []
    for name in ("stability_sweep.json", "bench_models_full.json"):
        d = load(root, name)
        version = f"v{d['morph_version']}" if "morph_version" in d else "not recorded"
        for target in TARGETS:
            body.append([link(name), version, target] + _failure_summary(d["stability_failures"], target))
    intro = ("A grid per parameter group and random alphas, random-action steps on each robot. A failure is NaN, "
             "a MuJoCo warning, or a hand contact with the world deeper than the sweep's limit other than a fading "
             "one ([design.md](design.md#the-evolving-robot) gives the sweep's size and limit); each file lists "
             "every failure.")
    return section("The evolving robots: stability sweep", intro, "python benchmarks/bench_models.py --stability-only",
                   ["stability_sweep.json", "bench_models_full.json"],
                   table(["file", "robots", "target", "failures", "diverged (mjWARN)", "penetrations", "depth (mm)",
                          "by distal collision boxes"], body))


def profile_step_table(root: Path) -> list:
    body, ablation = [], []
    for target in TARGETS:
        d = load(root, f"profile_step_{target}.json")
        herd, stock = d["herd"], d["stock"]
        budget = next(k for k in d if k.startswith("physics_budget_for_"))
        body.append([target, f"{d['alpha']:g}", herd["nv"], stock["nv"],
                     f"{herd['step_ms']:.2f} = {herd['physics_ms']:.2f} + {herd['rest_ms']:.2f}",
                     f"{stock['step_ms']:.2f} = {stock['physics_ms']:.2f} + {stock['rest_ms']:.2f}",
                     f"{d['step_ratio']:.3f}", f"{d['ratio_if_rest_equal']:.3f}",
                     f"{d[budget]:.2f} (for {budget.removeprefix('physics_budget_for_').removesuffix('_ms')}×)"])
        ablation.append([target] + [d["ablation"]["mj_step_us"][k] for k in d["ablation"]["mj_step_us"]])
    keys = list(load(root, "profile_step_sawyer.json")["ablation"]["mj_step_us"])
    intro = "One step split into MuJoCo physics and the rest (ms), then `mj_step` alone with parts of the hand switched off (µs)."
    return section("The evolving robots: where a step's time goes", intro,
                   "python benchmarks/profile_step.py --target TARGET --ablate > benchmarks/results/profile_step_TARGET.json",
                   [f"profile_step_{t}.json" for t in TARGETS],
                   table(["target", "alpha", "dofs herd", "dofs stock", "herd step = physics + rest (ms)",
                          "stock step (ms)", "ratio", "ratio if the rest cost stock's", "physics budget (ms)"], body)
                   + [""] + table(["target"] + [f"`mj_step` {k.replace('_', ' ')} (µs)" for k in keys], ablation))


# ---------------------------------------------------------------- demonstrations


def _replay(r: dict) -> str:
    return f"{'success' if r['success'] else 'fails'} ({r['success_steps']})"


def mirror_table(root: Path) -> list:
    name = "mirror.json"
    d = load(root, name)
    body = [[r["scene"], r["fit_mm"]["original"], r["fit_mm"]["mirror"], r["fit_goal_mm"], _replay(r["replay"]["original"]),
             _replay(r["replay"]["mirror"]), r["quality"]] for r in d["rows"]]
    intro = ("Each shipped demonstration against its exact mirror image as a left-hand recording: the mean keypoint "
             "fit of the retargeting, and the open-loop replay on the hand (steps at the goal).")
    return section("Left hands: mirrored demonstrations", intro, d["command"], [name],
                   table(["demonstration", "fit, original (mm)", "fit, mirror (mm)", "fit goal (mm)",
                          "replay, original", "replay, mirror", "quality"], body))


def proportions_table(root: Path) -> list:
    name = "proportions.json"
    d = load(root, name)
    hands, scenes = [], []
    for r in d["rows"]:
        hands += [r["hand"]] if r["hand"] not in hands else []
        scenes += [r["scene"]] if r["scene"] not in scenes else []
    by = {(r["scene"], r["hand"]): r for r in d["rows"]}

    def outcome(fit: dict, original: dict) -> str:
        if fit["replay"]["success"]:
            return f"{fit['fit_mm']} mm success"
        newly = original["replay"]["success"]  # bold: a replay that succeeds on the original hand and fails here
        return f"{fit['fit_mm']} mm {'**fails**' if newly else 'fails'}"

    body = []
    for scene in scenes:
        original = next(by[(scene, h)]["original"] for h in hands if (scene, h) in by)
        row = [scene, f"{original['fit_mm']} mm, {'success' if original['replay']['success'] else 'fails'}"]
        for hand in hands:
            r = by.get((scene, hand))
            row.append("" if r is None else f"{outcome(r['fitted'], original)} / {outcome(r['calibrated'], original)}")
        body.append(row)
    worst = max(r["calibrated"]["penetration_cm3"]["worst_frame"] for r in d["rows"])
    scales = "; ".join(f"`{h}` " + ", ".join(f"{k} {v:g}" for k, v in next(r for r in d["rows"] if r["hand"] == h)
                                              ["proportions"].items()) for h in hands)
    intro = (f"Each demonstration rewritten with a hand of other proportions (bones scaled from the wrist out: {scales}), "
             "retargeted as it is (`fitted`) and with `herd retarget --calibrate-bones` (`calibrated`): mean keypoint "
             "fit and the replay on the hand (**fails**: a replay that succeeds on the original hand). Worst-frame "
             f"penetration of the calibrated fits: {worst} cm³.")
    return section("Hands of other proportions", intro, d["command"], [name],
                   table(["demonstration", "original: fit, replay"]
                         + [f"{h.replace('_', ' ')}: fitted / calibrated" for h in hands], body))


def side_approach_table(root: Path) -> list:
    name = "side_approach.json"
    d = load(root, name)
    fits = [[mount.replace("_", " "), f["ik_keypoint_fit_mm"], f["ik_penetration_max_cm3"], f["quality"],
             "; ".join(f.get("quality_problems", []))] for mount, f in d["fit"].items()]
    placement = [[p["target"], f"{p['alpha']:g}", yes_no(p["accepted"]), p.get("palm_err_mm", ""),
                  p.get("palm_err_deg", ""), p.get("error", "")] for p in d["placement_free_mount"]]
    fixture = d["fixture"]
    intro = (f"The side-grasp fixture `{fixture['scene']}` ({fixture['frames']} frames; it tips the object by "
             f"{fixture['object_turn_deg']}° rather than lifting it). Retargeted with the robots' fixed mount and with "
             "`--fit-mount`; then `HerdDexYCB` places the free-mount states on each robot.")
    return section("Side approaches", intro, d["command"], [name],
                   table(["mount", "keypoint fit (mm)", "penetration, worst frame (cm³)", "quality", "problems"], fits)
                   + [""] + table(["target", "alpha", "placed", "palm error (mm)", "palm error (deg)", "why not"],
                                  placement))


# ---------------------------------------------------------------- reach and following


def reach_table(root: Path) -> list:
    name = "reach_results.json"
    d = load(root, name)["table_i"]
    body = []
    for robot, data in d.items():
        for s in data["seeds"]:
            t = s["training"]
            body.append([robot, t["seed"], s["steps_all_stages"], s["stages"], s["mean_target_error_cm"],
                         s["median_target_error_cm"], s["goals_inside_obstacle"], s["mean_target_error_inside_obstacle_cm"],
                         s["mean_min_clearance_cm"], s["episodes_penetrating_obstacle"], t["random_action_steps_per_s"],
                         t["training_steps_per_s"], minutes(s["wall_time_all_stages_s"])])
        body.append([f"**{robot} mean of {len(data['seeds'])} seeds**", "", "", "", f"**{data['mean_target_error_cm']}**",
                     "", "", "", f"**{data['mean_min_clearance_cm']}**", "", "", "", ""])
    goals = sorted({s["goals"] for data in d.values() for s in data["seeds"]})
    intro = (f"PPO, {', '.join(map(str, goals))} random goals (goals inside the obstacle included), deterministic actions, contacts off so that "
             "penetrations show; clearance: link surfaces to the obstacle centre. Steps and wall time count every "
             "training stage behind the policy.")
    return section("Reach with an obstacle: Table I", intro, "python benchmarks/bench_reach.py", [name, "reach_table.md"],
                   table(["robot", "seed", "steps", "stages", "mean target error (cm)", "median (cm)",
                          "goals inside obstacle", "error on those (cm)", "mean min clearance (cm)",
                          "episodes penetrating", "steps/s random", "steps/s training", "wall time (min)"], body))


def reach_following_table(root: Path) -> list:
    name = "reach_results.json"
    d = load(root, name)["following"]
    body = []
    for robot, modes in d.items():
        for mode, r in modes.items():
            v = r["validation"]
            body.append([robot, mode, r["frames"], r["mean_tracking_error_cm"], r["max_tracking_error_cm"],
                         r["min_clearance_cm"], yes_no(r["obstacle_penetrated"]), r["shield_interventions"],
                         v["mean_tracking_error_cm"], f"{v['paths_penetrating_obstacle']} of {v['paths']}",
                         r["steps"], minutes(r["training"]["wall_time_s"])])
    intro = ("The arc policies (`ROBOT_ppo_arc_seed0`) following the Vicon wrist marker (`Daphnee:WRIST`), through "
             "the obstacle shield and alone; validation on synthetic arcs.")
    return section("Following the Vicon wrist: the arc policies", intro, "python benchmarks/bench_reach.py", [name],
                   table(["robot", "shield", "frames", "mean error (cm)", "max (cm)", "min clearance (cm)",
                          "penetrated", "shield interventions", "validation error (cm)", "validation paths penetrating",
                          "arc-stage steps", "arc-stage wall time (min)"], body))


def reach_throughput_table(root: Path) -> list:
    name = "reach_results.json"
    d = load(root, name)["throughput"]
    return section("Reach environments: throughput", "", "python benchmarks/bench_reach.py", [name],
                   table(["environment", "steps/s"], [[k, v] for k, v in d.items()]))


FOLLOW_SOURCES = (("residual0", "shipped"), ("residual", "the residual before"), ("arc", "the arc policies"))


def _follow_rows(root: Path) -> dict:
    """(policy label, robot) -> {(recording, paths, shield): row} from benchmarks/results/follow/*.json."""
    found = {}
    for path in sorted((root / RESULTS / "follow").glob("*.json")):
        data = json.loads(path.read_text())
        label = data["label"].split("-")[0]
        for r in data["rows"]:
            found.setdefault((label, r["robot"]), {})[(r["recording"], r["paths"], r["shield"])] = r
    return found


def _follow_cell(r) -> str:
    if r is None:
        return ""
    cell = f"{r['policy_mean_cm']} ({r['goal_cm']}, {'met' if r['goal_met'] else 'not met'})"
    return cell + (f", {r['penetrated']} penetrating" if r["penetrated"] else "")


def follow_table(root: Path) -> list:
    found = _follow_rows(root)
    robots = sorted({robot for _, robot in found})
    columns = [(label, title, robot) for robot in robots for label, title in FOLLOW_SOURCES if (label, robot) in found]
    recordings = []
    for rows in found.values():
        for rec, n, _ in rows:
            if (rec, n) not in recordings:
                recordings.append((rec, n))
    lines = []
    for shield in (True, False):
        body = [[f"{rec} ({n})"] + [_follow_cell(found[(label, robot)].get((rec, n, shield))) for label, _, robot in columns]
                for rec, n in recordings]
        lines += [f"**Shield {'on' if shield else 'off'}.**", ""]
        lines += table(["recording (paths)"] + [f"{robot}, {title}" for label, title, robot in columns], body) + [""]
    commands = []
    for path in sorted((root / RESULTS / "follow").glob("*.json")):
        commands.append(f"- `{json.loads(path.read_text())['command']}` → " + link("follow/" + path.name))
    intro = ("Mean tracking error (cm) over each recording; in brackets the goal, which the benchmark sets from the "
             "physical reference's error on the same path, and whether it is met (no penetration is part of it); then "
             "the paths that went through the obstacle. `shipped`: the following policies `herd reach follow` runs by "
             "default. Each file's own table, with the reference's error and the clearances, is the `.md` beside it. "
             "Commands:\n\n" + "\n".join(commands))
    return section("Following recorded motion: shipped policies against earlier ones", intro, None, ["follow/"],
                   lines[:-1])


COMPARE = "reach_compare"
COMPARISONS = (("algorithms", "six algorithms on stationary goals (Fig. 3a)"),
               ("copy", "experience copy against direct training on arcs (Fig. 3b)"),
               ("observation", "the observation ablation, PPO (Fig. 7)"),
               ("sweep", "the reward constants of Table II: the optimal and the estimated column, and each swept "
                         "constant at half and twice its optimal value with the others at theirs, PPO (Fig. 7); "
                         "every row's reward is scored with the optimal constants, and the paper judges the sweep on "
                         "target error and obstacle clearance"))
SWEPT = ("c1", "c2", "c3", "delta", "p")  # herd_robosuite.reach.compare.SWEPT_CONSTANTS (this script is stdlib-only)


def reach_compare_speed_table(root: Path) -> list:
    name = f"{COMPARE}/speed.json"
    if not (root / RESULTS / name).is_file():
        return []
    d = load(root, name)
    rows = [[algo, r["training_steps_per_s"], r["n_envs"], f"{1e6 / r['training_steps_per_s'] / 3600:.2f}"]
            for algo, r in d["algorithms"].items()]
    return section("Reach comparisons: training speed per algorithm",
                   f"{d['robot']}, {thousands(d['steps'])} steps each, one process on a quiet machine "
                   f"({d['machine']['cpus']} cores); the off-policy methods learn from their 1000th step.",
                   "herd reach compare speed", [name],
                   table(["algorithm", "training steps/s", "environments", "hours per 1 M steps"], rows))


def _mean_std(values: list) -> str:
    values = [v for v in values if v is not None]
    if not values:
        return ""
    spread = statistics.stdev(values) if len(values) > 1 else 0.0
    return f"{statistics.mean(values):.2f} ± {spread:.2f}"


def _compare_groups(root: Path, comparison: str, data: dict | None = None) -> dict:
    """label -> the rows of that curve (experience copy's stages left out); {} without results."""
    name = f"{COMPARE}/{comparison}.json"
    if data is None:
        if not (root / RESULTS / name).is_file():
            return {}
        data = load(root, name)
    groups: dict = {}
    for row in data["rows"]:
        if not row.get("stage"):
            groups.setdefault(row["label"], []).append(row)
    return groups


def reach_compare_table(root: Path, comparison: str, what: str) -> list:
    name = f"{COMPARE}/{comparison}.json"
    if not (root / RESULTS / name).is_file():
        return []
    d = load(root, name)
    if not d["rows"]:
        return []
    budget = d["budget"]
    groups = _compare_groups(root, comparison, d)
    rows = [[label, len(g), _mean_std([r["mean_target_error_cm"] for r in g]),
             _mean_std([r["mean_tracking_error_cm"] for r in g]), _mean_std([r["mean_min_clearance_cm"] for r in g]),
             _mean_std([r["reward"] for r in g]),
             f"{statistics.mean(r['training_steps_per_s'] for r in g):.0f}",
             f"{statistics.mean(r['wall_s'] for r in g) / 60:.1f}"] for label, g in groups.items()]
    intro = (f"{what}. Robot {d['robot']}; budget {thousands(budget['steps'])} environment steps per run, seeds "
             f"{budget['seeds']} for PPO, A2C and TRPO and {budget['off_policy_seeds']} for TD3, SAC and DDPG, as "
             f"many as have finished; mean ± std over the finished seeds. Table I error: final distance to 100 fixed "
             f"goals; clearance: the arm's smallest distance to the obstacle's surface, per goal (negative: inside it); reward: the deterministic policy's, 10 fixed episodes.")
    return section(f"Reach comparisons: {comparison}", intro, f"herd reach compare {comparison} --steps "
                   f"{budget['steps']} --seeds {' '.join(map(str, budget['seeds']))} --off-policy-seeds "
                   f"{' '.join(map(str, budget['off_policy_seeds']))}", [name],
                   table(["label", "seeds", "Table I error (cm)", "tracking error (cm)", "clearance (cm)", "reward", "steps/s",
                          "wall (min)"], rows))


def reach_compare_tables(root: Path) -> list:
    lines = []
    for comparison, what in COMPARISONS:
        lines += reach_compare_table(root, comparison, what)
    return lines


# The reach paper's claims (§III), each with the rule that tests it on the comparisons' data.
OFF_POLICY = ("td3", "sac", "ddpg")
COPY_GAIN_VANISHES = 0.05  # |reward gain| below this counts as "the gain vanishes"


def _curve(root: Path, comparison: str, run: str) -> list:
    path = root / RESULTS / COMPARE / "curves" / comparison / f"{run}.csv"
    with path.open() as handle:
        return [(float(r["steps"]), float(r["mean_return"])) for r in csv.DictReader(handle)]


def _convergence(curve: list) -> tuple[float, float]:
    """(steps until the training return first gets within 10 % of its final level's rise, the largest fall of
    the return below its running best after that, as a fraction of the rise): fast, and monotonic."""
    first, last = curve[0][1], statistics.mean(r for _, r in curve[-5:])
    rise = last - first
    if rise <= 0:
        return curve[-1][0], 1.0
    reached = next(steps for steps, r in curve if r >= first + 0.9 * rise)
    best, fall = -float("inf"), 0.0
    for steps, r in curve:
        best = max(best, r)
        if steps >= reached:
            fall = max(fall, (best - r) / rise)
    return reached, fall


def _trace_increase(root: Path, run: str) -> float | None:
    """Fig. 4's steadiness: how far the fingertip moves away from the target in total (cm per goal)."""
    path = root / RESULTS / COMPARE / "curves" / "algorithms" / f"{run}_traces.csv"
    if not path.is_file():
        return None
    with path.open() as handle:
        rows = list(csv.DictReader(handle))
    goals: dict = {}
    for r in rows:
        goals.setdefault(r["goal"], []).append(float(r["target_distance_cm"]))
    return statistics.mean(sum(max(0.0, b - a) for a, b in zip(d, d[1:])) for d in goals.values())


def _claim_ranking(algos: dict) -> tuple[str, str]:
    if len(algos) < 6:
        return "not yet measured", f"{len(algos)} of 6 algorithms have a finished run"
    ranked = sorted(algos, key=lambda a: statistics.mean(r["mean_target_error_cm"] for r in algos[a]))
    numbers = ", ".join(f"{a} {statistics.mean(r['mean_target_error_cm'] for r in algos[a]):.2f}" for a in ranked)
    held = set(ranked[:2]) == {"td3", "ppo"} and set(ranked[2:4]) == {"sac", "ddpg"}
    return ("held" if held else "did not hold"), f"Table I error (cm), best first: {numbers}"


def _claim_convergence(root: Path, algos: dict) -> tuple[str, str]:
    if len(algos) < 6:
        return "not yet measured", f"{len(algos)} of 6 algorithms have a finished run"
    figures = {a: [_convergence(_curve(root, "algorithms", r["name"])) for r in rows] for a, rows in algos.items()}
    speed = {a: statistics.mean(f[0] for f in fs) for a, fs in figures.items()}
    fall = {a: statistics.mean(f[1] for f in fs) for a, fs in figures.items()}
    on = [a for a in algos if a not in OFF_POLICY]
    fast = max(speed[a] for a in OFF_POLICY) < min(speed[a] for a in on)
    monotonic = max(fall[a] for a in on) < min(fall[a] for a in OFF_POLICY)
    numbers = "; ".join(f"{a} {speed[a] / 1e3:.0f} k steps, fall {fall[a]:.2f}" for a in algos)
    verdict = "held" if fast and monotonic else ("held in part" if fast or monotonic else "did not hold")
    return verdict, f"steps to 90 % of the return's rise, and its largest later fall as a share of the rise: {numbers}"


def _reward_gain(copy_reward: float, direct_reward: float) -> float:
    """Rewards are costs (negative): copy's gain is how much less it pays than direct training."""
    return (copy_reward - direct_reward) / abs(direct_reward)


def _copy_figures(copy: list, direct: list) -> str:
    """Each seed's reward gain and the mean tracking errors: an arc episode's reward is dominated by its rare
    steps inside the obstacle, so the mean gain alone can rest on one seed."""
    by_seed = {r["seed"]: r["reward"] for r in direct}
    per_seed = ", ".join(f"{_reward_gain(r['reward'], by_seed[r['seed']]):+.0%}"
                         for r in sorted(copy, key=lambda r: r["seed"]) if r["seed"] in by_seed)
    tc, td = (statistics.mean(r["mean_tracking_error_cm"] for r in g) for g in (copy, direct))
    return f"per seed {per_seed}; tracking error {tc:.2f} against {td:.2f} cm"


COPY_PAPER = {"ppo": "paper +26 %", "td3": "paper: none"}  # Fig. 3b's gains


def _claim_copy(groups: dict) -> tuple[str, str]:
    gains, measured = {}, []
    for algo, paper in COPY_PAPER.items():
        copy, direct = groups.get(f"{algo} experience copy"), groups.get(f"{algo} direct")
        if copy and direct:
            gains[algo] = _reward_gain(*(statistics.mean(r["reward"] for r in g) for g in (copy, direct)))
            measured.append(f"{algo.upper()} {gains[algo]:+.0%} ({_copy_figures(copy, direct)}; {paper})")
    if len(gains) < len(COPY_PAPER):
        return "not yet measured", (f"{', '.join(gains) or 'no algorithm'} has both arc runs"
                                    + (f": reward gain {'; '.join(measured)}" if gains else ""))
    held = gains["ppo"] > COPY_GAIN_VANISHES and abs(gains["td3"]) < COPY_GAIN_VANISHES
    return ("held" if held else "did not hold"), f"reward gain of copy over direct on arcs: {', '.join(measured)}"


def _claim_traces(root: Path) -> tuple[str, str]:
    ppo, td3 = _trace_increase(root, "ppo_seed0"), _trace_increase(root, "td3_seed0")
    if ppo is None or td3 is None:
        return "not yet measured", "the seed-0 PPO and TD3 traces are not both there"
    return ("held" if ppo < td3 else "did not hold"), (f"distance the fingertip moves away from the goal, per goal: "
                                                     f"PPO {ppo:.2f} cm, TD3 {td3:.2f} cm (4 goals)")


def _claim_observation(groups: dict) -> tuple[str, str]:
    if len(groups) < 3:
        return "not yet measured", f"{len(groups)} of 3 variants have a finished run"
    error = {label: statistics.mean(r["mean_target_error_cm"] for r in rows) for label, rows in groups.items()}
    paper = next(label for label in error if label.startswith("paper"))
    held = all(error[paper] < e for label, e in error.items() if label != paper)
    return ("held" if held else "did not hold"), "Table I error (cm): " + ", ".join(f"{k} {v:.2f}" for k, v in error.items())


def _sweep_settings(groups: dict) -> dict:
    """label -> (the constants it changes, mean Table I error, mean clearance, their seed stds)."""
    settings = {}
    for label, rows in groups.items():
        error, clearance = ([r[k] for r in rows] for k in ("mean_target_error_cm", "mean_min_clearance_cm"))
        spread = statistics.stdev(error) if len(rows) > 1 else 0.0
        settings[label] = (rows[0].get("reward_constants") or {}, statistics.mean(error), statistics.mean(clearance),
                           spread)
    return settings


def _claim_sweep(groups: dict) -> tuple[str, str]:
    """Per swept constant, the optimal value is kept unless another value of it beats it on both of the paper's
    measures: a smaller target error and a larger obstacle clearance."""
    settings = _sweep_settings(groups)
    optimal = next((s for changed, *s in settings.values() if not changed), None)
    single = {label: s for label, s in settings.items() if len(s[0]) == 1}
    if optimal is None or len(single) < 2 * len(SWEPT):
        return "not yet measured", f"{len(single) + (optimal is not None)} of {2 * len(SWEPT) + 1} settings have a finished run"
    error, clearance, _ = optimal
    beaten = sorted({next(iter(changed)) for changed, e, c, _ in single.values() if e < error and c > clearance})
    kept = [name for name in SWEPT if name not in beaten]
    verdict = "held" if not beaten else ("held in part" if kept else "did not hold")
    numbers = "; ".join(f"{label} {e:.2f} / {c:.2f}" for label, (_, e, c, _) in single.items())
    return verdict, (f"target error / clearance (cm): optimal {error:.2f} / {clearance:.2f}; {numbers}. Beaten on both "
                     f"by another value: {', '.join(beaten) or 'none'}")


def _claim_estimated(groups: dict) -> tuple[str, str]:
    """The optimal constants clear the obstacle by more than the estimated ones, with the target error no worse than
    the larger of the two settings' seed spreads (std)."""
    settings = _sweep_settings(groups)
    optimal = next((s for changed, *s in settings.values() if not changed), None)
    estimated = next((s for label, (_, *s) in settings.items() if label.endswith("estimated")), None)
    if optimal is None or estimated is None:
        return "not yet measured", "the optimal and the estimated constants do not both have a finished run"
    (eo, co, so), (ee, ce, se) = optimal, estimated
    held = co > ce and eo - ee <= max(so, se)
    return ("held" if held else "did not hold"), (f"clearance {co:.2f} against {ce:.2f} cm (paper 11.83 against 4.97), "
                                                 f"target error {eo:.2f} against {ee:.2f} cm (paper 8.54 against "
                                                 f"7.18), seed std {so:.2f} / {se:.2f}")


def reach_claims_table(root: Path) -> list:
    if not (root / RESULTS / COMPARE).is_dir():
        return []
    algos = _compare_groups(root, "algorithms")
    rows = [
        ["TD3 and PPO do best on stationary goals, SAC and DDPG next (Fig. 3a)", *_claim_ranking(algos)],
        ["off-policy methods converge fast, on-policy ones slower but nearly monotonically (Fig. 3a)",
         *_claim_convergence(root, algos)],
        ["experience copy gives PPO 26 % more reward on arcs; for TD3 the gain vanishes (Fig. 3b)",
         *_claim_copy(_compare_groups(root, "copy"))],
        ["PPO's trajectories are steadier than TD3's (Fig. 4)", *_claim_traces(root)],
        ["(cos, sin) of the angles and d_T, d_O in the observation improve performance (Fig. 7)",
         *_claim_observation(_compare_groups(root, "observation"))],
        ["the optimal reward constants of Table II are the best of their sweeps, on target error and obstacle "
         "clearance (Fig. 7)", *_claim_sweep(_compare_groups(root, "sweep"))],
        ["the optimal constants keep the arm farther from the obstacle than the estimated ones, at about the same "
         "target error (§III)", *_claim_estimated(_compare_groups(root, "sweep"))],
        ["the Table III-IV learner settings are the best choices", "not tested",
         "Fig. 7 sweeps the reward constants only; PPO and TD3 run with the tables' settings"],
    ]
    intro = ("Each claim of the reach paper, tested by a fixed rule (in `scripts/make_results_tables.py`) on the "
             "rows above, at their budget. A claim is judged once every algorithm or variant it names has a "
             "finished run; the tables above give how many seeds each has.")
    return section("Reach comparisons: the paper's claims", intro, "", [f"{COMPARE}/"],
                   table(["claim", "verdict", "measured"], rows))


# ---------------------------------------------------------------- the page

TABLES = (evolution_cells_table, evolution_against_linear_table, evolution_in_progress_table, expert_table,
          sensitivity_table, sensitivity_based_table, continuity_table, stock_adapter_table, start_geometry_table,
          models_table, stability_table, profile_step_table, mirror_table, proportions_table, side_approach_table,
          reach_table, reach_following_table, reach_throughput_table, follow_table, reach_compare_speed_table,
          reach_compare_tables, reach_claims_table)


def generate(root: Path = ROOT) -> str:
    """The text of docs/results.md from the data under ``root``/benchmarks/results."""
    sections = [fn(root) for fn in TABLES]
    titles = [line.removeprefix("## ") for s in sections for line in s if line.startswith("## ")]
    lines = ["# Results", "",
             "Generated by `scripts/make_results_tables.py` from the committed data under "
             "[`benchmarks/results/`](../benchmarks/results/); do not edit by hand. Rerun the script after a "
             "benchmark writes new data (the tests fail while this page and the data disagree). How the figures "
             "came about, and what they mean, is in [design.md](design.md).", ""]
    lines += [f"- [{t}](#{anchor(t)})" for t in titles] + [""]
    for s in sections:
        lines += s
    return "\n".join(lines).rstrip("\n") + "\n"


def anchor(title: str) -> str:
    """GitHub's anchor for a heading."""
    kept = "".join(c for c in title.lower() if c.isalnum() or c in " -_")
    return kept.replace(" ", "-")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help=f"exit 1 if {PAGE} differs from what the data gives")
    args = parser.parse_args(argv)
    text = generate(ROOT)
    page = ROOT / PAGE
    if args.check:
        if not page.exists() or page.read_text() != text:
            print(f"{PAGE} is out of date with {RESULTS}/: run python scripts/make_results_tables.py", file=sys.stderr)
            return 1
        return 0
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(text)
    print(f"wrote {PAGE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
