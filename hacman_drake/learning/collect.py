"""Rollout collection behind one interface: in-process envs (tests, toy) or one process per env.

The learner chooses actions; collectors only step envs, auto-reset finished episodes and turn an
exception raised inside an env into a logged error plus a fresh episode (a run never dies of it).
A distributed backend implements the same `Collector` protocol.
"""

from __future__ import annotations

import multiprocessing as mp
import signal
import sys
import time
import traceback
from dataclasses import dataclass
from typing import Any, Protocol

from hacman_drake.envs import make_env


@dataclass
class StepResult:
    obs: dict | None  # observation after the step (final one when the episode ended); None on error
    reward: float
    terminated: bool
    truncated: bool
    info: dict
    reset_obs: dict | None  # first observation of the next episode when this one ended (or errored)
    error: str | None = None  # traceback of a failed env step: no transition, episode restarted
    busy_s: float = 0.0  # wall time the env spent on this step and its auto-reset (for wait fractions)


class Collector(Protocol):
    num_envs: int

    def reset(self, reseed: bool = False) -> list[dict]:
        """First observations; with reseed, each env starts its seeded stream of episodes again
        (the same episodes as a fresh collector's: evaluations that repeat their episodes)."""

    def step(self, actions: list[dict | None]) -> list[StepResult | None]: ...

    def step_async(self, actions: list[dict | None]) -> None:
        """Start a step and return; the learner updates meanwhile (overlapped collection)."""

    def step_wait(self) -> list[StepResult | None]:
        """The results of the step started by step_async."""

    def close(self) -> None: ...


def _plain(info: dict) -> dict:
    out = {}
    for k, v in info.items():
        try:
            out[k] = v.item() if hasattr(v, "item") and getattr(v, "size", 2) == 1 else v
        except Exception:  # noqa: BLE001 - info is advisory
            out[k] = v
    return out


class EnvRunner:
    """One env plus auto-reset and error capture; the unit both collectors are built from."""

    def __init__(self, variant: str, seed: int, overrides: dict[str, Any]):
        self.variant, self.seed, self.overrides = variant, seed, overrides
        self.env = make_env(variant, seed=seed, **overrides)
        self._first = True

    def reset(self, reseed: bool = False) -> dict:
        """The next episode of this env's stream; with reseed, its first episode again."""
        if reseed:
            self._first = True
        last: Exception | None = None
        for _ in range(3):
            try:
                obs, _ = self.env.reset(seed=self.seed if self._first else None)
                self._first = False
                return obs
            except Exception as err:  # noqa: BLE001
                last = err
        raise RuntimeError(f"env {self.variant} failed to reset three times") from last

    def step(self, action: dict) -> StepResult:
        t0 = time.perf_counter()
        try:
            obs, reward, term, trunc, info = self.env.step(action)
        except Exception:  # noqa: BLE001 - logged by the learner, episode restarted
            res = StepResult(None, 0.0, False, False, {}, self.reset(), traceback.format_exc())
        else:
            reset_obs = self.reset() if (term or trunc) else None
            res = StepResult(obs, float(reward), bool(term), bool(trunc), _plain(info), reset_obs)
        res.busy_s = time.perf_counter() - t0
        return res

    def close(self) -> None:
        self.env.close()


class InProcessCollector:
    """All envs in this process, stepped in turn.

    step_async only records the actions and step_wait runs them, so an overlapped trainer makes the
    same updates in the same order here as with worker processes (it just gains no parallelism).
    """

    def __init__(self, variant: str, num_envs: int, seed: int = 0, overrides: dict | None = None):
        self.num_envs = num_envs
        self.runners = [EnvRunner(variant, seed + i, dict(overrides or {})) for i in range(num_envs)]
        self._pending: list[dict | None] | None = None

    def reset(self, reseed: bool = False) -> list[dict]:
        return [r.reset(reseed) for r in self.runners]

    def step(self, actions: list[dict | None]) -> list[StepResult | None]:
        return [None if a is None else r.step(a) for r, a in zip(self.runners, actions)]

    def step_async(self, actions: list[dict | None]) -> None:
        self._pending = actions

    def step_wait(self) -> list[StepResult | None]:
        actions, self._pending = self._pending, None
        return self.step(actions)

    def close(self) -> None:
        for r in self.runners:
            r.close()


def _worker(conn, variant: str, seed: int, overrides: dict) -> None:
    # Ctrl-C in a terminal reaches the whole process group: the learner handles it (it stops at the
    # end of a step and checkpoints) and then closes the workers, which must not die of it first.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    runner = EnvRunner(variant, seed, overrides)
    conn.send(("ready", None))
    while True:
        cmd, arg = conn.recv()
        if cmd == "reset":
            conn.send(("ok", runner.reset(bool(arg))))
        elif cmd == "step":
            conn.send(("ok", runner.step(arg)))
        elif cmd == "close":
            runner.close()
            conn.send(("ok", None))
            return


class ProcessCollector:
    """One worker process per env (spawn/forkserver: Drake systems do not pickle or fork safely).

    Each worker builds its own env with make_env; envs step in parallel. A worker that dies (killed,
    out of memory, a crash in native code) is restarted with the same seed, its step is reported as an
    error result (the learner logs it and goes on) and a line goes to stderr.
    """

    def __init__(self, variant: str, num_envs: int, seed: int = 0, overrides: dict | None = None,
                 start_method: str = "forkserver"):
        self.num_envs, self.variant, self.seed = num_envs, variant, seed
        self.overrides = dict(overrides or {})
        self.ctx = mp.get_context(start_method)
        self.procs: list = [None] * num_envs
        self.conns: list = [None] * num_envs
        self.restarts = 0
        for i in range(num_envs):
            self._start(i)
        for i in range(num_envs):
            self._expect(i)

    def _start(self, i: int) -> None:
        if self.conns[i] is not None:
            self.conns[i].close()
        parent, child = self.ctx.Pipe()
        p = self.ctx.Process(target=_worker, args=(child, self.variant, self.seed + i, self.overrides), daemon=True)
        p.start()
        child.close()
        self.procs[i], self.conns[i] = p, parent

    def _expect(self, i: int):
        tag, val = self.conns[i].recv()
        return val

    def _restart(self, i: int) -> str:
        """Replace a dead worker; returns the note the step result and the log carry."""
        code = self.procs[i].exitcode if self.procs[i] is not None else None
        if self.procs[i] is not None and self.procs[i].is_alive():
            self.procs[i].terminate()
        self.procs[i].join(timeout=5)
        self.restarts += 1
        note = f"worker {i} died (exit code {code}); restarted"
        print(f"collector: {note}", file=sys.stderr, flush=True)
        self._start(i)
        self._expect(i)
        return note

    def _send(self, i: int, msg: tuple) -> bool:
        try:
            self.conns[i].send(msg)
            return True
        except (BrokenPipeError, EOFError, OSError):
            return False

    def _reset_one(self, i: int, reseed: bool = False) -> dict:
        for attempt in range(2):
            try:
                if self._send(i, ("reset", reseed)):
                    return self._expect(i)
            except (EOFError, OSError):
                pass
            if attempt == 0:
                self._restart(i)
        raise RuntimeError(f"worker {i} died again right after a restart")

    def reset(self, reseed: bool = False) -> list[dict]:
        sent = [self._send(i, ("reset", reseed)) for i in range(self.num_envs)]
        out = []
        for i in range(self.num_envs):
            try:
                out.append(self._expect(i) if sent[i] else self._reset_one(i, reseed))
            except (EOFError, OSError):
                out.append(self._reset_one(i, reseed))
        return out

    def step(self, actions: list[dict | None]) -> list[StepResult | None]:
        self.step_async(actions)
        return self.step_wait()

    def step_async(self, actions: list[dict | None]) -> None:
        """Send actions and return at once; collect the results with step_wait()."""
        self._sent = [a is not None and self._send(i, ("step", a)) for i, a in enumerate(actions)]
        self._pending = actions

    def step_wait(self) -> list[StepResult | None]:
        actions, self._pending = self._pending, None
        out: list[StepResult | None] = []
        for i, a in enumerate(actions):
            if a is None:
                out.append(None)
                continue
            try:
                if not self._sent[i]:
                    raise EOFError
                out.append(self._expect(i))
            except (EOFError, OSError):
                note = self._restart(i)
                out.append(StepResult(None, 0.0, False, False, {}, self._reset_one(i), note))
        return out

    def close(self) -> None:
        for i, c in enumerate(self.conns):
            try:
                c.send(("close", None))
                c.recv()
            except (EOFError, OSError, BrokenPipeError):
                pass
            self.procs[i].join(timeout=5)
            if self.procs[i].is_alive():
                self.procs[i].terminate()


def make_collector(variant: str, num_envs: int, seed: int, overrides: dict | None = None,
                   processes: bool = True, ray_address: str | None = None) -> Collector:
    """Worker processes (default), envs in this process, or Ray actors (`ray_address`: "local" for
    this machine's Ray, else a cluster address)."""
    if ray_address is not None:
        from hacman_drake.learning.ray_collector import RayCollector

        return RayCollector(variant, num_envs, seed, overrides, address=None if ray_address == "local" else ray_address)
    if processes:
        return ProcessCollector(variant, num_envs, seed, overrides)
    return InProcessCollector(variant, num_envs, seed, overrides)
