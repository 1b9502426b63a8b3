"""HACMan on Drake: object-centric hybrid actor-critic maps for non-prehensile manipulation."""

from pathlib import Path

__version__ = "0.1.0"

# Repository root: models/, sdf/ and scripts/ live beside the package.
REPO_ROOT = Path(__file__).resolve().parent.parent
SDF_DIR = REPO_ROOT / "sdf"
MODELS_DIR = REPO_ROOT / "models"
