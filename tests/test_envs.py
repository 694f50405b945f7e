"""The Gymnasium environments (``sailnmpc.envs``, extra ``[rl]``): Gymnasium's own checker,
determinism under ``reset(seed=...)``, the reward as the NMPC's stage cost, termination and
truncation, and the NMPC / PID policies reproducing ``sailnmpc run`` sample for sample."""

from __future__ import annotations

import math

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import sailnmpc.envs  # noqa: E402
from sailnmpc.analysis import tables  # noqa: E402
from sailnmpc.api import simulate_scenario, summarize  # noqa: E402
from sailnmpc.core.angles import wrap_angle  # noqa: E402
from sailnmpc.core.state import S  # noqa: E402
from sailnmpc.envs.observe import Obs  # noqa: E402
from sailnmpc.envs.policies import nmpc_policy, pid_policy  # noqa: E402
from sailnmpc.envs.task import task_scenario  # noqa: E402
from sailnmpc.scenarios import schema  # noqa: E402

COURSE, LINE = "sailnmpc/CourseKeeping-v0", "sailnmpc/LineFollowing-v0"
#: the comb cut to 100 s legs (east, north upwind, west): 300 s, 3000 samples
SHORT_COMB = {
    "scenario.duration_s": 300.0,
    "reference.legs[0].duration_s": 100.0,
    "reference.legs[1].duration_s": 100.0,
    "reference.legs[2].duration_s": 100.0,
}


@pytest.mark.parametrize("env_id", sorted(sailnmpc.envs.ENV_IDS))
@pytest.mark.parametrize("normalize", [False, True])
def test_gymnasium_env_checker_passes(env_id: str, normalize: bool) -> None:
    env = gymnasium.make(env_id, normalize_actions=normalize, randomize=True)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.action_space.shape == (2,)
    bound = 1.0 if normalize else math.radians(10.0)  # Table 1: 10 deg/s
    assert np.allclose(env.action_space.high, bound)


def _rollout(env, seed: int, steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    observations, rewards, flags = [obs], [], []
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        observations.append(obs)
        rewards.append(reward)
        flags.append((terminated, truncated))
        if terminated or truncated:
            obs, _ = env.reset()
            observations.append(obs)
    return np.array(observations), np.array(rewards), np.array(flags)


@pytest.mark.parametrize("env_id", sorted(sailnmpc.envs.ENV_IDS))
def test_same_seed_same_episode_for_500_steps(env_id: str) -> None:
    # 30 s episodes: the 500 steps cross an end and a reset with new draws
    a, b, c = (
        gymnasium.make(env_id, randomize=True, overrides={"scenario.duration_s": 30.0})
        for _ in range(3)
    )
    obs_a, rew_a, flags_a = _rollout(a, 7, 500)
    obs_b, rew_b, flags_b = _rollout(b, 7, 500)
    assert np.array_equal(obs_a, obs_b) and np.array_equal(rew_a, rew_b)
    assert np.array_equal(flags_a, flags_b)
    assert flags_a[:, 1].sum() >= 1  # truncated at 30 s, then reset
    obs_c, _, _ = _rollout(c, 8, 500)
    assert not np.array_equal(obs_a, obs_c)  # another seed: another wind and start heading


def test_reset_options_fix_the_wind_seed_and_the_start_heading() -> None:
    env = gymnasium.make(LINE, randomize=True).unwrapped
    plain = gymnasium.make(LINE).unwrapped  # the scenario's own run: wind seed 1
    obs, _ = env.reset(seed=5, options={"wind_seed": 1, "heading_deg": 45.0})
    ref, _ = plain.reset(seed=5)
    assert obs[S.PSI] == pytest.approx(math.radians(45.0)) and ref[S.PSI] == 0.0
    winds = [obs[Obs.WIND_SPEED]], [ref[Obs.WIND_SPEED]]
    for _ in range(20):
        winds[0].append(env.step(np.zeros(2))[0][Obs.WIND_SPEED])
        winds[1].append(plain.step(np.zeros(2))[0][Obs.WIND_SPEED])
    assert winds[0] == winds[1]  # the wind depends on its seed only
    obs, _ = env.reset(options={"wind_seed": 2})
    assert obs[Obs.WIND_SPEED] != winds[0][0]
    plain.reset(options={"wind_seed": 2})
    assert plain.reset()[0][Obs.WIND_SPEED] == winds[1][0]  # back to the scenario's seed
    with pytest.raises(ValueError, match="unknown \\['wind'\\]"):
        env.reset(options={"wind": 3})


def test_with_sensors_the_env_can_observe_the_estimate() -> None:
    sensed = {"sensors.preset": "typical", "scenario.duration_s": 5.0}
    env = gymnasium.make(LINE, overrides=sensed, observe_estimate=True).unwrapped
    truth = gymnasium.make(LINE, overrides=sensed).unwrapped
    obs, _ = env.reset(seed=3)
    truth.reset(seed=3)
    for _ in range(20):  # the same seeded run: the estimate's observation, the true one's
        obs = env.step(np.zeros(2))[0]
        true_obs = truth.step(np.zeros(2))[0]
        ep = env.episode
        np.testing.assert_array_equal(obs[: S.DR + 1], ep.estimate)
        assert obs[Obs.WIND_FROM] == ep.wind_estimate.from_rad
        np.testing.assert_array_equal(true_obs[: S.DR + 1], truth.episode.state)
    assert not np.array_equal(obs[: S.DR + 1], true_obs[: S.DR + 1])
    np.testing.assert_array_equal(env.episode.state, truth.episode.state)


def test_reward_is_minus_the_nmpc_stage_cost() -> None:
    env = gymnasium.make(LINE).unwrapped
    obs, _ = env.reset(seed=0)
    p, q = np.array(env.weights.P), np.array(env.weights.Q)
    assert p.tolist() == [5.0, 0.0, 0.0, 200.0, 5.0, 16.0, 0.0, 0.0]  # paper-comb [controller]
    rng = np.random.default_rng(1)
    for _ in range(50):
        action = rng.uniform(-0.2, 0.2, 2)
        nxt, reward, *_ = env.step(action)
        x = nxt[[S.U, S.V, S.P, S.R, S.PHI, S.PSI, S.DS, S.DR]]
        err = x - np.array([obs[Obs.U_D], 0, 0, 0, 0, obs[Obs.PSI_D], 0, 0])
        err[5] = wrap_angle(err[5])
        rates = np.clip(action, -math.radians(10.0), math.radians(10.0))
        assert reward == pytest.approx(-(p @ err**2 + q @ rates**2), rel=1e-12)
        obs = nxt


def test_capsize_terminates_and_costs_the_rest_of_the_episode() -> None:
    env = gymnasium.make(COURSE, overrides={"plant.capsize_deg": 5.0})
    env.reset(seed=0)
    terminated = False
    while not terminated:
        obs, reward, terminated, truncated, info = env.step(np.array([0.0, -0.1745]))
        assert not truncated
    assert info["outcome"] == "capsized" and "capsized at t = " in info["termination"], info
    left = env.unwrapped.steps - round(obs[Obs.T] / 0.1)
    assert reward < -left * 16.0 * math.pi**2  # at least the heading term of each sample left
    with pytest.raises(RuntimeError, match="reset"):
        env.unwrapped.step(np.zeros(2))


def test_truncates_at_the_scenario_duration() -> None:
    env = gymnasium.make(COURSE, overrides=["scenario.duration_s=2.5"])  # --set text form
    obs, _ = env.reset(seed=0)
    assert obs[Obs.T] == 0.0 and obs[Obs.PSI_D] == pytest.approx(math.radians(130.0))
    ends = []
    for _ in range(25):
        obs, _, terminated, truncated, info = env.step(np.zeros(2))
        ends.append((terminated, truncated))
    assert ends[-1] == (False, True) and not any(any(e) for e in ends[:-1])
    assert obs[Obs.T] == pytest.approx(2.5) and info["outcome"] == "completed"


def test_normalised_actions_are_the_physical_ones_scaled() -> None:
    phys = gymnasium.make(LINE).unwrapped
    norm = gymnasium.make(LINE, normalize_actions=True).unwrapped
    phys.reset(seed=0)
    norm.reset(seed=0)
    rng = np.random.default_rng(2)
    for _ in range(100):
        a = rng.uniform(-1.0, 1.0, 2)
        o1, r1, *_ = phys.step(a * phys.rate_max)
        o2, r2, *_ = norm.step(a)
        assert np.allclose(o1, o2, rtol=0, atol=1e-12) and r1 == pytest.approx(r2, abs=1e-9)


def test_task_checks_the_reference_kind_in_one_line() -> None:
    with pytest.raises(schema.ScenarioError) as err:
        task_scenario("course-keeping", "paper-comb")
    msg = str(err.value)
    assert msg.startswith("paper-comb: reference.kind:") and "\n" not in msg
    with pytest.raises(schema.ScenarioError, match="scenario.duration_sec"):
        task_scenario("course-keeping", None, {"scenario.duration_sec": 3.0})


def test_render_rgb_array_draws_the_boat() -> None:
    env = gymnasium.make(LINE, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    for _ in range(30):
        env.step(np.array([0.1, 0.1]))
    later = env.render()
    assert first.shape == later.shape == (400, 400, 3) and first.dtype == np.uint8
    assert first.std() > 0 and not np.array_equal(first, later)
    env.close()


def test_sync_vector_env_steps_each_env_as_alone() -> None:
    kwargs = {"randomize": True, "overrides": {"scenario.duration_s": 5.0}}
    vec = gymnasium.make_vec(COURSE, num_envs=2, vectorization_mode="sync", **kwargs)
    single = gymnasium.make(COURSE, **kwargs)
    obs, _ = vec.reset(seed=[3, 4])
    alone, _ = single.reset(seed=4)
    assert np.array_equal(obs[1], alone)
    actions = np.tile([0.05, -0.05], (2, 1))
    for _ in range(10):
        obs, rewards, *_ = vec.step(actions)
        alone, reward, *_ = single.step(actions[1])
    assert np.array_equal(obs[1], alone) and rewards[1] == reward
    vec.close()


def test_vector_entry_point_steps_each_env_as_alone_and_autoresets() -> None:
    kwargs = {"randomize": True, "overrides": {"scenario.duration_s": 2.0}}  # 20 steps
    vec = gymnasium.make_vec(COURSE, num_envs=3, **kwargs)
    assert type(vec).__name__ == "SailVectorEnv"
    singles = [gymnasium.make(COURSE, **kwargs) for _ in range(3)]
    obs, _ = vec.reset(seed=10)
    alone = [env.reset(seed=10 + i)[0] for i, env in enumerate(singles)]
    assert np.array_equal(obs, np.array(alone))
    rng = np.random.default_rng(3)
    ended = [False] * 3
    for _ in range(45):  # two ends and the resets after them
        actions = rng.uniform(-0.17, 0.17, (3, 2))
        obs, rewards, terminated, truncated, _ = vec.step(actions)
        for i, env in enumerate(singles):
            if ended[i]:  # next-step autoreset: the action is ignored
                alone_i, reward, term, trunc = env.reset()[0], 0.0, False, False
            else:
                alone_i, reward, term, trunc, _ = env.step(actions[i])
            ended[i] = term or trunc
            assert np.array_equal(obs[i], alone_i) and rewards[i] == reward
            assert (terminated[i], truncated[i]) == (term, trunc)
    vec.close()


def _episode(env, policy) -> dict:
    obs, _ = env.reset(seed=0)
    policy.reset()
    done = False
    while not done:
        obs, _, terminated, truncated, _ = env.step(policy(obs))
        done = terminated or truncated
    return env.unwrapped.episode_metrics()


def _assert_reproduces(env, policy, controller_section) -> None:
    metrics = _episode(env, policy)
    u = env.unwrapped
    run = simulate_scenario(u.scenario, u.base_dir, controller_section)
    expected = summarize(u.scenario, run)["metrics"]
    assert tables.run_tables(metrics, {}) == tables.run_tables(expected, {})
    logged = u.episode_result()
    state_cols = [c for c in run.columns if c not in ("solve_time_s", "solver_status", "cost")]
    for col in state_cols:
        if col != "iterations":
            assert np.array_equal(logged[col], run[col], equal_nan=True), col


def test_nmpc_policy_reproduces_sailnmpc_run_on_a_short_comb() -> None:
    env = gymnasium.make(LINE, scenario="paper-comb", overrides=SHORT_COMB, record=True)
    _assert_reproduces(env, nmpc_policy(env), None)


def test_nmpc_policy_reproduces_sailnmpc_run_in_a_current() -> None:
    """The current reaches the NMPC through the observation (entries CURRENT_NORTH/EAST)."""
    legs = {f"reference.legs[{i}].duration_s": 40.0 for i in range(3)}
    sea = {"current.kind": "constant", "current.speed_mps": 0.2, "current.towards_deg": 135.0}
    overrides = {"scenario.duration_s": 120.0, "guidance.target_fraction": 0.9, **legs, **sea}
    env = gymnasium.make(LINE, scenario="paper-comb", overrides=overrides, record=True)
    obs, _ = env.reset(seed=0)
    east = 0.2 * math.sin(math.radians(135.0))
    assert obs[Obs.CURRENT_EAST] == pytest.approx(east) == -obs[Obs.CURRENT_NORTH]
    _assert_reproduces(env, nmpc_policy(env), None)


def test_pid_policy_reproduces_the_pid_run() -> None:
    env = gymnasium.make(COURSE, scenario="paper-constant-wind", record=True)
    policy = pid_policy(env)
    section = env.unwrapped.scenario.compare.controllers[2]  # Table 2 PID
    assert isinstance(section, schema.PidSection)
    _assert_reproduces(env, policy, section)


@pytest.mark.slow
def test_nmpc_policy_reproduces_sailnmpc_run_on_the_full_comb() -> None:
    env = gymnasium.make(LINE, scenario="paper-comb", record=True)
    _assert_reproduces(env, nmpc_policy(env), None)
