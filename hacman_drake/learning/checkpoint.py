"""Versioned, atomic checkpoints: plain files only (state_dict tensors, YAML, JSON, NPZ).

Layout of a run's `checkpoints/` folder:
  ckpt-<step>/  weights.pt (actor+critic state_dicts), config.yaml, meta.json,
                trainer_state.pt (targets, optimisers, counters, RNG states), buffer.npz (optional)
  best-<step>/  weights.pt, config.yaml, meta.json (the best evaluation so far)
  latest.json / best.json   pointers, replaced atomically after the folder is complete
Every tensor file loads with torch.load(weights_only=True): no pickled code paths, so renaming a
module cannot break old checkpoints; `format_version` guards the layout itself.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import torch

from hacman_drake.learning.configs import FORMAT_VERSION, Config, config_from_dict, config_to_dict, save_config

import yaml


class CheckpointError(RuntimeError):
    """A checkpoint is missing, incomplete, corrupt or of an unsupported format, or cannot be written."""


TMP_PREFIX = ".tmp-"  # checkpoint folders are written as .tmp-<kind>-<step>-<pid>, then renamed


def _write_json(path: Path, data: dict) -> None:
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    tmp.write_text(json.dumps(data, indent=2))
    os.replace(tmp, path)


def _write_pointer(pointer: Path, folder_name: str, step: int) -> None:
    """latest.json / best.json: which checkpoint folder is current (written last, atomically)."""
    _write_json(pointer, {"format_version": FORMAT_VERSION, "path": folder_name, "step": step})


def save_checkpoint(ckpt_root: str | Path, kind: str, step: int, cfg: Config, weights: dict[str, Any],
                    meta: dict[str, Any], trainer_state: dict | None = None, buffer=None, keep: int = 2) -> Path:
    """Write a complete checkpoint folder under a temp name, rename it, then move the pointer.

    kind is "ckpt" (full, for resume) or "best" (weights only, for evaluation/shipping).
    """
    root = Path(ckpt_root)
    final = root / f"{kind}-{step:09d}"
    tmp = root / f"{TMP_PREFIX}{kind}-{step:09d}-{os.getpid()}"
    pointer = root / ("latest.json" if kind == "ckpt" else "best.json")
    try:
        root.mkdir(parents=True, exist_ok=True)
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir()
        torch.save(weights, tmp / "weights.pt")
        save_config(cfg, tmp / "config.yaml")
        (tmp / "meta.json").write_text(json.dumps({"format_version": FORMAT_VERSION, "step": step, **meta}, indent=2))
        if trainer_state is not None:
            torch.save(trainer_state, tmp / "trainer_state.pt")
        if buffer is not None:
            buffer.save(str(tmp / "buffer.npz"))
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)
        _write_pointer(pointer, final.name, step)
    except (OSError, RuntimeError) as err:  # full disk, quota, I/O error (torch wraps some as RuntimeError)
        shutil.rmtree(tmp, ignore_errors=True)
        for stray in root.glob(f".{pointer.name}.tmp*"):
            stray.unlink(missing_ok=True)
        last = _pointer_target(pointer)
        keeps = f"{last} stays the latest" if last else "no earlier checkpoint exists"
        raise CheckpointError(f"could not write checkpoint {final.name} in {root}: {err}; {keeps}") from err
    old = sorted(p for p in root.glob(f"{kind}-*") if p.is_dir() and p != final)
    for p in old[: max(0, len(old) - (keep - 1))]:
        shutil.rmtree(p, ignore_errors=True)
    return final


def _pointer_target(pointer: Path) -> str | None:
    try:
        return json.loads(pointer.read_text())["path"]
    except (OSError, ValueError, KeyError):
        return None


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temporaries(ckpt_root: str | Path) -> list[Path]:
    """Delete half-written checkpoint folders and pointer files left by a process that died while
    writing (kill -9, power loss); those of a live writer are kept. Returns what was removed."""
    root = Path(ckpt_root)
    if not root.is_dir():
        return []
    removed = []
    for p in list(root.glob(f"{TMP_PREFIX}*")) + list(root.glob(".*.json.tmp*")):
        tail = p.name.rsplit("-", 1)[-1] if p.name.startswith(TMP_PREFIX) else p.name.rsplit("tmp", 1)[-1]
        if tail.isdigit() and _pid_alive(int(tail)) and int(tail) != os.getpid():
            continue
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)
        removed.append(p)
    return removed


def resolve(path: str | Path, prefer: str = "best") -> Path:
    """A checkpoint folder from: the folder, its weights.pt, a run folder, or its checkpoints/ folder.

    A shipped folder may hold both its weights (weights.pt, what `eval` loads) and the run's
    checkpoints/ (what `train --resume` continues): prefer="latest" takes the run's latest.
    """
    p = Path(path)
    if not p.exists():
        raise CheckpointError(f"checkpoint {str(p)!r} does not exist")
    if p.is_file():
        p = p.parent
    if (p / "weights.pt").exists() and not (prefer == "latest" and (p / "checkpoints" / "latest.json").exists()):
        return p
    order = ["best.json", "latest.json"] if prefer == "best" else ["latest.json", "best.json"]
    for root in (p / "checkpoints", p):
        for name in order:
            ptr = root / name
            if ptr.exists():
                try:
                    target = root / json.loads(ptr.read_text())["path"]
                except (json.JSONDecodeError, KeyError) as err:
                    raise CheckpointError(f"checkpoint pointer {ptr} is corrupt: {err}") from err
                if not (target / "weights.pt").exists():
                    raise CheckpointError(f"{ptr} points at {target}, which has no weights.pt")
                return target
    raise CheckpointError(f"no checkpoint found in {str(path)!r} (expected weights.pt, or checkpoints/latest.json)")


def checkpoint_variant(path: str | Path) -> str | None:
    """The variant a checkpoint was trained on (its meta.json), or None when it does not say or
    cannot be read (a bad checkpoint is then reported where its policy loads)."""
    try:
        return json.loads((resolve(path) / "meta.json").read_text()).get("variant")
    except (CheckpointError, OSError, json.JSONDecodeError, AttributeError):
        return None


def load_checkpoint_config(path: str | Path, prefer: str = "best") -> tuple[Path, Config, dict]:
    """(folder, config, meta) without the weights: what sizing a run from a checkpoint, resuming
    (whose trainer_state.pt holds the networks) and shipping need."""
    folder = resolve(path, prefer)
    try:
        meta = json.loads((folder / "meta.json").read_text())
        cfg_dict = yaml.safe_load((folder / "config.yaml").read_text())
    except (OSError, json.JSONDecodeError, yaml.YAMLError) as err:
        raise CheckpointError(f"checkpoint {folder} has unreadable meta.json/config.yaml: {err}") from err
    if meta.get("format_version") != FORMAT_VERSION:
        raise CheckpointError(f"checkpoint {folder} has format_version {meta.get('format_version')!r}; "
                              f"this build reads {FORMAT_VERSION}")
    try:
        cfg = config_from_dict(cfg_dict, complete=True)
    except (ValueError, TypeError) as err:
        raise CheckpointError(f"checkpoint {folder} config.yaml is invalid: {err}") from err
    return folder, cfg, meta


def load_checkpoint(path: str | Path, prefer: str = "best") -> tuple[Path, Config, dict, dict]:
    """(folder, config, weights, meta); raises CheckpointError with the reason when unusable."""
    folder, cfg, meta = load_checkpoint_config(path, prefer)
    return folder, cfg, load_weights(folder), meta


def load_weights(folder: Path) -> dict:
    """A checkpoint folder's weights.pt: the actor and critic state_dicts."""
    try:
        weights = torch.load(folder / "weights.pt", map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 - torch raises many types for bad files
        raise CheckpointError(f"checkpoint {folder}/weights.pt is corrupt or truncated: {err}") from err
    if not isinstance(weights, dict) or not {"actor", "critic"} <= set(weights):
        raise CheckpointError(f"checkpoint {folder}/weights.pt lacks actor/critic state_dicts")
    return weights


def load_trainer_state(folder: Path) -> dict:
    try:
        return torch.load(folder / "trainer_state.pt", map_location="cpu", weights_only=True)
    except FileNotFoundError as err:
        raise CheckpointError(f"{folder} has no trainer_state.pt: it is an evaluation checkpoint, not a resumable one") from err
    except Exception as err:  # noqa: BLE001
        raise CheckpointError(f"{folder}/trainer_state.pt is corrupt: {err}") from err


def load_policy(path: str | Path, device: str | torch.device = "cpu", observation: list[str] | tuple = ()):
    """(the config's learner with loaded weights, config, meta): what `eval` and `demo` need, nothing else.
    HybridTD3 for HACMan and its ablations, ContinuousTD3 for the baselines (learning/agents.py).

    `observation` ("KEY=VALUE", configs.OBSERVATION_KEYS only) runs the weights at another point
    count or sampling plan, which leave the networks' shapes alone (eval --set)."""
    from hacman_drake.learning.agents import make_agent
    from hacman_drake.learning.configs import OBSERVATION_KEYS, apply_overrides, overrides_outside

    _, cfg, weights, meta = load_checkpoint(path)
    others = overrides_outside(list(observation), OBSERVATION_KEYS)
    if others:
        raise CheckpointError(f"{', '.join(others)}: only the observation ({', '.join(OBSERVATION_KEYS)}) "
                              "may change for a trained checkpoint")
    if observation:
        try:
            cfg = apply_overrides(cfg, list(observation))
        except (KeyError, ValueError, TypeError) as err:
            raise CheckpointError(f"--set: {err}") from err
    agent = make_agent(cfg, device=device)
    try:
        agent.load_state_dict(weights, weights_only=True)
    except RuntimeError as err:
        raise CheckpointError(f"weights in {path} do not match their config.yaml: {err}") from err
    return agent, cfg, meta


def ship(run: str | Path, out: str | Path, step: int | None = None, with_buffer: bool = False) -> Path:
    """A run's checkpoint as a folder to commit: its weights, config and meta at the top (what `eval`
    and `run` load), the run's config.yaml and progress.csv, and the checkpoint under
    checkpoints/ckpt-<step>/ with latest.json, so `cp -r OUT runs/x && train --resume --out runs/x`
    continues it. Without `with_buffer` the replay buffer (tens of MB) stays behind and the meta
    says so (`buffer_saved: false`: a resume refills it). `step` defaults to the run's latest."""
    run, out = Path(run), Path(out)
    src = resolve(run, prefer="latest") if step is None else run / "checkpoints" / f"ckpt-{step:09d}"
    if not (src / "trainer_state.pt").exists():
        raise CheckpointError(f"{src} is not a resumable checkpoint of {run} (no trainer_state.pt)")
    if (out / "checkpoints").exists():
        raise CheckpointError(f"{out} already holds a shipped run; choose another --out or remove it")
    folder, _, _, meta = load_checkpoint(src)  # checks weights.pt before it is copied
    meta = {**meta, "buffer_saved": bool(with_buffer and (folder / "buffer.npz").exists())}
    dst = out / "checkpoints" / folder.name
    dst.mkdir(parents=True)
    for name in ("weights.pt", "config.yaml", "trainer_state.pt") + (("buffer.npz",) if meta["buffer_saved"] else ()):
        shutil.copy2(folder / name, dst / name)
    _write_json(dst / "meta.json", meta)
    _write_pointer(out / "checkpoints" / "latest.json", folder.name, meta["step"])
    shutil.copy2(folder / "weights.pt", out / "weights.pt")
    _write_json(out / "meta.json", meta)
    # the run's config.yaml (what a resume reads; it differs from the checkpoint's in runtime keys at
    # most) and progress.csv (what a resume appends to)
    shutil.copy2(run / "config.yaml" if (run / "config.yaml").exists() else folder / "config.yaml", out / "config.yaml")
    if (run / "progress.csv").exists():
        shutil.copy2(run / "progress.csv", out / "progress.csv")
    return out


def config_dict(cfg: Config) -> dict:
    return config_to_dict(cfg)
