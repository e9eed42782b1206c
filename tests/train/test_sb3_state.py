import numpy as np

from infantroll.train import sb3_state


def test_the_adapter_reads_and_writes_the_fields_sb3s_ppo_keeps():
    """On a real SB3 PPO object: what the adapter writes is what SB3 reads back."""
    import gymnasium as gym
    from stable_baselines3 import PPO

    agent = PPO("MlpPolicy", gym.make("Pendulum-v1"), n_steps=64, batch_size=32, seed=0)
    obs, starts = np.ones((1, 3), dtype=np.float32), np.array([True])
    sb3_state.set_rollout_start(agent, obs, starts)
    assert agent._last_obs is obs and agent._last_episode_starts is starts
    assert sb3_state.last_obs(agent) is obs and sb3_state.last_episode_starts(agent) is starts
    sb3_state.set_n_updates(agent, 7)
    assert sb3_state.n_updates(agent) == 7 == agent._n_updates
    sb3_state.set_progress_remaining(agent, 0.25)
    assert agent._current_progress_remaining == 0.25
