"""Short training runs of each algorithm (return must improve), policy files, experience copy, CLI."""
import json
import numpy as np
import pytest
import torch

from herd_robosuite.reach.bridge import BridgeLimits
from herd_robosuite.reach.algorithms import check_algo, hyperparameters
from herd_robosuite.reach.evaluation import evaluate, follow, mean_return
from herd_robosuite.reach.shield import ShieldConfig
from herd_robosuite.reach.policy_io import ReachPolicy, read_policy_file
from herd_robosuite.reach.training import TrainConfig, train

# A small, quick version of sub-task 1: planar goals, short episodes.
QUICK = dict(robot="arm5", task="plane", episode_steps=20, random_steps=0, progress=False)
OFF_POLICY_QUICK = {"learning_starts": 300, "train_freq": 1, "gradient_steps": 1}


def _run(tmp_path, name, algo, steps, overrides=None, **kwargs):
    overrides = overrides or (OFF_POLICY_QUICK if algo in ("td3", "sac", "ddpg") else {})
    cfg = TrainConfig(algo=algo, total_steps=steps, out_dir=str(tmp_path / name), overrides=overrides,
                      **QUICK, **kwargs)
    summary = train(cfg)
    return summary, ReachPolicy(tmp_path / name / "policy.safetensors")


def _improves(tmp_path, algo, steps, **kwargs):
    _, before = _run(tmp_path, "before", algo, 1, **kwargs)
    summary, after = _run(tmp_path, "after", algo, steps, **kwargs)
    env = dict(task="plane", episode_steps=20)
    r0, r1 = mean_return(before, 12, **env), mean_return(after, 12, **env)
    assert r1 > r0, f"{algo}: return did not improve ({r0:.1f} -> {r1:.1f})"
    return summary


def test_ppo_return_improves(tmp_path):
    summary = _improves(tmp_path, "ppo", 12_000, n_steps=64, minibatches=4, learning_rate=1e-3,
                        ent_coef=0.0, log_std_init=-1.5)
    assert summary["n_envs"] == 8 and summary["training_steps_per_s"] > 0


@pytest.mark.slow
def test_a2c_return_improves(tmp_path):
    # The recipe's discount (0.9): at the table's 0.99 A2C does not improve within this budget.
    _improves(tmp_path, "a2c", 40_000, ent_coef=0.0, log_std_init=-1.5, learning_rate=7e-4, gamma=0.9,
              overrides={"n_steps": 16})


@pytest.mark.slow
def test_sac_return_improves(tmp_path):
    _improves(tmp_path, "sac", 1_500)


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["td3", "ddpg"])
def test_deterministic_off_policy_return_improves(tmp_path, algo):
    _improves(tmp_path, algo, 4_000)


@pytest.mark.slow
def test_trpo_return_improves(tmp_path):
    _improves(tmp_path, "trpo", 20_000, n_steps=128, log_std_init=-1.5)


def test_table_defaults_and_acktr_note():
    ppo = hyperparameters("ppo", n_envs=8, action_dim=5)
    assert (ppo["learning_rate"], ppo["ent_coef"], ppo["vf_coef"], ppo["n_epochs"]) == (3e-4, 0.01, 0.5, 10)
    assert ppo["batch_size"] == ppo["n_steps"] * 8  # Table III: one minibatch
    assert (ppo["gamma"], ppo["gae_lambda"], ppo["clip_range"]) == (0.99, 0.95, 0.2)
    td3 = hyperparameters("td3", n_envs=1, action_dim=5)
    assert (td3["learning_starts"], td3["batch_size"], td3["tau"], td3["policy_delay"]) == (25_000, 256, 0.005, 2)
    assert np.allclose(td3["action_noise"]._sigma, 0.1)
    with pytest.raises(ValueError, match="trpo"):
        check_algo("acktr")
    with pytest.raises(ValueError, match="expected one of"):
        check_algo("dqn")


def test_discount_kl_and_schedule_settings_reach_the_algorithm(tmp_path):
    summary, tuned = _run(tmp_path, "tuned", "ppo", 512, n_steps=64, gamma=0.9, gae_lambda=0.9, target_kl=0.03,
                          lr_schedule="linear", obstacle_max_offset=0.1)
    meta, _ = read_policy_file(tmp_path / "tuned" / "policy.safetensors")
    assert meta["env"]["obstacle_max_offset"] == 0.1 and tuned.make_env().obstacle_max_offset == 0.1
    assert (meta["hyperparameters"]["lr_schedule"], meta["hyperparameters"]["learning_rate"]) == ("linear", 3e-4)
    assert (meta["hyperparameters"]["gamma"], meta["hyperparameters"]["gae_lambda"]) == (0.9, 0.9)
    assert meta["hyperparameters"]["target_kl"] == 0.03
    with pytest.raises(ValueError, match="lr_schedule"):
        _run(tmp_path, "bad", "ppo", 10, lr_schedule="cosine")
    with pytest.raises(ValueError, match="td3 has no gae_lambda"):
        _run(tmp_path, "bad", "td3", 10, gae_lambda=0.9)


def test_policy_file_round_trip_and_experience_copy(tmp_path):
    summary, policy = _run(tmp_path, "first", "ppo", 1024, n_steps=64)
    meta, tensors = read_policy_file(tmp_path / "first" / "policy.safetensors")
    assert meta["algo"] == "ppo" and meta["env"]["robot"] == "arm5" and "obs_rms.mean" in tensors
    assert summary["random_action_steps_per_s"] is None
    assert (tmp_path / "first" / "logs" / "progress.csv").is_file()
    # experience copy: the second run starts from the first one's weights
    first = str(tmp_path / "first" / "policy.safetensors")
    _, copied = _run(tmp_path, "copy", "ppo", 512, n_steps=64, init_policy=first)
    assert copied.meta["init_policy"] == first
    assert copied.meta["lineage"] == [{"policy": "policy.safetensors", "task": "plane", "steps": 1024,
                                       "run_wall_time_s": policy.meta["training"]["wall_time_s"]}]
    with pytest.raises(ValueError, match="cannot continue"):
        _run(tmp_path, "wrong", "a2c", 100, init_policy=str(tmp_path / "first" / "policy.safetensors"))


def test_bad_policy_files_are_refused(tmp_path):
    junk = tmp_path / "junk.safetensors"
    junk.write_bytes(b"not a safetensors file")
    with pytest.raises(ValueError, match="safetensors"):
        ReachPolicy(junk)
    with pytest.raises(FileNotFoundError):
        ReachPolicy(tmp_path / "missing.safetensors")


def test_evaluate_and_follow_report_the_figures(tmp_path):
    _, policy = _run(tmp_path, "p", "ppo", 512, n_steps=64)
    figures = evaluate(policy, n_goals=3)
    assert {"mean_target_error_cm", "mean_min_clearance_cm", "goals_inside_obstacle"} <= set(figures)
    path = np.linspace([0.3, -0.1, 0.0], [0.4, 0.1, 0.05], 15)
    out = follow(policy, path, settle_steps=5)
    assert out["figures"]["frames"] == 15 and len(out["tracking_error"]) == 15
    reference = out["figures"]["reference"]  # the physical reference ran the same path
    assert len(out["reference_tracking_error"]) == 15 and reference["mean_tracking_error_cm"] >= 0
    assert np.isclose(out["figures"]["reference_ratio"],
                      out["tracking_error"].mean() / out["reference_tracking_error"].mean(), rtol=1e-2)
    bridged = follow(policy, path, settle_steps=5, bridge=BridgeLimits())
    assert bridged["figures"]["bridge"] is True


def test_cli_evaluate_json(tmp_path, capsys):
    from herd_robosuite.cli import main

    _run(tmp_path, "cli", "ppo", 512, n_steps=64)
    assert main(["reach", "evaluate", "--policy", str(tmp_path / "cli" / "policy.safetensors"),
                 "--goals", "2", "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)
    assert figures["goals"] == 2 and figures["robot"] == "arm5"
    assert main(["reach", "train", "--algo", "acktr", "--steps", "10", "--out", str(tmp_path / "x")]) == 2
    assert "trpo" in capsys.readouterr().err
    assert main(["reach", "evaluate", "--policy", str(tmp_path / "cli" / "policy.safetensors"),
                 "--robot", "kinova"]) == 2
    assert "trained on arm5" in capsys.readouterr().err


@pytest.mark.parametrize("task", ["stationary", "arc", "motion"])
@pytest.mark.parametrize("robot", ["arm5", "kinova"])
def test_shipped_policies_load_and_act(robot, task):
    from herd_robosuite.commands.reach import shipped_policy

    policy = ReachPolicy(shipped_policy(robot, task=task))
    assert policy.robot == robot and policy.algo == "ppo" and policy.meta["env"]["task"] == task
    assert policy.meta["training"]["steps"] > 0
    env = policy.make_env()
    obs, _ = env.reset(seed=0)
    action = policy.act(obs)
    assert action.shape == env.action_space.shape and np.all(np.abs(action) <= 1.0)


def test_cli_follow_csv_writes_plot_and_frames(tmp_path, capsys, monkeypatch):
    from herd_robosuite.cli import main

    monkeypatch.setenv("MUJOCO_GL", "egl")
    t = np.arange(30) / 30.0
    rows = ["time,hand_x,hand_y,hand_z"] + [
        f"{ti:.4f},{500 + 80 * np.cos(3 * ti):.2f},{300 + 80 * np.sin(3 * ti):.2f},{900 + 40 * ti:.2f}" for ti in t
    ]
    rows[5] = f"{t[4]:.4f},,,"  # one gap
    csv_path = tmp_path / "hand.csv"
    csv_path.write_text("\n".join(rows) + "\n")
    code = main(["reach", "follow", "--csv", str(csv_path), "--units", "mm", "--marker", "hand",
                 "--settle", "5", "--out", str(tmp_path / "follow"), "--json"])
    assert code == 0
    figures = json.loads(capsys.readouterr().out)
    assert figures["gap_frames"] == 1 and figures["frames"] == 20  # 0.97 s at 20 Hz
    assert (tmp_path / "follow" / "following.png").stat().st_size > 10_000
    assert (tmp_path / "follow" / "frames.png").is_file() and (tmp_path / "follow" / "following.gif").is_file()


def test_selection_keeps_the_best_checkpoint_on_validation_goals(tmp_path):
    from herd_robosuite.reach.selection import select_best

    _run(tmp_path, "sel", "ppo", 1536, n_steps=64, checkpoint_every=512)
    run = tmp_path / "sel"
    selection = select_best(run, n_goals=3, seed=500)
    scores = [c["score"] for c in selection["candidates"]]
    assert {c["metric"] for c in selection["candidates"]} == {"mean_target_error_cm"}  # goals that stay put
    assert len(scores) == 4  # three checkpoints and the final policy
    assert selection["best"]["score"] == min(scores)
    best = run / "best_policy.safetensors"
    best_meta, best_tensors = read_policy_file(best)
    chosen_meta, chosen_tensors = read_policy_file(selection["best"]["policy"])
    assert all(torch.equal(best_tensors[k], chosen_tensors[k]) for k in chosen_tensors)
    assert best_meta["selection"]["best"] == selection["best"] and best_meta["training"]["steps"] == 1536
    assert best_meta["steps"] == chosen_meta["steps"]
    rescored = evaluate(ReachPolicy(best), n_goals=3, seed=500, task="plane")
    assert rescored["mean_target_error_cm"] == min(scores)
    assert json.loads((run / "selection.json").read_text())["best"] == selection["best"]
    # a rerun into the same folder that stops before the first run's last checkpoint
    _run(tmp_path, "sel", "ppo", 512, n_steps=64, checkpoint_every=512)
    rerun = select_best(run, n_goals=1, seed=500)["candidates"]
    assert [c["steps"] for c in rerun] == [512, 512]  # its checkpoint and final policy, not the old ones
    with pytest.raises(ValueError, match="overlap the Table I goals"):
        select_best(run, n_goals=10, seed=20_219_995)
    with pytest.raises(FileNotFoundError, match="no checkpoints"):
        select_best(tmp_path / "empty")


def test_experience_copy_into_a_wider_observation_acts_as_before(tmp_path):
    from herd_robosuite.tasks.reach.env import ObservationConfig

    _, first = _run(tmp_path, "narrow", "ppo", 1024, n_steps=64)
    wide = ObservationConfig(target_offset=True, target_velocity=True)
    _, copied = _run(tmp_path, "wide", "ppo", 0, n_steps=64, observation=wide,  # copied, not trained
                     init_policy=str(tmp_path / "narrow" / "policy.safetensors"))
    narrow_env, wide_env = first.make_env(), copied.make_env()
    assert wide_env.observation_space.shape[0] == narrow_env.observation_space.shape[0] + 6
    first_layer = copied.state_dict()["mlp_extractor.policy_net.0.weight"]
    assert first_layer[:, -6:].abs().max() == 0 and first_layer[:, :-6].abs().max() > 0
    obs_n, _ = narrow_env.reset(seed=3)
    obs_w, _ = wide_env.reset(seed=3)
    for _ in range(10):  # same start, same actions: the new inputs do not change the copied policy
        a_n, a_w = first.act(obs_n), copied.act(obs_w)
        assert np.allclose(a_n, a_w, atol=1e-3)  # the statistics take in the first reset's observations
        obs_n, *_ = narrow_env.step(a_n)
        obs_w, *_ = wide_env.step(a_w)
    with pytest.raises(ValueError, match="lacks"):  # the other way round drops an input the policy uses
        _run(tmp_path, "back", "ppo", 64, n_steps=8, init_policy=str(tmp_path / "wide" / "policy.safetensors"))


def test_arc_runs_are_selected_on_synthetic_follow_episodes(tmp_path):
    from herd_robosuite.reach.evaluation import evaluate_tracking
    from herd_robosuite.reach.selection import select_best

    train(TrainConfig(algo="ppo", total_steps=512, n_steps=64, out_dir=str(tmp_path / "arc"),
                      arc_profile="minimum_jerk", **dict(QUICK, task="arc")))
    policy = ReachPolicy(tmp_path / "arc" / "policy.safetensors")
    figures = evaluate_tracking(policy, n_paths=2, seed=700, settle_steps=5)
    assert figures["paths"] == 2 and figures["mean_tracking_error_cm"] > 0
    assert figures == evaluate_tracking(policy, n_paths=2, seed=700, settle_steps=5)  # same paths, same figures
    selection = select_best(tmp_path / "arc", n_goals=20, seed=700)
    assert selection["best"]["metric"] == "mean_tracking_error_cm"
    assert selection["shield"] == ShieldConfig().as_dict()  # scored as `follow` runs by default
    assert "paths_penetrating_obstacle" in selection["best"]
