"""HACMan on Drake: object-centric hybrid actor-critic maps for non-prehensile manipulation."""

import os
from pathlib import Path

# OpenMP threads that wait by sleeping, not spinning: on this project's shared 2-core machines a
# spinning torch thread holds a core that the other one needs, and a learner update went from
# ~0.5 s to 6-9 s under load (scripts/bench_learner.py). Only takes effect when hacman_drake is
# imported before torch (the CLI and the scripts do); an explicit setting is kept.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
# ...but spin a few microseconds first (GNU OpenMP's spin count overrides the policy's 0): the
# compiled `cpu` update is hundreds of short parallel regions back to back, and waking a sleeping
# thread for each cost a quarter of it. `cpu` training, 2 env workers beside the learner: 8.3-8.8
# updates/s against 6.8-7.1 fully passive; learner benchmark, quiet: 10.9 against 8.2; with two
# busy processes on the cores: 4.65 against 5.37 (learning/README.md). Single-thread configs
# (cpu-small, the env workers) have no OpenMP team to spin.
os.environ.setdefault("GOMP_SPINCOUNT", "3000")

__version__ = "0.1.0"

# Repository root: models/, sdf/ and scripts/ live beside the package.
REPO_ROOT = Path(__file__).resolve().parent.parent
SDF_DIR = REPO_ROOT / "sdf"
MODELS_DIR = REPO_ROOT / "models"


def _register_gymnasium_envs() -> None:
    """`gymnasium.make("hacman_drake/PoseAlignment-v0")` after a plain `import hacman_drake`.

    Cheap: gymnasium only records the entry point; Drake is imported when the env is made.
    """
    import gymnasium

    if "hacman_drake/PoseAlignment-v0" not in gymnasium.registry:
        gymnasium.register(id="hacman_drake/PoseAlignment-v0",
                           entry_point="hacman_drake.envs.pose_alignment:PoseAlignmentEnv")


_register_gymnasium_envs()
