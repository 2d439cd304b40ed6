"""The command bridge: proportional joint-velocity commands within velocity and acceleration limits."""
import numpy as np
import pytest

from herd_robosuite.reach.bridge import BridgeLimits, CommandBridge, JointBackend, JointLayout, SimulatedBackend
from herd_robosuite.tasks.reach.env import ReachEnv


class RecordingBackend(JointBackend):
    """An ideal robot: integrates the commanded velocities exactly (for checking the command law)."""

    def __init__(self, q0):
        self.layout = JointLayout(nq=len(q0), nv=len(q0))
        self.q = np.array(q0, float)
        self.sent = []
        self.v = np.zeros(len(q0))

    def read_positions(self):
        return self.q.copy()

    def send_velocities(self, velocities):
        self.v = np.array(velocities, float)
        self.sent.append(self.v)

    def wait(self, seconds):
        self.q += self.v * seconds


def test_small_errors_give_proportional_commands():
    backend = RecordingBackend([0.0, 0.0])
    bridge = CommandBridge(backend, BridgeLimits(gain=4.0, max_velocity=10.0, max_acceleration=1e6, rate=100))
    v = bridge.velocity_for(np.array([0.05, -0.1]))
    assert np.allclose(v, [0.2, -0.4])


def test_velocity_and_acceleration_limits_hold_on_every_command():
    limits = BridgeLimits(gain=5.0, max_velocity=0.8, max_acceleration=4.0, rate=50)
    backend = RecordingBackend([0.0, 0.0, 0.0])
    bridge = CommandBridge(backend, limits)
    commands = bridge.hold(np.array([1.5, -2.0, 0.01]), seconds=4.0)
    assert np.abs(commands).max() <= 0.8 + 1e-12
    steps = np.diff(np.vstack([np.zeros(3), commands]), axis=0)
    assert np.abs(steps).max() <= 4.0 / 50 + 1e-12
    assert np.abs(commands[:, 0]).max() == pytest.approx(0.8)  # the far joint saturates
    assert np.allclose(backend.q, [1.5, -2.0, 0.01], atol=2e-3)  # and every joint arrives


def test_stop_ramps_down_within_the_acceleration_limit():
    limits = BridgeLimits(gain=5.0, max_velocity=1.0, max_acceleration=2.0, rate=100)
    backend = RecordingBackend([0.0])
    bridge = CommandBridge(backend, limits)
    bridge.hold(np.array([5.0]), seconds=1.0)
    assert bridge.last_velocity[0] == pytest.approx(1.0)
    n_before = len(backend.sent)
    bridge.stop()
    ramp = np.array(backend.sent[n_before - 1 :])[:, 0]
    assert np.abs(np.diff(ramp)).max() <= 2.0 / 100 + 1e-12 and ramp[-1] == 0.0


def test_simulated_kinova_reaches_joint_targets():
    env = ReachEnv(robot="kinova")
    env.reset(seed=0)
    backend = SimulatedBackend(env.model, env.data, list(env.arm.joints))
    bridge = CommandBridge(backend, BridgeLimits(gain=5.0, max_velocity=1.0, max_acceleration=5.0, rate=100))
    target = backend.read_positions() + np.array([0.3, -0.2, 0.25, 0.2, -0.3, 0.1, 0.4])
    commands = bridge.hold(target, seconds=2.5)
    assert np.abs(commands).max() <= 1.0 + 1e-12
    assert np.abs(backend.read_positions() - target).max() < 0.01
    assert backend.sim_time == pytest.approx(2.5, abs=0.01)


def test_ball_joint_error_is_a_rotation_vector():
    env = ReachEnv(robot="arm5", start_noise=0.0)
    env.reset(seed=0)
    backend = SimulatedBackend(env.model, env.data, list(env.arm.joints))
    layout = backend.layout
    assert (layout.nq, layout.nv, layout.balls) == (6, 5, ((0, 0),))
    q = backend.read_positions()
    velocity = np.array([0.0, 0.0, 0.5, 0.2, -0.1])
    target = layout.integrate(q, velocity, 1.0)
    assert np.allclose(layout.error(target, q), velocity, atol=1e-9)
    bridge = CommandBridge(backend, BridgeLimits(gain=5.0, max_velocity=1.5, max_acceleration=8.0, rate=100))
    bridge.hold(target, seconds=2.0)
    assert np.abs(layout.error(target, backend.read_positions())).max() < 0.01


def test_bad_limits_and_shapes_are_rejected():
    with pytest.raises(ValueError, match="max_velocity"):
        BridgeLimits(max_velocity=0.0)
    with pytest.raises(ValueError, match="shape"):
        JointLayout(nq=2, nv=2).error(np.zeros(3), np.zeros(2))
