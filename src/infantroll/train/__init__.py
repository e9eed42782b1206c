"""Training: SB3 PPO over the rolling task into self-describing, resumable run folders."""

from infantroll.train.config import (
                                     PPO_PRESETS,
                                     GrowthConfig,
                                     PPOConfig,
                                     TrainConfig,
                                     load_config,
                                     make_config,
                                     ppo_preset,
                                     save_config,
)
from infantroll.train.run import (
    RunError,
    agent_class,
    make_agent,
    make_vec_env,
    resume,
    run_status,
    train,
)

__all__ = ["PPO_PRESETS", "GrowthConfig", "PPOConfig", "RunError", "TrainConfig",
           "agent_class", "load_config",
           "make_agent", "make_config", "make_vec_env", "ppo_preset", "resume", "run_status",
           "save_config", "train"]
