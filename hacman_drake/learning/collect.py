"""Rollout collection behind one interface: in-process envs (tests, toy) or one process per env.

The learner chooses actions; collectors only step envs, auto-reset finished episodes and turn an
exception raised inside an env into a logged error plus a fresh episode (a run never dies of it).
A distributed backend implements the same `Collector` protocol.
"""

from __future__ import annotations

import multiprocessing as mp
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


class Collector(Protocol):
    num_envs: int

    def reset(self) -> list[dict]: ...

    def step(self, actions: list[dict | None]) -> list[StepResult | None]: ...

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

    def reset(self) -> dict:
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
        try:
            obs, reward, term, trunc, info = self.env.step(action)
        except Exception:  # noqa: BLE001 - logged by the learner, episode restarted
            return StepResult(None, 0.0, False, False, {}, self.reset(), traceback.format_exc())
        reset_obs = self.reset() if (term or trunc) else None
        return StepResult(obs, float(reward), bool(term), bool(trunc), _plain(info), reset_obs)

    def close(self) -> None:
        self.env.close()


class InProcessCollector:
    """All envs in this process, stepped in turn."""

    def __init__(self, variant: str, num_envs: int, seed: int = 0, overrides: dict | None = None):
        self.num_envs = num_envs
        self.runners = [EnvRunner(variant, seed + i, dict(overrides or {})) for i in range(num_envs)]

    def reset(self) -> list[dict]:
        return [r.reset() for r in self.runners]

    def step(self, actions: list[dict | None]) -> list[StepResult | None]:
        return [None if a is None else r.step(a) for r, a in zip(self.runners, actions)]

    def close(self) -> None:
        for r in self.runners:
            r.close()


def _worker(conn, variant: str, seed: int, overrides: dict) -> None:
    runner = EnvRunner(variant, seed, overrides)
    conn.send(("ready", None))
    while True:
        cmd, arg = conn.recv()
        if cmd == "reset":
            conn.send(("ok", runner.reset()))
        elif cmd == "step":
            conn.send(("ok", runner.step(arg)))
        elif cmd == "close":
            runner.close()
            conn.send(("ok", None))
            return


class ProcessCollector:
    """One worker process per env (spawn/forkserver: Drake systems do not pickle or fork safely).

    Each worker builds its own env with make_env; envs step in parallel. A worker that dies is
    restarted and its step reported as an error.
    """

    def __init__(self, variant: str, num_envs: int, seed: int = 0, overrides: dict | None = None,
                 start_method: str = "forkserver"):
        self.num_envs, self.variant, self.seed = num_envs, variant, seed
        self.overrides = dict(overrides or {})
        self.ctx = mp.get_context(start_method)
        self.procs: list = [None] * num_envs
        self.conns: list = [None] * num_envs
        for i in range(num_envs):
            self._start(i)
        for i in range(num_envs):
            self._expect(i)

    def _start(self, i: int) -> None:
        parent, child = self.ctx.Pipe()
        p = self.ctx.Process(target=_worker, args=(child, self.variant, self.seed + i, self.overrides), daemon=True)
        p.start()
        child.close()
        self.procs[i], self.conns[i] = p, parent

    def _expect(self, i: int):
        tag, val = self.conns[i].recv()
        return val

    def reset(self) -> list[dict]:
        for c in self.conns:
            c.send(("reset", None))
        return [self._expect(i) for i in range(self.num_envs)]

    def step(self, actions: list[dict | None]) -> list[StepResult | None]:
        self.step_async(actions)
        return self.step_wait()

    def step_async(self, actions: list[dict | None]) -> None:
        """Send actions and return at once; collect the results with step_wait()."""
        for c, a in zip(self.conns, actions):
            if a is not None:
                c.send(("step", a))
        self._pending = actions

    def step_wait(self) -> list[StepResult | None]:
        actions, self._pending = self._pending, None
        out: list[StepResult | None] = []
        for i, a in enumerate(actions):
            if a is None:
                out.append(None)
                continue
            try:
                out.append(self._expect(i))
            except (EOFError, OSError, BrokenPipeError):
                err = f"worker {i} died (exit code {self.procs[i].exitcode}); restarted"
                self._start(i)
                self._expect(i)
                self.conns[i].send(("reset", None))
                out.append(StepResult(None, 0.0, False, False, {}, self._expect(i), err))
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
                   processes: bool = True) -> Collector:
    if processes:
        return ProcessCollector(variant, num_envs, seed, overrides)
    return InProcessCollector(variant, num_envs, seed, overrides)
