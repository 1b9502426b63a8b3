"""HACMan on Drake: object-centric hybrid actor-critic maps for non-prehensile manipulation."""

from pathlib import Path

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
