"""Add a model file to a plant by parsing its text, with relative mesh URIs made absolute.

Drake's `Parser.AddModels(path)` costs ~27 ms of CPU (~50 ms wall here) per SDFormat file
whatever its size, while `AddModelsFromString` on the same text costs ~1 ms: a station built per
object parses five files (table, bin, gripper, object, and the gripper again for the controller),
so building it was mostly file parsing. Relative `<uri>`s (and plain absolute paths) become `file://`
URIs against the file's folder, as they resolve when the file itself is parsed.
"""

from __future__ import annotations

import re
from pathlib import Path

from pydrake.multibody.parsing import Parser
from pydrake.multibody.tree import ModelInstanceIndex

_URI = re.compile(r"<uri>\s*([^<]+?)\s*</uri>")


def model_text(path: str | Path) -> str:
    """The file's text with every relative `<uri>` replaced by the `file://` URI of the file it names."""
    path = Path(path)
    base = path.resolve().parent

    def absolute(m: re.Match) -> str:
        uri = m.group(1)
        if "://" in uri:
            return m.group(0)
        return f"<uri>{(base / uri).resolve().as_uri()}</uri>"  # an absolute path is no URI in a string

    return _URI.sub(absolute, path.read_text())


def add_models(parser: Parser, path: str | Path) -> list[ModelInstanceIndex]:
    """`parser.AddModels(path)`, ~25x faster; the file type comes from the suffix (.sdf, .urdf, .xml)."""
    return parser.AddModelsFromString(model_text(path), Path(path).suffix.lstrip(".").lower())
