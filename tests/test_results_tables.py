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
