"""WarpWorlds on Warp's CPU device against RollEnv: 2 worlds at each of 3 and 9 months.

One module-scoped run feeds the same recorded controls (uniform in [-1, 1], seed
``CONTROL_SEED``) to WarpWorlds and to one RollEnv per world for ``STEPS`` control steps,
recording the largest differences; the tests assert them against float32 tolerances.

Why these controls: MuJoCo Warp is float32, CPU MuJoCo float64. Positions agree to ~1e-5
rad until a contact starts in one simulator a step before the other (a hand reaching the
floor with a gap of a few micrometres); from there the two trajectories are different
but equally valid solutions and drift apart chaotically. Under uniform random commands
that happened in about one world in eight per 100 steps (control seeds 0-7 on this
version stack, pinned in pyproject's ``gpu`` extra). The recorded controls here are a
sequence with no such event in these four worlds, so the comparison tests the physics,
task and observation code, not the chaos; both simulators are deterministic on the CPU.

The first run compiles Warp's kernels (~1-2 min on 2 cores; cached in ~/.cache/warp).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco_warp", reason='MuJoCo Warp not installed (pip install -e ".[gpu]")')

import torch  # noqa: E402

from infantroll.env.config import RollConfig  # noqa: E402
from infantroll.env.roll import RollEnv  # noqa: E402
from infantroll.env.warp import WarpWorlds  # noqa: E402
from infantroll.env.warp.body import write_state  # noqa: E402

AGES = (3.0, 9.0)
N_ENVS = 2
SEEDS = (10, 20)
STEPS = 100
CONTROL_SEED = 3
#: Largest allowed |Warp - CPU MuJoCo| per observation block over all steps (measured
#: with these controls from the device-settled starts: motor_torque 2.4e-7, limits 6.6e-4,
#: qpos 8.3e-5, qvel 5.0e-3, torques 8.7e-3, accelerometer 3.2e-3, gyro 1.9e-4). The limit
#: signal is the hinge angle scaled by 1/0.035; joint torques and the accelerometer see
#: contact forces.
OBS_TOL = {"ctrl": 0.0, "motor_torque": 1e-6, "limits": 5e-3, "qpos": 5e-4, "qvel": 2e-2,
           "torques": 3e-2, "accelerometer": 2e-2, "gyro": 2e-3}
#: Final state after STEPS control steps (measured: qpos 8.0e-5 rad, qvel 5.3e-4 rad/s,
#: sensordata 5.4e-4).
QPOS_TOL, QVEL_TOL, SENSOR_TOL = 5e-4, 5e-3, 5e-3
#: Per-step reward (measured 1.3e-5; rewards are ~0.1-0.5 a step here).
REWARD_TOL = 1e-4
#: An episode's start (settled on Warp in float32) against RollEnv's reset with the same
#: seed, over 12 starts (episodes 1-3 of these four worlds; measured: qpos 8.9e-6 rad,
#: qvel 2.2e-4 rad/s, observation 4.2e-4 (the accelerometer), rho 6.6e-8).
START_QPOS_TOL, START_QVEL_TOL, START_OBS_TOL, START_RHO_TOL = 5e-5, 1e-3, 2e-3, 5e-7


def start_error(worlds: WarpWorlds, k: int, i: int, obs: np.ndarray, env: RollEnv,
                ref_obs: np.ndarray) -> np.ndarray:
    """|Warp - RollEnv| of world (k, i)'s start just taken: max over qpos, qvel, obs, rho."""
    physics = worlds.get_model_state(k)["physics"][i]
    nq, nv = env.model.nq, env.model.nv
    return np.array([np.abs(physics[:nq] - env.data.qpos).max(),
                     np.abs(physics[nq:nq + nv] - env.data.qvel).max(),
                     np.abs(obs - ref_obs).max(), abs(float(worlds._rho[k, i]) - env._rho)])


START_TOL = np.array([START_QPOS_TOL, START_QVEL_TOL, START_OBS_TOL, START_RHO_TOL])


@pytest.fixture(scope="module")
def run() -> dict:
    configs = [RollConfig(body_age=a) for a in AGES]
    worlds = WarpWorlds(configs, N_ENVS, device="cpu")
    envs = [[RollEnv(**c.to_dict()) for _ in range(N_ENVS)] for c in configs]
    worlds.seed(list(SEEDS))
    obs = worlds.reset().numpy()
    ref = np.stack([np.stack([envs[k][i].reset(seed=SEEDS[k] + i)[0] for i in range(N_ENVS)])
                    for k in range(len(AGES))])
    out = {"start": np.max([start_error(worlds, k, i, obs[k, i], envs[k][i], ref[k, i])
                            for k in range(len(AGES)) for i in range(N_ENVS)], axis=0),
           "obs": dict.fromkeys(OBS_TOL, 0.0),
           "reward": 0.0, "done_mismatch": 0, "obs_shape": obs.shape}
    controls = np.random.default_rng(CONTROL_SEED).uniform(
        -1, 1, (STEPS, len(AGES), N_ENVS, worlds.nu)).astype(np.float32)
    lay = worlds.obs_layout
    for t in range(STEPS):
        if t == STEPS - 10:
            out["mid_state"] = worlds.get_state()
        o, r, d, infos = worlds.step(torch.as_tensor(controls[t]))
        assert o.dtype == torch.float32 and r.shape == (len(AGES), N_ENVS)
        o, r, d = o.numpy(), r.numpy(), d.numpy()
        for k in range(len(AGES)):
            for i in range(N_ENVS):
                ro, rr, term, trunc, _ = envs[k][i].step(controls[t, k, i])
                for block in OBS_TOL:
                    diff = np.abs(o[k, i][lay[block]] - ro[lay[block]]).max()
                    out["obs"][block] = max(out["obs"][block], float(diff))
                out["reward"] = max(out["reward"], abs(float(r[k, i]) - rr))
                out["done_mismatch"] += int(bool(d[k, i]) != (term or trunc))
                assert bool(d[k, i]) == bool(infos[k][i]), "infos only at an episode's end"
    state = worlds.get_state()
    out["final"] = {"qpos": 0.0, "qvel": 0.0, "sensordata": 0.0}
    for k in range(len(AGES)):
        for i in range(N_ENVS):
            data, model = envs[k][i].data, envs[k][i].model
            physics = state["models"][k]["physics"][i]
            body = worlds._bodies[k]
            sensors = body.views["sensordata"][body.members.index(k) * N_ENVS + i].numpy()
            for name, diff in (("qpos", physics[:model.nq] - data.qpos),
                               ("qvel", physics[model.nq:model.nq + model.nv] - data.qvel),
                               ("sensordata", sensors - data.sensordata)):
                out["final"][name] = max(out["final"][name], float(np.abs(diff).max()))
    out["end_state"], out["end_obs"] = state, o
    out["worlds"], out["controls"] = worlds, controls
    print("Warp vs CPU MuJoCo, max |diff|:", out["final"], out["obs"], "reward", out["reward"],
          "start (qpos, qvel, obs, rho)", out["start"])
    return out


def test_reset_is_rolls_reset_to_float32(run: dict) -> None:
    assert run["obs_shape"] == (len(AGES), N_ENVS, 311)
    assert (run["start"] <= START_TOL).all(), run["start"]


def test_state_after_100_steps_matches_cpu_mujoco(run: dict) -> None:
    final = run["final"]
    assert final["qpos"] <= QPOS_TOL, final
    assert final["qvel"] <= QVEL_TOL, final
    assert final["sensordata"] <= SENSOR_TOL, final


def test_observation_blocks_match_at_every_step(run: dict) -> None:
    for block, tol in OBS_TOL.items():
        assert run["obs"][block] <= tol, (block, run["obs"][block])


def test_rewards_and_terminations_match_at_every_step(run: dict) -> None:
    assert run["reward"] <= REWARD_TOL
    assert run["done_mismatch"] == 0


def test_set_state_continues_identically(run: dict) -> None:
    worlds, controls = run["worlds"], run["controls"]
    worlds.set_state(run["mid_state"])
    for t in range(STEPS - 10, STEPS):
        obs = worlds.step(torch.as_tensor(controls[t]))[0].numpy()
    again = worlds.get_state()
    np.testing.assert_array_equal(obs, run["end_obs"])
    for k in range(len(AGES)):
        for key in ("physics", "rho", "steps", "episode_return", "rng_state"):
            np.testing.assert_array_equal(again["models"][k][key],
                                          run["end_state"]["models"][k][key])


def test_buffer_overflow_fails_in_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    import infantroll.env.warp.body as warp_body

    # A lying infant has 3-9 contacts and 75-90 constraint rows.
    monkeypatch.setattr(warp_body, "buffer_sizes", lambda model: (2, 40))
    worlds = WarpWorlds([RollConfig(body_age=9.0)], 1, device="cpu")
    # the first starts are settled on the device, so the first reset already overflows
    with pytest.raises(RuntimeError, match=r"buffer overflow .* nconmax=2, njmax=40") as err:
        worlds.reset()
    assert "\n" not in str(err.value)
    with pytest.raises(RuntimeError, match=r"buffer overflow .* nconmax=2, njmax=40"):
        worlds.step(np.zeros((1, 1, worlds.nu), dtype=np.float32))


def test_unsupported_setting_fails_in_one_line() -> None:
    with pytest.raises(ValueError, match=r"ppo.backend='warp': .*env\.touch"):
        WarpWorlds([RollConfig(touch="segments")], 1, device="cpu")


def test_finished_episodes_auto_reset_as_rollenv() -> None:
    """SB3 auto-reset: terminal observation and episode stats in infos, new start in obs."""
    configs = [RollConfig(body_age=a, max_steps=5) for a in AGES]
    worlds = WarpWorlds(configs, 1, device="cpu")
    envs = [RollEnv(**c.to_dict()) for c in configs]
    worlds.seed([3, 4])
    worlds.reset()
    for k, env in enumerate(envs):
        env.reset(seed=3 + k)
    controls = np.random.default_rng(0).uniform(-1, 1, (12, len(AGES), 1, worlds.nu))
    returns = np.zeros(len(AGES))
    ends = 0
    for t in range(12):
        obs, rewards, dones, infos = worlds.step(controls[t].astype(np.float32))
        for k, env in enumerate(envs):
            ref_obs, ref_reward, term, trunc, _ = env.step(controls[t, k, 0].astype(np.float32))
            returns[k] += ref_reward
            assert bool(dones[k, 0]) == (term or trunc) == ((t + 1) % 5 == 0)
            if not dones[k, 0]:
                continue
            ends += 1
            info = infos[k][0]
            assert info["episode"]["l"] == 5 and info["TimeLimit.truncated"]
            assert not info["is_success"] and info["body_age"] == AGES[k]
            assert abs(info["episode"]["r"] - returns[k]) <= 5 * REWARD_TOL
            terminal = info["terminal_observation"]
            assert np.abs(terminal[worlds.obs_layout["qpos"]]
                          - ref_obs[worlds.obs_layout["qpos"]]).max() <= OBS_TOL["qpos"]
            # episodes 2 and 3 start where RollEnv's do (its RNG continued), to float32
            error = start_error(worlds, k, 0, obs[k, 0].numpy(), env, env.reset()[0])
            assert (error <= START_TOL).all(), (t, k, error)
            returns[k] = 0.0
    assert ends == 2 * len(AGES)
    # one world per body: every take leaves a quarter of the pool stale, so each end
    # refilled at once after its take (two refills in reset, one per end), none waited
    assert [(b.refills, b.sync_refills) for b in worlds._bodies] == [(4, 0), (4, 0)]


def _pool_row(worlds: WarpWorlds, row: int) -> list[np.ndarray]:
    """Everything a pool row holds: pre-settle state, settled state, observation, rho."""
    body = worlds._bodies[0]
    return [body.presettle[row].copy(), body.pool_obs[row].numpy().copy(),
            body.pool_rho[row:row + 1].numpy().copy(),
            *(body.pool_views[name][row].numpy().copy()
              for name in ("qpos", "qvel", "act", "qacc_warmstart", "time", "sensordata"))]


def _pool_worlds() -> WarpWorlds:
    """Three models of one 9-month body (one world each) ending after 2, 3 and 1000 steps,
    refilled when 2 of the 3 pool rows are stale."""
    configs = [RollConfig(body_age=9.0, max_steps=m) for m in (2, 3, 1000)]
    worlds = WarpWorlds(configs, 1, device="cpu")
    assert len(worlds._bodies) == 1 and worlds._bodies[0].refill_at == 1  # ceil(3 / 4)
    worlds._bodies[0].refill_at = 2
    return worlds


def test_pool_refills_keep_fresh_rows_and_wait_for_stale_ones_and_resume_exactly() -> None:
    """The pool's two refill paths, RollEnv's RNG order, and exact resume across both.

    Model 0 ends at steps 2, 4, 6, model 1 at 3 and 6, model 2 never. Step 2: model 0
    takes its start (1 row stale, no refill). Step 3: model 1 takes (2 stale): a refill
    by threshold, while model 2's row is fresh. Step 6: model 0's row is stale (taken at
    4), so the refill runs before its take (synchronous), and after both takes another
    by threshold.
    """
    seeds = [41, 52, 63]
    worlds = _pool_worlds()
    envs = [RollEnv(**c.to_dict()) for c in worlds.configs]
    worlds.seed(seeds)
    worlds.reset()
    for k, env in enumerate(envs):
        env.reset(seed=seeds[k])
    body = worlds._bodies[0]
    assert (body.refills, body.sync_refills) == (2, 0)
    untouched = _pool_row(worlds, 2)
    controls = np.random.default_rng(5).uniform(-1, 1, (6, 3, 1, worlds.nu)).astype(np.float32)
    ends = {2: [0], 3: [1], 4: [0], 6: [0, 1]}
    refills = {1: (2, 0), 2: (2, 0), 3: (3, 0), 4: (3, 0), 5: (3, 0), 6: (5, 1)}
    observed, worst = [], np.zeros(4)
    for t in range(1, 7):
        if t == 3:
            mid = worlds.get_state()
        obs, _, dones, infos = worlds.step(controls[t - 1])
        observed.append(obs.numpy())
        assert [k for k in range(3) if dones[k, 0]] == ends.get(t, []), t
        assert (body.refills, body.sync_refills) == refills[t], t
        for k in ends.get(t, []):
            # model k's next start is RollEnv's next reset (same seed, same draws)
            error = start_error(worlds, k, 0, obs[k, 0].numpy(), envs[k], envs[k].reset()[0])
            worst = np.maximum(worst, error)
        for a, b in zip(_pool_row(worlds, 2), untouched, strict=True):
            np.testing.assert_array_equal(a, b)  # a fresh row is recomputed bit for bit
    assert (worst <= START_TOL).all(), worst
    end = worlds.get_state()
    # resume from step 2's state in new worlds: the pool is settled again from the saved
    # pre-settle states (model 0's row saved stale), and both refill paths run the same
    again = _pool_worlds()
    again.set_state(mid)
    for t in range(3, 7):
        obs = again.step(controls[t - 1])[0].numpy()
        np.testing.assert_array_equal(obs, observed[t - 1])
    assert (again._bodies[0].refills, again._bodies[0].sync_refills) == (3, 1)
    for saved, resumed in zip(end["models"], again.get_state()["models"], strict=True):
        for key, value in saved.items():
            np.testing.assert_array_equal(resumed[key], value, err_msg=key)


def test_a_missing_cuda_device_fails_in_one_line() -> None:
    import warp as wp

    if wp.is_cuda_available():
        pytest.skip("this machine has a CUDA device")
    with pytest.raises(RuntimeError, match=r"warp_device='cuda'.*use ppo.warp_device=cpu") as err:
        WarpWorlds([RollConfig()], 1, device="cuda")
    assert "\n" not in str(err.value)


def test_one_step_from_cpu_mujocos_state_agrees_even_where_free_runs_part() -> None:
    """Teacher forcing under control seed 0, whose free run parts at a contact onset.

    Each control step starts Warp from CPU MuJoCo's state (rounded to float32), so the
    error cannot grow: what is left is one step's float32 and solver difference. Measured
    max over 60 steps: qpos 1.5e-5 rad, qvel 1.7e-3 rad/s, sensordata 5.8e-3; in the free
    run the 9-month world 1 jumped from 6e-5 to 9e-3 rad at step 41 and reached 0.65 rad.
    """
    configs = [RollConfig(body_age=a) for a in AGES]
    worlds = WarpWorlds(configs, N_ENVS, device="cpu")
    envs = [[RollEnv(**c.to_dict()) for _ in range(N_ENVS)] for c in configs]
    worlds.seed(list(SEEDS))
    worlds.reset()
    for k in range(len(AGES)):
        for i in range(N_ENVS):
            envs[k][i].reset(seed=SEEDS[k] + i)
    rng = np.random.default_rng(0)
    worst = np.zeros(3)
    for _ in range(60):
        controls = rng.uniform(-1, 1, (len(AGES), N_ENVS, worlds.nu)).astype(np.float32)
        for body in worlds._bodies:  # CPU MuJoCo's state in
            rows = [np.concatenate([d.qpos, d.qvel, d.act, d.qacc_warmstart, [d.time]])
                    for k in body.members for d in (env.data for env in envs[k])]
            write_state(body, torch.arange(len(rows)), np.stack(rows))
        worlds.step(torch.as_tensor(controls))
        for k in range(len(AGES)):
            body = worlds._bodies[worlds._where[k][0]]
            row = worlds._where[k][1] * N_ENVS
            for i in range(N_ENVS):
                envs[k][i].step(controls[k, i])
                data = envs[k][i].data
                worst = np.maximum(worst, [
                    np.abs(body.views[name][row + i].numpy() - getattr(data, name)).max()
                    for name in ("qpos", "qvel", "sensordata")])
    assert worst[0] <= 5e-5 and worst[1] <= 5e-3 and worst[2] <= 2e-2, worst


@pytest.mark.parametrize("field", ["qvel", "qpos"])
def test_a_world_with_a_non_finite_state_ends_as_a_termination_and_is_reset(field) -> None:
    """NaN written into one world's state (what a blown-up simulation leaves): that world's
    episode ends in that step, marked diverged and not truncated (so no trainer bootstraps
    from its NaN observation), with zero reward; it is reset from the pool and every
    observation, reward and the other worlds stay finite and unaffected."""
    worlds = WarpWorlds([RollConfig(body_age=9.0)], 3, device="cpu")
    worlds.seed([4])
    worlds.reset()
    body = worlds._bodies[0]
    zeros = torch.zeros((1, 3, worlds.nu))
    worlds.step(zeros)
    body.views[field][1, :3] = float("nan")
    obs, rewards, dones, infos = worlds.step(zeros)
    assert dones.tolist() == [[False, True, False]]
    info = infos[0][1]
    assert info["diverged"] and not info["TimeLimit.truncated"] and not info["is_success"]
    assert not np.isfinite(info["terminal_observation"]).all()  # what it must not value
    assert np.isfinite(info["episode"]["r"]) and np.isfinite(info["episode_stats"]["rho_max"])
    assert float(rewards[0, 1]) == 0.0 and torch.isfinite(rewards).all()
    assert torch.isfinite(obs).all()  # the reset world's new start
    assert worlds.divergences.tolist() == [[0, 1, 0]]
    for _ in range(5):
        obs, rewards, dones, infos = worlds.step(zeros)
        assert torch.isfinite(obs).all() and torch.isfinite(rewards).all()
        assert not dones.any()
    assert worlds.divergences.tolist() == [[0, 1, 0]]
