"""Navigation agents (Sec. 5): a batched panoramic environment over the navigation graphs
(`env`), the navigator of Sec. 5.1 built from the pre-training encoders (`navigator`), the
learning rules (`losses`), rollouts (`rollout`) and the Speaker-Follower and RCM trainers on
the shared runtime (`trainer`, configured by `config.AgentConfig`).

    python -m altr.agents train --agent sf|rcm --warm-start none|language|visual|both \\
        [--pretrained RUN_DIR] --scale S --data-dir D --out RUN
    python -m altr.agents evaluate RUN --split val_seen|val_unseen|test --data-dir D --results FILE
"""

from altr.agents.config import AGENTS, PRESETS, WARM_STARTS, AgentConfig
from altr.agents.env import STOP, Episode, Observation, PanoramicEnv
from altr.agents.navigator import Navigator, NavigatorConfig

__all__ = ["AGENTS", "PRESETS", "STOP", "WARM_STARTS", "AgentConfig", "Episode", "Navigator", "NavigatorConfig",
           "Observation", "PanoramicEnv"]
