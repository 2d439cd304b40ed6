"""NPG's pieces against independent computations: CG vs a direct solve, the
Fisher-vector product vs an explicit Fisher matrix, GAE vs hand-computed
numbers, policy files round-tripping and pickles refused."""
import pickle

import numpy as np
import pytest
import torch

from herd_robosuite.learning.actor import NumpyGaussianActor
from herd_robosuite.learning.baseline import ValueBaseline
from herd_robosuite.learning.cg import conjugate_gradient
from herd_robosuite.learning.gae import compute_gae
from herd_robosuite.learning.npg import NPG, fisher_vector_product
from herd_robosuite.learning.policies import GaussianMLPPolicy, load_policy, save_policy
from herd_robosuite.learning.rollout import Episode


def test_conjugate_gradient_matches_direct_solve():
    gen = torch.Generator().manual_seed(0)
    m = torch.randn(8, 8, generator=gen, dtype=torch.float64)
    a = m @ m.T + 0.5 * torch.eye(8, dtype=torch.float64)
    b = torch.randn(8, generator=gen, dtype=torch.float64)
    x = conjugate_gradient(lambda v: a @ v, b, iterations=8)  # exact after n steps
    assert torch.allclose(x, torch.linalg.solve(a, b), rtol=1e-7, atol=1e-9)
    # fewer iterations: an approximation that still reduces the residual a lot
    x3 = conjugate_gradient(lambda v: a @ v, b, iterations=3)
    assert torch.linalg.norm(a @ x3 - b) < 0.5 * torch.linalg.norm(b)


def test_conjugate_gradient_rejects_indefinite_matrix():
    a = torch.diag(torch.tensor([1.0, -1.0], dtype=torch.float64))
    with pytest.raises(ValueError, match="not positive definite"):
        conjugate_gradient(lambda v: a @ v, torch.tensor([0.0, 1.0], dtype=torch.float64))


def _explicit_fisher(policy: GaussianMLPPolicy, obs: torch.Tensor) -> torch.Tensor:
    """F = E_s[J_mu(s)^T diag(1/sigma^2) J_mu(s)] for the mean's parameters and
    2 I for the log-std (no cross terms): the Fisher matrix of a diagonal
    Gaussian with state-independent log-std, written out by hand. The policy's
    parameter vector lists log_std first, then the mean network."""
    names = [name for name, _ in policy.named_parameters()]
    assert names[0] == "log_std" and all(n.startswith("mean_net.") for n in names[1:])
    mean_params = list(policy.mean_net.parameters())
    n_mean = sum(p.numel() for p in mean_params)
    a = policy.act_dim
    fisher = torch.zeros(a + n_mean, a + n_mean, dtype=torch.float64)
    inv_var = torch.exp(-2 * policy.log_std.detach())
    for s in obs:
        mu = policy(s[None])[0]
        rows = []
        for k in range(policy.act_dim):
            grads = torch.autograd.grad(mu[k], mean_params, retain_graph=True)
            rows.append(torch.cat([g.reshape(-1) for g in grads]))
        jac = torch.stack(rows)  # (act_dim, n_mean)
        fisher[a:, a:] += jac.T @ torch.diag(inv_var) @ jac
    fisher[a:, a:] /= len(obs)
    fisher[:a, :a] = 2.0 * torch.eye(a, dtype=torch.float64)
    return fisher


def test_fisher_vector_product_matches_explicit_fisher():
    policy = GaussianMLPPolicy(3, 2, hidden_sizes=(4,), normalize_obs=False, seed=0)
    with torch.no_grad():
        policy.log_std.copy_(torch.tensor([-0.3, 0.2]))
        policy.mean_net[-1].weight.mul_(50.0)  # undo the small init so every block matters
    obs = torch.randn(6, 3, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    with torch.no_grad():
        old_mean = policy(obs)
    old_log_std = policy.log_std.detach().clone()
    fisher = _explicit_fisher(policy, obs)
    damping = 1e-4
    n = fisher.shape[0]
    gen = torch.Generator().manual_seed(2)
    for _ in range(3):
        v = torch.randn(n, generator=gen, dtype=torch.float64)
        fvp = fisher_vector_product(policy, obs, old_mean, old_log_std, v, damping)
        assert torch.allclose(fvp, fisher @ v + damping * v, rtol=1e-8, atol=1e-10)


def test_gae_truncation_bootstraps_and_termination_does_not():
    rewards, values, gamma, lam = [1.0, 2.0, 3.0], [0.5, 0.4, 0.3], 0.9, 0.8
    # deltas: 1 + .9*.4 - .5 = .86; 2 + .9*.3 - .4 = 1.87; last: 3 + .9*V(s_T) - .3
    adv_trunc, ret_trunc = compute_gae(rewards, values, last_value=2.0, terminated=False, gamma=gamma, gae_lambda=lam)
    assert np.allclose(adv_trunc, [4.5392, 5.11, 4.5])  # last delta 3 + 1.8 - .3 = 4.5
    assert np.allclose(ret_trunc, adv_trunc + np.array(values))
    adv_term, _ = compute_gae(rewards, values, last_value=2.0, terminated=True, gamma=gamma, gae_lambda=lam)
    assert np.allclose(adv_term, [3.60608, 3.814, 2.7])  # last delta 3 - .3 = 2.7, V(s_T) ignored
    # gamma = lambda = 1: lambda-returns are the rewards-to-go (+ V(s_T) when truncated)
    _, ret = compute_gae(rewards, values, last_value=2.0, terminated=False, gamma=1.0, gae_lambda=1.0)
    assert np.allclose(ret, [8.0, 7.0, 5.0])


def test_gae_rejects_mismatched_inputs():
    with pytest.raises(ValueError, match="equal length"):
        compute_gae([1.0, 2.0], [0.0], last_value=0.0, terminated=True)


def _episode(terminated: bool) -> Episode:
    obs = np.array([[0.0, 1.0], [0.5, 0.5], [1.0, 0.0]])
    return Episode(index=0, seed=0, obs=obs, actions=np.zeros((3, 1)), rewards=np.array([1.0, 1.0, 1.0]),
                   final_obs=np.array([1.5, -0.5]), terminated=terminated, truncated=not terminated)


def test_npg_batch_bootstraps_the_time_limit():
    policy = GaussianMLPPolicy(2, 1, seed=0)
    baseline = ValueBaseline(2, time_scale=200.0, seed=0)
    npg = NPG(policy, baseline, gamma=0.9, gae_lambda=0.8)
    truncated, terminated = npg.build_batch([_episode(False)]), npg.build_batch([_episode(True)])
    v_final = baseline.predict(np.array([[1.5, -0.5]]), np.array([3]))[0]
    assert abs(v_final) > 1e-3
    assert np.allclose(truncated.advantages - terminated.advantages, 0.9 * v_final * (0.9 * 0.8) ** np.arange(2, -1, -1))


def test_npg_step_has_the_normalised_size():
    """sqrt(delta / g^T F^-1 g) scaling moves the policy by KL ~ delta / 2 (second order)."""
    rng = np.random.default_rng(0)
    policy = GaussianMLPPolicy(4, 2, seed=0)
    baseline = ValueBaseline(4, time_scale=50.0, seed=0)
    episodes = []
    for i in range(4):
        obs = rng.standard_normal((50, 4))
        actions = policy.act(obs, rng=rng)
        rewards = -np.sum((actions - obs[:, :2]) ** 2, axis=1)
        episodes.append(Episode(index=i, seed=i, obs=obs, actions=actions, rewards=rewards, final_obs=obs[-1],
                                terminated=False, truncated=True))
    delta = 1e-3
    stats = NPG(policy, baseline, step_size=delta).update(episodes)
    assert stats["surrogate_after"] > stats["surrogate_before"]
    assert 0.35 * delta < stats["kl"] < 0.65 * delta


def test_log_prob_matches_torch_distribution_and_numpy_actor_matches_policy():
    policy = GaussianMLPPolicy(5, 3, seed=3)
    policy.update_normalizer(np.random.default_rng(0).normal(2.0, 3.0, (100, 5)))
    with torch.no_grad():
        policy.log_std.copy_(torch.tensor([-0.5, 0.0, 0.4]))
    obs = torch.randn(7, 5, dtype=torch.float64)
    act = torch.randn(7, 3, dtype=torch.float64)
    reference = torch.distributions.Normal(policy(obs), torch.exp(policy.log_std)).log_prob(act).sum(-1)
    assert torch.allclose(policy.log_prob(obs, act), reference)
    actor = NumpyGaussianActor.from_params(policy.actor_params())
    assert np.allclose(actor.mean_action(obs.numpy()), policy(obs).detach().numpy(), atol=1e-12)


def test_log_std_is_clamped_from_below():
    policy = GaussianMLPPolicy(2, 2, init_log_std=-5.0)
    assert torch.all(policy.log_std >= -3.0)


def test_initial_log_std_per_action_dimension():
    policy = GaussianMLPPolicy(2, 3, init_log_std=[-2.0, -1.0, 0.5])
    assert policy.log_std.tolist() == [-2.0, -1.0, 0.5]
    with pytest.raises(ValueError, match="3 finite numbers"):
        GaussianMLPPolicy(2, 3, init_log_std=[-1.0, 0.0])
    with pytest.raises(ValueError, match="3 finite numbers"):
        GaussianMLPPolicy(2, 3, init_log_std=float("nan"))


def test_policy_save_load_round_trip(tmp_path):
    policy = GaussianMLPPolicy(4, 2, hidden_sizes=(8, 6), observation_layout=[("qpos", 3), ("goal", 1)],
                               action_layout=[("arm", 1), ("grip", 1)], seed=5)
    policy.update_normalizer(np.random.default_rng(1).normal(1.0, 2.0, (64, 4)))
    path = tmp_path / "policy.safetensors"
    save_policy(policy, path, extra={"command": "herd train ...", "seed": 5})
    loaded = load_policy(path)
    obs = torch.randn(10, 4, dtype=torch.float64)
    assert torch.equal(loaded(obs), policy(obs))
    assert torch.equal(loaded.obs_mean, policy.obs_mean) and torch.equal(loaded.log_std, policy.log_std)
    assert loaded.observation_layout == [["qpos", 3], ["goal", 1]] and loaded.hidden_sizes == (8, 6)
    assert loaded.saved_extra["seed"] == 5


def test_loading_refuses_pickles_and_foreign_files(tmp_path):
    policy = GaussianMLPPolicy(3, 1)
    torch_file = tmp_path / "policy.pt"
    torch.save(policy.state_dict(), torch_file)
    with pytest.raises(ValueError, match="refusing to unpickle"):
        load_policy(torch_file)
    pickle_file = tmp_path / "policy.pkl"
    pickle_file.write_bytes(pickle.dumps(policy))
    with pytest.raises(ValueError, match="refusing to unpickle"):
        load_policy(pickle_file)
    junk = tmp_path / "junk.safetensors"
    junk.write_bytes(b"not a tensor file at all")
    with pytest.raises(ValueError, match="not a safetensors"):
        load_policy(junk)
    with pytest.raises(FileNotFoundError):
        load_policy(tmp_path / "missing.safetensors")


def test_baseline_fit_reduces_error():
    rng = np.random.default_rng(0)
    obs = rng.standard_normal((400, 3))
    t = np.tile(np.arange(100), 4)
    returns = 50.0 + 20.0 * obs[:, 0] - 0.3 * t
    baseline = ValueBaseline(3, time_scale=100.0, epochs=30, seed=0)
    stats = baseline.fit(obs, t, returns)
    assert stats["value_error_after"] < 0.2 < stats["value_error_before"]


def test_normalizer_update_preserves_the_policy_and_the_value():
    rng = np.random.default_rng(0)
    policy = GaussianMLPPolicy(3, 2, seed=0)
    with torch.no_grad():
        policy.mean_net[-1].weight.mul_(100.0)
    probe = torch.as_tensor(rng.normal(0.5, 0.5, (20, 3)))
    policy.update_normalizer(rng.normal(0.0, 2.0, (200, 3)))  # the first batch sets the statistics outright
    before = policy(probe).detach().clone()
    policy.update_normalizer(rng.normal(0.5, 0.5, (200, 3)))
    assert not torch.allclose(policy.obs_mean, torch.zeros(3, dtype=torch.float64))
    assert torch.allclose(policy(probe), before, atol=1e-10)  # same function, new parametrisation
    baseline = ValueBaseline(3, time_scale=10.0, epochs=0, seed=0)
    baseline.fit(rng.normal(0.0, 1.0, (50, 3)), np.arange(50), rng.normal(0.0, 1.0, 50))
    t = np.arange(20)
    v_before = baseline.predict(probe.numpy(), t)
    baseline.fit(rng.normal(3.0, 2.0, (50, 3)), np.arange(50), rng.normal(10.0, 3.0, 50))  # epochs=0: rescale only
    assert np.allclose(baseline.predict(probe.numpy(), t), v_before, atol=1e-9)
