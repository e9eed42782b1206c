"""Shared renders for the rendering tests: each is made once, at thumbnail size."""

import mujoco
import numpy as np
import pytest

from infantroll.body.pose import infant_geoms, lowest_point
from infantroll.env import RollEnv
from infantroll.render import render_episode

SKIN = (0.94, 0.78, 0.66)
SUIT = (0.33, 0.55, 0.82)
SIZE = {"width": 160, "height": 120}


def colour_share(image, rgb, tol=0.035, min_sum=60):
    """Share of pixels whose chromaticity is within ``tol`` of ``rgb``'s.

    Chromaticity (r, g, b) / (r + g + b) ignores shading, so lit and shadowed skin
    both count while the grey floor (about 1/3, 1/3, 1/3) does not.
    """
    pixels = np.asarray(image, dtype=float)[..., :3]
    total = pixels.sum(axis=-1)
    chroma = pixels / np.maximum(total, 1.0)[..., None]
    target = np.asarray(rgb) / sum(rgb)
    near = (np.linalg.norm(chroma - target, axis=-1) < tol) & (total > min_sum)
    return float(near.mean())


def assert_shows_infant(image):
    pixels = np.asarray(image, dtype=float)
    assert pixels.var() > 100.0, "image is (nearly) blank"
    assert colour_share(image, SKIN) > 0.005, "no skin-coloured pixels"
    assert colour_share(image, SUIT) > 0.005, "no suit-coloured pixels"


def zero_policy(obs):
    return np.zeros(46)


class ForcedRoll:
    """Stand-in for a trained roller: turns the root about world x a few degrees a step.

    It drives rho through every key-frame threshold within 40 steps without training.
    """

    def __init__(self, env, deg_per_step=-5.0):
        self.env = env
        self.turn = np.zeros(4)
        mujoco.mju_axisAngle2Quat(self.turn, np.array([1.0, 0.0, 0.0]),
                                  np.deg2rad(deg_per_step))
        self.geoms = infant_geoms(env.model)

    def __call__(self, obs):
        model, data = self.env.model, self.env.data
        quat = data.qpos[3:7].copy()
        mujoco.mju_mulQuat(data.qpos[3:7], self.turn, quat)
        data.qvel[:] = 0.0
        mujoco.mj_kinematics(model, data)
        data.qpos[2] += 0.002 - lowest_point(model, data, self.geoms)
        return np.zeros(model.nu)


@pytest.fixture(scope="session")
def still_render(tmp_path_factory):
    """40 steps of zero action: only the start key frame is reached."""
    env = RollEnv(max_steps=40)
    try:
        yield render_episode(env, zero_policy, 1000, tmp_path_factory.mktemp("still"), **SIZE)
    finally:
        env.close()


@pytest.fixture(scope="session")
def forced_render(tmp_path_factory):
    """A forced roll seen from the top camera: every key frame is reached."""
    env = RollEnv(max_steps=40)
    try:
        yield render_episode(env, ForcedRoll(env), 1000, tmp_path_factory.mktemp("forced"),
                             camera="top", **SIZE)
    finally:
        env.close()
