"""The methods an experiment grid can name, and the paper's tables they appear in.

A method is HACMan itself or one of `learning.configs.ABLATIONS` (baselines and ablations are
configurations of the same learner); each maps to the `hacman-drake train` flags that select it.
"""

from __future__ import annotations

import dataclasses as dc


@dc.dataclass(frozen=True)
class Method:
    name: str
    label: str  # the paper's column name
    table: str  # "5" (baselines), "6" (ablations), "C" (App. C motion parameters); HACMan is in all
    ablation: str | None = None  # learning.configs.ABLATIONS key, None for HACMan

    def train_args(self) -> list[str]:
        return [] if self.ablation is None else ["--ablation", self.ablation]


METHODS: dict[str, Method] = {m.name: m for m in (
    Method("hacman", "Ours", "56C"),
    Method("no-location-state", "No Contact Location (State)", "5", "no-location-state"),
    Method("no-location", "No Contact Location (Point Cloud)", "5", "no-location"),
    Method("regress-location-state", "Regress Contact Location (State)", "5", "regress-location-state"),
    Method("regress-location", "Regress Contact Location (Point Cloud)", "5C", "regress-location"),
    Method("global-query", "Global Feature + Query Location", "5", "global-query"),
    Method("random-location", "Random Location", "6", "random-location"),
    Method("greedy", "Greedy", "6", "greedy"),
    Method("goal-pc", "No Flow (Goal PC)", "6", "goal-pc"),
    Method("goal-transform", "No Flow (Goal Pose)", "6", "goal-transform"),
    Method("no-actor-map", "No Action Map", "6", "no-actor-map"),
    Method("6d-motion", "+ 6D Motion", "C", "6d-motion"),
    Method("6d-contact", "+ 6D Contact", "C", "6d-contact"),
    Method("contact-offset", "+ Contact Offset", "C", "contact-offset"),
    Method("push-poke", "Push + Poke", "C", "push-poke"),
    Method("regress-location-6d-motion", "Regress Contact Location + 6D Motion", "C", "regress-location-6d-motion"),
)}

# The paper's rows (Tables 5 and 6), in its order; other variants (e.g. toy ones) follow.
VARIANT_LABELS = {
    "single-planar": "Single Object / Planar Goal",
    "single-6d-fixed-init": "Single Object / 6D Goal (Fixed Init)",
    "single-6d": "Single Object / 6D Goal",
    "cylindrical-planar": "Cylindrical Objects / Planar Goal",
    "cylindrical-6d-fixed-init": "Cylindrical Objects / 6D Goal (Fixed Init)",
    "cylindrical-6d": "Cylindrical Objects / 6D Goal",
    "all-6d": "All Objects / 6D Goal",
}

SPLIT_LABELS = {"train": "Train", "unseen-instance": "Unseen Instance", "unseen-category": "Unseen Category"}
