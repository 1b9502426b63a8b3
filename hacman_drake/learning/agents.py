"""Which learner, policy, replay layout and env options a config's method needs, decided once.

HACMan and its ablations (algo.contact_mode "point") run HybridTD3 / HybridPolicy on the env as it
is; the baselines ("regress", "none") run ContinuousTD3 / ContinuousPolicy on the env's action mode
of the same name, with the state observation when obs.input is "state" (paper App. B).
"""

from __future__ import annotations

import numpy as np
import torch

from hacman_drake.learning.configs import Config


def is_baseline(cfg: Config) -> bool:
    return cfg.algo.contact_mode != "point"


def make_agent(cfg: Config, device: torch.device | str = "cpu", seed: int = 0):
    if is_baseline(cfg):
        from hacman_drake.learning.continuous_td3 import ContinuousTD3

        return ContinuousTD3(cfg, device, seed=seed)
    from hacman_drake.learning.hybrid_td3 import HybridTD3

    return HybridTD3(cfg, device, seed=seed)


def make_policy(agent, cfg: Config, seed: int = 0, meta: dict | None = None):
    if is_baseline(cfg):
        from hacman_drake.learning.continuous_policy import ContinuousPolicy

        return ContinuousPolicy.from_config(agent, cfg, seed=seed, meta=meta)
    from hacman_drake.learning.location_policy import HybridPolicy

    return HybridPolicy.from_config(agent, cfg, seed=seed, meta=meta)


def buffer_dims(cfg: Config) -> dict[str, int]:
    """ReplayBuffer(state_dim=, action_dim=, num_primitives=) for the config's method (HACMan: 0, 3, 1;
    wider with the App. C options, more primitives with a library: the action layout's)."""
    if not is_baseline(cfg):
        layout = cfg.action.layout
        if (layout.motion_dim, layout.num_primitives) == (3, 1):
            return {}
        return {"action_dim": layout.motion_dim, "num_primitives": layout.num_primitives}
    from hacman_drake.learning.continuous_td3 import action_dim, state_dim

    return {"state_dim": state_dim(cfg), "action_dim": action_dim(cfg)}


def stored_action(actions: list[dict], extra: dict, i: int) -> np.ndarray:
    """What the buffer stores for env i's action: the motion (HACMan) or the whole continuous action."""
    return extra["action"][i] if "action" in extra else actions[i]["motion"]


def required_env_options(cfg: Config) -> dict:
    """The env options the config's method acts in; {} for HACMan (the env's defaults)."""
    if not is_baseline(cfg):
        return {}
    from hacman_drake.learning.continuous_td3 import env_action_mode

    opts: dict = {"action_mode": env_action_mode(cfg)}
    if cfg.algo.contact_mode == "none":
        opts["ee_distance_weight"] = float(cfg.algo.ee_distance_weight)
    if cfg.obs.input == "state":
        opts["state_obs"] = True
    return opts


def env_options(cfg: Config, user: dict | None = None) -> dict:
    """The user's env options with the method's added; a user option contradicting the method is an error."""
    user = dict(user or {})
    required = required_env_options(cfg)
    for key, value in required.items():
        if key in user and user[key] != value:
            raise ValueError(f"env option {key}={user[key]!r} contradicts the method (algo.contact_mode="
                             f"{cfg.algo.contact_mode!r}, obs.input={cfg.obs.input!r}), which needs {key}={value!r}")
    return {**user, **required}

