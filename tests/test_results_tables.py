"""docs/results.md is what scripts/make_results_tables.py makes of the committed data, and no older."""
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SCRIPT = REPO / "scripts" / "make_results_tables.py"
PAGE = REPO / "docs" / "results.md"


def _script():
    spec = importlib.util.spec_from_file_location("make_results_tables", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_page_is_up_to_date():
    """The committed page equals the generator's output (rerun the script after new data)."""
    assert PAGE.read_text() == _script().generate(REPO), (
        "docs/results.md is out of date: run python scripts/make_results_tables.py")


def test_check_mode_passes_on_the_committed_page():
    out = subprocess.run([sys.executable, str(SCRIPT), "--check"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr


def test_check_mode_fails_on_a_stale_page(tmp_path, monkeypatch, capsys):
    """--check exits 1 with one line naming the page when the page and the data disagree."""
    module = _script()
    (tmp_path / "benchmarks").symlink_to(REPO / "benchmarks", target_is_directory=True)
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "results.md").write_text(PAGE.read_text().replace("600,358", "600,359"))
    monkeypatch.setattr(module, "ROOT", tmp_path)
    assert module.main(["--check"]) == 1
    message = capsys.readouterr().err.strip().splitlines()
    assert len(message) == 1 and "docs/results.md" in message[0]


def test_a_row_reflects_evolution_json():
    """A field of evolution.json is on the page, and a change to it changes the page."""
    module = _script()
    rows = json.loads((REPO / "benchmarks" / "results" / "evolution.json").read_text())
    jaco_deps = next(r for r in rows if (r["target"], r["method"]) == ("jaco", "deps"))
    page = PAGE.read_text()
    line = next(l for l in page.splitlines() if l.startswith("| jaco | deps |"))
    assert f"{jaco_deps['steps']:,}" in line and f"{jaco_deps['wall_s'] / 60:.1f}" in line
    assert jaco_deps["bench"] in page

    real_load = module.load

    def changed_load(root, name):
        data = real_load(root, name)
        if name == "evolution.json":
            for r in data:
                if (r["target"], r["method"]) == ("jaco", "deps"):
                    r["success_stock"] = 0.123
        return data

    module.load = changed_load
    changed = module.generate(REPO)
    assert changed != page
    line = next(l for l in changed.splitlines() if l.startswith("| jaco | deps |"))
    assert line.rstrip(" |").endswith("0.123")


def _write_comparison(root, comparison, rows):
    folder = root / "benchmarks" / "results" / "reach_compare"
    (folder / "curves" / comparison).mkdir(parents=True, exist_ok=True)
    budget = {"steps": 1000, "seeds": [0], "off_policy_seeds": [0], "learning_starts": 100}
    (folder / f"{comparison}.json").write_text(json.dumps({"robot": "arm5", "budget": budget, "rows": rows}))
    return folder / "curves" / comparison


def _row(name, label, error=1.0, reward=-10.0, tracking=1.0, clearance=5.0, constants=None):
    seed = int(name.split("_seed")[1].split("_")[0])
    return {"name": name, "label": label, "seed": seed, "mean_target_error_cm": error, "mean_tracking_error_cm": tracking,
            "mean_min_clearance_cm": clearance, "reward": reward, "training_steps_per_s": 100.0, "wall_s": 60.0,
            "stage": False, "reward_constants": constants or {}}


def _sweep_rows():
    """The optimal constants (error 2, clearance 5); c1 = 750 beats them on both measures, every other setting
    is worse on one; the estimated constants clear the obstacle by less at a larger error."""
    rows = [_row("ppo_seed0_paper", "paper: Table II optimal", 2.0, clearance=5.0),
            _row("ppo_seed0_estimated", "paper: Table II estimated", 2.5, clearance=3.0,
                 constants={"c1": 1000.0, "c3": 60.0, "delta": 0.01, "p": 8.0})]
    for name, values in (("c1", (750, 3000)), ("c2", (5, 20)), ("c3", (100, 400)), ("delta", (0.0025, 0.01)),
                         ("p", (3, 12))):
        for value in values:
            better = name == "c1" and value == 750
            rows.append(_row(f"ppo_seed0_{name}x{value}", f"{name} = {value}", 1.5 if better else 1.0,
                             clearance=6.0 if better else 4.0, constants={name: float(value)}))
    return rows


def test_the_paper_claims_are_judged_by_their_rules(tmp_path):
    """Made-up results where each claim's rule has a known answer: the verdicts follow the data."""
    errors = {"ppo": 1.0, "td3": 1.5, "sac": 2.0, "ddpg": 2.5, "a2c": 3.0, "trpo": 3.5}  # the paper's order
    curves = _write_comparison(tmp_path, "algorithms", [_row(f"{a}_seed0", a, e) for a, e in errors.items()])
    for algo in errors:
        fast = algo in ("td3", "sac", "ddpg")
        returns = [-100 + 100 * min(1.0, step / (5 if fast else 60)) for step in range(100)]
        if fast:  # off-policy: fast, with a dip after converging
            returns[50] -= 40
        lines = ["steps,wall_s,mean_return"] + [f"{1000 * (i + 1)},{i},{r}" for i, r in enumerate(returns)]
        (curves / f"{algo}_seed0.csv").write_text("\n".join(lines) + "\n")
    for algo, wobble in (("ppo", 0.0), ("td3", 0.5)):
        distances = [10 - 0.2 * s + (wobble if s % 2 else 0.0) for s in range(50)]
        lines = ["goal,step,target_distance_cm"] + [f"0,{s},{d}" for s, d in enumerate(distances)]
        (curves / f"{algo}_seed0_traces.csv").write_text("\n".join(lines) + "\n")
    _write_comparison(tmp_path, "copy", [_row("ppo_seed0_arc_copy", "ppo experience copy", reward=-74.0),
                                         _row("ppo_seed0_arc_direct", "ppo direct", reward=-100.0),
                                         _row("td3_seed0_arc_copy", "td3 experience copy", reward=-101.0),
                                         _row("td3_seed0_arc_direct", "td3 direct", reward=-100.0)])
    _write_comparison(tmp_path, "observation", [_row("ppo_seed0_obs0", "paper: cos/sin, d_T, d_O", 2.0),
                                                _row("ppo_seed0_obs1", "without d_T, d_O", 1.0),
                                                _row("ppo_seed0_obs2", "raw angles", 3.0)])
    _write_comparison(tmp_path, "sweep", _sweep_rows())
    page = "\n".join(_script().reach_claims_table(tmp_path))
    verdicts = [line.split(" | ")[1] for line in page.splitlines() if line.startswith("| ") and "verdict" not in line]
    assert verdicts == ["held", "held", "held", "held", "did not hold", "held in part", "held", "not tested"], page
    assert "PPO +26% (per seed +26%; tracking error 1.00 against 1.00 cm" in page and "without d_T, d_O 1.00" in page
    assert "Beaten on both by another value: c1" in page and "clearance 5.00 against 3.00 cm" in page


def test_a_claim_waits_for_its_runs(tmp_path):
    _write_comparison(tmp_path, "algorithms", [_row("ppo_seed0", "ppo")])
    page = "\n".join(_script().reach_claims_table(tmp_path))
    _write_comparison(tmp_path, "sweep", _sweep_rows()[:1])
    page = "\n".join(_script().reach_claims_table(tmp_path))
    assert page.count("not yet measured") == 7 and "1 of 6 algorithms" in page and "1 of 11 settings" in page
