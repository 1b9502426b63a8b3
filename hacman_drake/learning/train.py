"""The training loop: collect with the hybrid policy, update hybrid TD3, log, evaluate, checkpoint.

`Trainer.run` is the loop and nothing else; each step is a method (as SB3 splits collect_rollouts
and train): `collect_and_update` -> `log_step` -> `evaluate_step` -> `checkpoint_step`. Faults a run
survives: Ctrl-C (stop at the end of the step, checkpoint, return `interrupted`), a dead env worker
(the collector restarts it; logged in env_errors.log), a failed checkpoint write (CheckpointError,
the previous checkpoint stays the resume point; half-written folders are removed at the next start).

Resume restores the learner exactly (weights, targets, optimisers, counters, replay buffer, numpy
and torch RNG states, step/episode counters). Env episodes in flight at checkpoint time are not
restored: envs start fresh episodes on resume (Drake env state is not serialisable).
"""

from __future__ import annotations

import contextlib
import csv
import math
import os
import signal
import sys
import threading
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import torch

from hacman_drake.learning import checkpoint as ckpt
from hacman_drake.learning.agents import buffer_dims, env_options, make_agent, make_policy, stored_action
from hacman_drake.learning.collect import Collector, make_collector
from hacman_drake.learning.configs import (OBSERVATION_KEYS, RUNTIME_KEYS, Config, changed_values, same_learning,
                                           save_config, sync_action)
from hacman_drake.learning.evaluate import run_episodes, summarize
from hacman_drake.learning.hardware import describe, resolve_compile, warn_if_emulated
from hacman_drake.learning.hybrid_td3 import SATURATED_PREACT, Batch
from hacman_drake.learning.networks import ObsBatch
from hacman_drake.learning import neighbours_cpu
from hacman_drake.learning.observations import full_obs_config, to_learner_obs
from hacman_drake.learning.replay_buffer import ReplayBuffer
from hacman_drake.learning.runtime import tune_allocator
from hacman_drake.learning.widen import WIDTH_KEYS, WidenError, widen_agent_state

CSV_FIELDS = ["step", "episodes", "time_s", "steps_per_s", "updates", "train_success", "train_return",
              "train_final_distance", "eval_success", "eval_final_distance", "q_mean", "target_mean",
              "critic_loss", "actor_loss", "critic_grad_norm", "actor_grad_norm", "env_errors",
              "t_env", "t_act", "t_update", "t_eval", "updates_per_s", "learner_wait_frac", "env_wait_frac",
              "actor_saturation"]


SATURATED_ACTOR = 0.9  # share of the actor's pre-tanh outputs past +-SATURATED_PREACT above which train warns (once)


@dataclass
class RunOptions:
    variant: str
    out_dir: Path
    seed: int = 0
    device: str = "cpu"
    total_steps: int | None = None  # None = cfg.train.total_steps
    num_workers: int | None = None
    env_overrides: dict[str, Any] = field(default_factory=dict)
    processes: bool = True  # worker processes (False: envs in this process)
    ray_address: str | None = None  # env workers as Ray actors: "local" or a cluster address
    max_minutes: float | None = None  # stop (with a checkpoint) after this wall time
    progress: bool = True
    tensorboard: bool = True
    # A new run that starts from a checkpoint's networks and optimiser state (its trainer state, or
    # its weights alone), and with init_buffer from its replay buffer too.
    init_from: Path | None = None
    init_buffer: bool = False


class _StopRequest:
    """Turns the first SIGINT into a request to stop at the end of the current step (a second one
    interrupts at once), so Ctrl-C leaves a checkpoint of a consistent learner and buffer."""

    def __init__(self) -> None:
        self.requested = False

    @contextlib.contextmanager
    def on_sigint(self):
        if threading.current_thread() is not threading.main_thread():
            yield self
            return

        def handler(signum, frame):
            if self.requested:
                raise KeyboardInterrupt
            self.requested = True
            print("\ninterrupt: finishing this step and writing a checkpoint (Ctrl-C again to abort)",
                  file=sys.stderr, flush=True)

        old = signal.signal(signal.SIGINT, handler)
        try:
            yield self
        finally:
            signal.signal(signal.SIGINT, old)


@dataclass
class _Rollout:
    """What collection carries from one step to the next: each env's current learner observation,
    its buffer handle and the return of its episode so far."""

    lobs: list[dict]
    handles: list[int]
    returns: list[float]

    def restart(self, i: int, entered: tuple[dict, tuple[int, int]]) -> None:
        (self.lobs[i], self.handles[i]), self.returns[i] = entered, 0.0


class RunLog:
    """progress.csv and TensorBoard, cut back to `start_step` (the checkpoint a run resumes from; 0
    for a new run), so rows a killed run wrote after its last checkpoint do not appear twice."""

    def __init__(self, out: Path, start_step: int = 0, tensorboard: bool = True):
        self.path = out / "progress.csv"
        if self.path.exists():
            _truncate_csv(self.path, start_step)
        new = not self.path.exists()
        self._f = open(self.path, "a", newline="")
        self._w = csv.DictWriter(self._f, fieldnames=CSV_FIELDS)
        if new:
            self._w.writeheader()
        self.tb = None
        if tensorboard:
            from torch.utils.tensorboard import SummaryWriter  # lazy: only training needs it

            self.tb = SummaryWriter(str(out / "tb"), purge_step=start_step + 1 if start_step else None)

    def write(self, row: dict, step: int) -> None:
        self._w.writerow(row)
        self._f.flush()
        if self.tb is not None:
            for k, v in row.items():
                if k != "step" and v != "" and v is not None:
                    self.tb.add_scalar(k, float(v), step)

    def close(self) -> None:
        self._f.close()
        if self.tb is not None:
            self.tb.close()


def _truncate_csv(path: Path, max_step: int) -> None:
    """Drop rows past max_step; rewrite under today's columns if the file has older ones."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
        header = reader.fieldnames or []
    keep = [r for r in rows if r.get("step", "").isdigit() and int(r["step"]) <= max_step]
    if len(keep) == len(rows) and list(header) == CSV_FIELDS:
        return
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS)
        w.writeheader()
        w.writerows({k: r.get(k, "") for k in CSV_FIELDS} for r in keep)
    os.replace(tmp, path)


def batch_to_tensors(s: dict, cfg: Config, device: torch.device) -> Batch:
    if cfg.algo.contact_mode != "point":  # the baselines' global-feature learner
        from hacman_drake.learning.continuous_td3 import to_batch

        return to_batch(s, cfg, device)
    t = lambda a: torch.as_tensor(a, device=device)  # noqa: E731
    goal = cfg.obs.goal_encoding
    return Batch(obs=ObsBatch.from_arrays(s["obs"], cfg.network, device, goal),
                 next_obs=ObsBatch.from_arrays(s["next_obs"], cfg.network, device, goal),
                 point_b=t(s["point"]), motion_b3=t(s["motion"]).float(), reward_b=t(s["reward"]).float(),
                 terminated_b=t(s["terminated"]), primitive_b=t(s["primitive"]) if "primitive" in s else None)


class Trainer:
    def __init__(self, cfg: Config, opts: RunOptions, resume: bool = False,
                 collector_factory: Callable[..., Collector] | None = None):
        cfg, opts.env_overrides = sync_action(cfg, opts.env_overrides)  # one action layout for env and learner
        self.cfg, self.opts = cfg, opts
        self.out = Path(opts.out_dir)
        self.ckpt_root = self.out / "checkpoints"
        self.device = torch.device(opts.device)
        if cfg.train.torch_threads > 0:
            torch.set_num_threads(cfg.train.torch_threads)
        neighbours_cpu.set_threads(torch.get_num_threads())
        tune_allocator()  # the learner reuses large tensor blocks instead of faulting in new pages
        self.total_steps = cfg.train.total_steps if opts.total_steps is None else opts.total_steps
        self.num_envs = cfg.train.num_workers if opts.num_workers is None else opts.num_workers
        if self.total_steps < 1 or self.num_envs < 1:
            raise ValueError(f"need total_steps >= 1 and num_workers >= 1, got {self.total_steps} and {self.num_envs}")
        if cfg.obs.acting_only:
            raise ValueError("obs.dense_map and obs.map_subsamples are for acting (eval, run): training stores "
                             "and updates on the subsample")
        self.collector_factory = collector_factory or make_collector
        torch.manual_seed(opts.seed)
        self.agent = make_agent(cfg, self.device, seed=opts.seed)
        warn_if_emulated(cfg.network.precision, self.device)
        # the networks as this machine runs them ("auto" resolved), printed when the run starts
        self.networks_as = describe(cfg.network.precision, cfg.train.compile, self.device)
        if resolve_compile(cfg.train.compile, cfg.network.precision, self.device):
            from hacman_drake.learning.compile import compile_agent

            compile_agent(self.agent)
        self.policy = make_policy(self.agent, cfg)
        self.env_options = env_options(cfg, opts.env_overrides)  # + the baseline's action mode
        n_pts = cfg.obs.num_object_points + cfg.obs.num_background_points
        self.rng = np.random.default_rng(opts.seed)
        # replay_resample stores the env's whole observation: sized at the first one
        self.buffer = self._new_buffer(n_pts) if n_pts > 0 and not cfg.algo.replay_resample else None
        self.env_steps = self.episodes = self.env_errors = 0
        self.update_credit = 0.0
        self.refill_target = 0  # buffer size the updates wait for (a buffer-less resume or init)
        self._warned_saturated = False  # the saturated-actor warning comes once per run
        self.best = (-1.0, float("inf"))
        self.recent: list[dict] = []
        self.last_eval = self.last_ckpt = 0
        self.elapsed_before = 0.0
        self.init_record: dict | None = None  # where the networks came from, for a run started from one
        ckpt.remove_stale_temporaries(self.ckpt_root)  # left by a run killed while writing
        if resume:
            self._resume()
        else:
            if opts.init_from is not None:
                self._init_from(Path(opts.init_from), opts.init_buffer)
            self.out.mkdir(parents=True, exist_ok=True)
            save_config(cfg, self.out / "config.yaml")

    def _ray_kwargs(self) -> dict:
        """Only a Ray run passes `ray_address`, so custom collector factories keep their signature."""
        return {} if self.opts.ray_address is None else {"ray_address": self.opts.ray_address}

    def _buffer_backbone(self):
        """The backbone whose FPS plan the buffer stores: none with replay_resample (the plan is
        computed per update, on each fresh subsample)."""
        return None if self.cfg.algo.replay_resample else self.cfg.network.backbone

    def _new_buffer(self, n_pts: int) -> ReplayBuffer:
        return ReplayBuffer(self.cfg.train.buffer_size, n_pts, backbone=self._buffer_backbone(),
                            **buffer_dims(self.cfg))

    def _load_buffer(self, path: Path) -> ReplayBuffer:
        """A saved buffer this config can replay (ValueError otherwise): one of learner subsamples
        with their FPS plans, or with replay_resample one of whole observations."""
        buf = ReplayBuffer.load(str(path), backbone=self._buffer_backbone())
        if self.cfg.algo.replay_resample and buf.fps_sizes != (0, 0):
            raise ValueError(f"{path} holds learner subsamples ({buf.n} points with FPS plans); "
                             "algo.replay_resample needs a buffer of whole env observations")
        return buf

    def _enter(self, env_obs: dict) -> tuple[dict, tuple[int, int]]:
        """One env observation into the buffer; returns the learner observation the policy acts on
        (the stored values, what replay will see) and its buffer handle.

        The buffer stores the learner subsample with its FPS plan, or with algo.replay_resample the
        whole observation, which the policy then acts on a subsample of (its `index` is the env's,
        the same as the stored observation's). Further subsamples for algo.explore_map_subsamples
        ride along for acting and are not stored."""
        m = self.cfg.algo.explore_map_subsamples
        if not self.cfg.algo.replay_resample:
            lobs = to_learner_obs(env_obs, self.cfg.obs, self.rng, subsamples=m)
            if self.buffer is None:  # num_object_points=0: keep the env's own point count
                self.buffer = self._new_buffer(len(lobs["valid"]))
            return lobs, self.buffer.add_obs(lobs)
        full = to_learner_obs(env_obs, full_obs_config(self.cfg.obs), self.rng)
        if self.buffer is None:
            self.buffer = self._new_buffer(len(full["valid"]))
        handle = self.buffer.add_obs(full)  # full's points and flow become the stored values
        return to_learner_obs(full, self.cfg.obs, self.rng, subsamples=m), handle

    # ------------------------------------------------------------------ persistence
    def _state(self) -> dict:
        return {
            "agent": self.agent.state_dict(),
            "np_rng": self.rng.bit_generator.state,
            "torch_rng": torch.get_rng_state(),
            "counters": {"env_steps": self.env_steps, "episodes": self.episodes, "env_errors": self.env_errors,
                         "last_eval": self.last_eval, "last_ckpt": self.last_ckpt},
            "update_credit": self.update_credit,
            "refill_target": self.refill_target,
            "best": list(self.best),
            "elapsed": self.elapsed_before + (time.time() - self.t0 if hasattr(self, "t0") else 0.0),
            "recent": [[float(r["success"]), float(r["return"]), float(r["goal_distance"])] for r in self.recent],
            "init_from": self.init_record or {},
        }

    def weights(self) -> dict:
        return {"actor": self.agent.actor.state_dict(), "critic": self.agent.critic.state_dict()}

    def _meta(self, extra: dict | None = None) -> dict:
        from hacman_drake.envs import episode_steps

        return {"variant": self.opts.variant, "seed": self.opts.seed, "env_overrides": self.opts.env_overrides,
                "max_steps": episode_steps(self.opts.variant, self.opts.env_overrides),
                "total_steps": self.total_steps, "num_workers": self.num_envs, "episodes": self.episodes,
                **({"init_from": self.init_record} if self.init_record else {}), **(extra or {})}

    def save(self) -> Path:
        """A resumable checkpoint; raises CheckpointError (the previous one stays latest) on I/O failure."""
        buf = self.buffer if self.cfg.train.save_buffer else None
        meta = self._meta({"buffer_saved": buf is not None})
        previous, self.last_ckpt = self.last_ckpt, self.env_steps  # recorded in the state, so a resume
        try:                                                         # does not checkpoint at once
            return ckpt.save_checkpoint(self.ckpt_root, "ckpt", self.env_steps, self.cfg, self.weights(), meta,
                                        trainer_state=self._state(), buffer=buf)
        except ckpt.CheckpointError:
            self.last_ckpt = previous
            raise

    def _resume(self) -> None:
        folder, cfg, meta = ckpt.load_checkpoint_config(self.out, prefer="latest")
        if not same_learning(cfg, self.cfg):
            raise ckpt.CheckpointError(f"{folder} was trained with a different config; resume with that config "
                                       f"(only {', '.join(RUNTIME_KEYS)} may change)")
        st = ckpt.load_trainer_state(folder)
        self.agent.load_state_dict(st["agent"])
        self.rng.bit_generator.state = st["np_rng"]
        torch.set_rng_state(st["torch_rng"])
        c = st["counters"]
        self.env_steps, self.episodes, self.env_errors = c["env_steps"], c["episodes"], c["env_errors"]
        self.last_eval, self.last_ckpt = c["last_eval"], c["last_ckpt"]
        self.update_credit = float(st["update_credit"])
        self.refill_target = int(st.get("refill_target", 0))
        self.best = tuple(st["best"])
        self.elapsed_before = float(st["elapsed"])
        self.recent = [{"success": bool(s), "return": r, "goal_distance": d} for s, r, d in st["recent"]]
        self.init_record = st.get("init_from") or None
        if (folder / "buffer.npz").exists():
            try:
                self.buffer = self._load_buffer(folder / "buffer.npz")
            except ValueError as err:  # a buffer of an older layout
                print(f"note: {err}; resuming with an empty replay buffer")
        else:
            print(f"note: {folder} has no replay buffer; resuming with an empty one")
        if self.buffer is None or len(self.buffer) == 0:  # None: all-points runs size it at the first step
            self._start_refill()

    def _init_from(self, path: Path, with_buffer: bool) -> None:
        """Networks (and optimisers, when it is resumable) of another run's latest checkpoint, and its
        replay buffer with `with_buffer`. The networks and action must be this run's; the observation
        keys (`OBSERVATION_KEYS`: point counts, sampling plan, precision) may differ, as a fine-tune at
        a denser observation. A buffer of learner subsamples cannot follow it there (its points and
        FPS plans are the old size); one of whole env observations (`algo.replay_resample` in both
        runs) can, because each update draws its subsamples at this run's counts. Counters start at
        0; the origin, and the keys that changed, are recorded in every checkpoint's meta."""
        folder, cfg, meta = ckpt.load_checkpoint_config(path, prefer="latest")
        changed = changed_values(cfg, self.cfg, ("network", "obs", "action"))
        widened = [k for k in changed if k in WIDTH_KEYS]
        fixed = [k for k in changed if k not in OBSERVATION_KEYS and k not in WIDTH_KEYS]
        if fixed:
            raise ckpt.CheckpointError(f"--init-from {folder}: {', '.join(fixed)} differ from this run's config "
                                       "(the networks, goal encoding and action must match, but for wider "
                                       "layers); start from its config (drop --config) or another checkpoint")
        observed = [k for k in changed if k in OBSERVATION_KEYS]
        whole = cfg.algo.replay_resample and self.cfg.algo.replay_resample  # buffers of whole env observations
        if with_buffer and observed and not whole:
            raise ckpt.CheckpointError(f"--init-buffer: {folder}'s observations differ from this run's "
                                       f"({', '.join(observed)}); its buffer of learner subsamples cannot be "
                                       "reused, drop --init-buffer (a buffer of whole observations, "
                                       "algo.replay_resample in both runs, could follow)")
        try:
            state, optimiser = ckpt.load_trainer_state(folder)["agent"], True
        except ckpt.CheckpointError:  # an evaluation checkpoint: weights only, fresh optimisers
            state, optimiser = ckpt.load_weights(folder), False
        if widened:  # narrower checkpoint layers: widened, the same maps at the first step (learning/widen.py)
            try:
                state = widen_agent_state(state, self.agent, cfg.network)
            except WidenError as err:
                raise ckpt.CheckpointError(f"--init-from {folder}: {err}") from err
        self.agent.load_state_dict(state, weights_only=not optimiser)
        self.agent.restart_actor_warmup()
        loaded = 0
        if with_buffer:
            if not (folder / "buffer.npz").exists():
                raise ckpt.CheckpointError(f"--init-buffer: {folder} has no replay buffer (buffer.npz)")
            try:
                self.buffer = self._load_buffer(folder / "buffer.npz")
            except ValueError as err:
                raise ckpt.CheckpointError(f"--init-buffer: {err}") from err
            loaded = len(self.buffer)
        if not loaded:
            self._start_refill()
        self.init_record = {"checkpoint": str(folder), "step": meta.get("step"), "variant": meta.get("variant"),
                            "optimiser": optimiser, "buffer_transitions": loaded,
                            **({"changed": changed} if changed else {})}

    # ------------------------------------------------------------------ loop
    def run(self) -> dict:
        """Collect, update, log, evaluate and checkpoint until the step budget, the wall-time limit or
        a Ctrl-C (which ends the current step, writes a checkpoint and returns with `interrupted`)."""
        self.t0 = time.time()
        deadline = self.t0 + 60 * self.opts.max_minutes if self.opts.max_minutes else math.inf
        self.log = RunLog(self.out, self.env_steps, tensorboard=self.opts.tensorboard)
        # accumulated between progress rows: losses, the wall-time split, updates done
        self.acc: dict[str, list[float]] = {}
        # t_env: the learner blocked on the envs; env_busy: the envs' own step time (mean over envs)
        self.timers = {"t_env": 0.0, "t_act": 0.0, "t_update": 0.0, "t_eval": 0.0, "env_busy": 0.0}
        self.last_log_t, self.last_log_step, self.updates_since_log = time.time(), self.env_steps, 0
        collector = self.collector_factory(self.opts.variant, self.num_envs, self.opts.seed + 7919 * self.episodes,
                                           self.env_options, processes=self.opts.processes,
                                           **self._ray_kwargs())
        print(f"networks: {self.networks_as}", flush=True)
        bar = None
        if self.opts.progress:
            from tqdm import tqdm

            bar = tqdm(total=self.total_steps, initial=self.env_steps, unit="step", dynamic_ncols=True)
        stop = _StopRequest()
        try:
            with stop.on_sigint():
                self._rollout = self._start_rollout(collector)
                while self.env_steps < self.total_steps and time.time() < deadline and not stop.requested:
                    before = self.env_steps
                    self.collect_and_update(collector)
                    if bar is not None:
                        bar.update(self.env_steps - before)
                    row = self.log_step(bar)
                    row = self.evaluate_step(row)
                    if row is not None:
                        self.log.write(row, self.env_steps)
                    self.checkpoint_step()
                self.save()
        finally:
            if bar is not None:
                bar.close()
            collector.close()
            if getattr(self, "_eval_collector", None) is not None:
                self._eval_collector.close()
            self.log.close()
        return {"env_steps": self.env_steps, "episodes": self.episodes, "best_eval_success": self.best[0],
                "wall_s": self.elapsed_before + time.time() - self.t0, "env_errors": self.env_errors,
                "interrupted": stop.requested}

    # -- collect ----------------------------------------------------------------------------------
    def _start_rollout(self, collector: Collector) -> "_Rollout":
        entered = [self._enter(o) for o in collector.reset()]
        return _Rollout([e[0] for e in entered], [e[1] for e in entered], [0.0] * self.num_envs)

    def collect_and_update(self, collector: Collector) -> None:
        """One action per env, its transitions into the buffer, and the updates they earn.

        With overlap_collection (the default) the envs step while the learner makes the updates the
        step earns, on the buffer as it was before the step: updates lag collection by one step. The
        order of buffer writes, samples and random draws does not depend on timing or on the
        collector (in-process envs run inside step_wait), so an overlapped run is as reproducible as
        a sequential one. Without it, updates follow the step and see its transitions.
        """
        t = time.time()
        mode = "random" if self.env_steps < self.cfg.algo.initial_steps else "explore"
        actions, extra = self.policy.act(self._rollout.lobs, mode, self.rng)
        self.timers["t_act"] += time.time() - t
        overlap = self.cfg.train.overlap_collection
        if overlap:
            collector.step_async(actions)
            self.update(sum(a is not None for a in actions))
        t = time.time()
        results = collector.step_wait() if overlap else collector.step(actions)
        self.timers["t_env"] += time.time() - t
        busy = [r.busy_s for r in results if r is not None]
        self.timers["env_busy"] += float(np.mean(busy)) if busy else 0.0
        stored = self._store(results, actions, extra)
        if not overlap:
            self.update(stored)

    def _store(self, results: list, actions: list[dict], extra: dict) -> int:
        """Transitions into the buffer, finished episodes into `recent`; returns transitions stored."""
        ro, scale = self._rollout, self.cfg.algo.reward_scale
        stored = 0
        for i, res in enumerate(results):
            if res.error is not None:  # no transition; the collector already restarted the episode
                self.env_errors += 1
                with (self.out / "env_errors.log").open("a") as f:
                    f.write(f"step {self.env_steps} env {i}:\n{res.error}\n")
                ro.restart(i, self._enter(res.reset_obs))
                continue
            nxt, nh = self._enter(res.obs)
            point = int(extra["learner_point"][i])
            if self.cfg.algo.replay_resample:  # the stored observation is the whole one
                point = int(ro.lobs[i]["index"][point])
            self.buffer.add(ro.handles[i], point, stored_action(actions, extra, i),
                            scale * res.reward, res.terminated, nh, actions[i].get("primitive", 0))
            self.env_steps += 1
            stored += 1
            ro.returns[i] += res.reward
            if res.terminated or res.truncated:
                self.episodes += 1
                self.recent = (self.recent + [{"success": bool(res.info.get("success", False)),
                                               "return": ro.returns[i],
                                               "goal_distance": float(res.info.get("goal_distance", np.nan))}])[-100:]
                ro.restart(i, self._enter(res.reset_obs))
            else:
                ro.lobs[i], ro.handles[i] = nxt, nh
        return stored

    # -- update -----------------------------------------------------------------------------------
    def update(self, new_transitions: int) -> int:
        t = time.time()
        done = self._updates(new_transitions, self.acc)
        self.updates_since_log += done
        self.timers["t_update"] += time.time() - t
        return done

    # -- log, evaluate, checkpoint ----------------------------------------------------------------
    def log_step(self, bar=None) -> dict | None:
        """A progress row every log_every env steps (losses averaged since the last row)."""
        if self.env_steps - self.last_log_step < self.cfg.train.log_every:
            return None
        now = time.time()
        sps = (self.env_steps - self.last_log_step) / max(now - self.last_log_t, 1e-9)
        row = self._row(self.acc, self.timers, sps, self.updates_since_log, wall=now - self.last_log_t)
        self.last_log_t, self.last_log_step, self.acc, self.updates_since_log = now, self.env_steps, {}, 0
        self.timers = {k: 0.0 for k in self.timers}
        self._warn_if_saturated(row, bar)
        if bar is not None:
            bar.set_postfix(sps=f"{sps:.1f}", ups=f"{row.get('updates_per_s', 0.0):.1f}",
                            wait=f"L{row.get('learner_wait_frac', 0.0):.2f}/E{row.get('env_wait_frac', 0.0):.2f}",
                            succ=f"{row['train_success']:.2f}", q=row["q_mean"])
        return row

    def _warn_if_saturated(self, row: dict, bar=None) -> None:
        """Once per run: an actor whose motions all sit on tanh's tails no longer learns (its
        gradient is ~0); say so and name the option that keeps it off them."""
        sat = row.get("actor_saturation")
        if self._warned_saturated or sat == "" or sat is None or sat < SATURATED_ACTOR:
            return
        self._warned_saturated = True
        msg = (f"warning: {sat:.0%} of the actor's motions sit on tanh's flat tails (|pre-tanh| > "
               f"{SATURATED_PREACT:g}) at step {self.env_steps} "
               f"(actor grad norm {row.get('actor_grad_norm')}): the actor map has stopped learning; "
               f"--set algo.actor_preact_l2=0.01 keeps it off tanh's tails (now {self.cfg.algo.actor_preact_l2})")
        (bar.write if bar is not None else print)(msg)

    def evaluate_step(self, row: dict | None) -> dict | None:
        """Greedy evaluation every eval_every env steps once past the random phase; adds its columns."""
        if self.env_steps - self.last_eval < self.cfg.train.eval_every or self.env_steps < self.cfg.algo.initial_steps:
            return row
        t = time.time()
        ev = self.evaluate(self.cfg.train.eval_episodes)
        self.timers["t_eval"] += time.time() - t
        row = row or self._row({}, None, float("nan"), 0)
        row["eval_success"], row["eval_final_distance"] = ev["success_rate"], ev["final_distance"]["mean"]
        return row

    def checkpoint_step(self) -> None:
        if self.env_steps - self.last_ckpt >= self.cfg.train.checkpoint_every:
            self.save()

    def _start_refill(self) -> None:
        """A loaded policy with an empty buffer: no updates until it has collected refill_transitions."""
        self.refill_target = min(self.cfg.train.refill_transitions, self.cfg.train.buffer_size)
        if self.refill_target:
            print(f"note: updates wait until the replay buffer holds {self.refill_target} transitions")

    def _updates(self, new_transitions: int, acc: dict[str, list[float]]) -> int:
        """critic_updates_per_step updates per new transition, once past the random phase (and,
        after a buffer-less resume or init, once the buffer holds refill_target transitions)."""
        a = self.cfg.algo
        if self.env_steps < a.initial_steps or len(self.buffer) < max(a.batch_size, self.refill_target):
            return 0
        self.update_credit += a.critic_updates_per_step * new_transitions
        done = 0
        while self.update_credit >= 1.0:
            self.update_credit -= 1.0
            s = (self.buffer.sample_subsampled(a.batch_size, self.rng, self.cfg.obs, a.target_subsamples)
                 if a.replay_resample else self.buffer.sample(a.batch_size, self.rng))
            m = self.agent.update(batch_to_tensors(s, self.cfg, self.device))
            done += 1
            for k, v in m.items():
                acc.setdefault(k, []).append(v)
        return done

    def _row(self, acc: dict, timers: dict | None, sps: float, updates: int, wall: float = 0.0) -> dict:
        mean = lambda k: (float(np.mean(acc[k])) if acc.get(k) else "")  # noqa: E731
        rec = self.recent
        row = {"step": self.env_steps, "episodes": self.episodes,
               "time_s": round(self.elapsed_before + time.time() - self.t0, 2), "steps_per_s": round(sps, 3),
               "updates": updates,
               "train_success": float(np.mean([r["success"] for r in rec])) if rec else 0.0,
               "train_return": float(np.mean([r["return"] for r in rec])) if rec else "",
               "train_final_distance": float(np.nanmean([r["goal_distance"] for r in rec])) if rec else "",
               "eval_success": "", "eval_final_distance": "",
               "q_mean": mean("q_mean"), "target_mean": mean("target_mean"), "critic_loss": mean("critic_loss"),
               "actor_loss": mean("actor_loss"), "critic_grad_norm": mean("critic_grad_norm"),
               "actor_grad_norm": mean("actor_grad_norm"), "env_errors": self.env_errors,
               "actor_saturation": mean("actor_saturation")}
        if timers:
            row.update({k: round(v, 3) for k, v in timers.items() if k != "env_busy"})
            # rates and waits over this window's wall time less its evaluations
            wall -= timers["t_eval"]
            if wall > 0:
                row["updates_per_s"] = round(updates / wall, 3)
                row["learner_wait_frac"] = round(min(timers["t_env"] / wall, 1.0), 3)
                row["env_wait_frac"] = round(max(0.0, 1.0 - timers["env_busy"] / wall), 3)
        return row

    def evaluate(self, episodes: int) -> dict:
        """Greedy evaluation on separate envs; keeps the best weights as checkpoints/best-<step>."""
        # One seed for the eval envs' episode streams and the point draws: the same episodes at every
        # evaluation (and after a resume), so the curve's points differ by the policy only and pair
        # up (`paired_comparison`).
        eval_seed = self.opts.seed + 100_003
        if getattr(self, "_eval_collector", None) is None:
            self._eval_collector = self.collector_factory(
                self.opts.variant, min(self.num_envs, episodes), eval_seed, self.env_options,
                processes=self.opts.processes, **self._ray_kwargs())
        eval_rng = np.random.default_rng(eval_seed)
        try:
            summary = summarize(run_episodes(self.policy, self._eval_collector, self.cfg.obs, episodes, eval_rng))
        except Exception:  # noqa: BLE001 - an evaluation failure must not kill training
            (self.out / "env_errors.log").open("a").write(f"eval at {self.env_steps} failed:\n{traceback.format_exc()}\n")
            self._eval_collector = None
            return {"success_rate": float("nan"), "final_distance": {"mean": None}}
        self.last_eval = self.env_steps
        dist = summary["final_distance"]["mean"]
        score = (summary["success_rate"], dist if dist is not None else float("inf"))
        if score[0] > self.best[0] or (score[0] == self.best[0] and score[1] < self.best[1]):
            self.best = score
            ckpt.save_checkpoint(self.ckpt_root, "best", self.env_steps, self.cfg, self.weights(),
                                 self._meta({"eval": summary}))
        return summary
