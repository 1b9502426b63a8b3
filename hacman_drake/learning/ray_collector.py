"""Env workers as Ray actors, behind the same `Collector` interface as the process collector.

For users with more machines than one: each actor builds its own env (Drake systems do not
pickle) wherever Ray places it, on this machine's local Ray or on a cluster (`address`). The
learner calls `reset` / `step` / `step_async` + `step_wait` exactly as with `ProcessCollector`;
an actor that dies is restarted by Ray (`max_restarts`) and its step reported as an error, so a
run goes on with a fresh episode on that worker.
"""

from __future__ import annotations

from typing import Any

from hacman_drake.learning.collect import EnvRunner, StepResult


def _actor_class(cpus_per_env: float):
    import ray

    @ray.remote(num_cpus=cpus_per_env, max_restarts=3, max_task_retries=0)
    class EnvActor:
        def __init__(self, variant: str, seed: int, overrides: dict[str, Any]):
            self.runner = EnvRunner(variant, seed, overrides)

        def reset(self, reseed: bool = False) -> dict:
            return self.runner.reset(reseed)

        def step(self, action: dict) -> StepResult:
            return self.runner.step(action)

        def close(self) -> None:
            self.runner.close()

    return EnvActor


class RayCollector:
    """`num_envs` Ray actors, one env each; seeds seed + i as the other collectors."""

    def __init__(self, variant: str, num_envs: int, seed: int = 0, overrides: dict | None = None,
                 address: str | None = None, cpus_per_env: float = 1.0):
        import ray

        if not ray.is_initialized():
            ray.init(address=address, include_dashboard=False, log_to_driver=False) if address else \
                ray.init(include_dashboard=False, log_to_driver=False)
        self.num_envs, self.variant, self.seed = num_envs, variant, seed
        self.overrides = dict(overrides or {})
        actor = _actor_class(cpus_per_env)
        self.actors = [actor.remote(variant, seed + i, self.overrides) for i in range(num_envs)]
        self._pending: list | None = None

    def reset(self, reseed: bool = False) -> list[dict]:
        import ray

        return ray.get([a.reset.remote(reseed) for a in self.actors])

    def step(self, actions: list[dict | None]) -> list[StepResult | None]:
        self.step_async(actions)
        return self.step_wait()

    def step_async(self, actions: list[dict | None]) -> None:
        self._pending = [None if act is None else a.step.remote(act) for a, act in zip(self.actors, actions)]

    def step_wait(self) -> list[StepResult | None]:
        import ray
        from ray.exceptions import RayActorError

        refs, self._pending = self._pending, None
        out: list[StepResult | None] = []
        for i, ref in enumerate(refs):
            if ref is None:
                out.append(None)
                continue
            try:
                out.append(ray.get(ref))
            except RayActorError as err:  # the actor died; Ray restarts it (a fresh env), the episode restarts
                out.append(StepResult(None, 0.0, False, False, {}, ray.get(self.actors[i].reset.remote()),
                                      f"ray env worker {i} died ({type(err).__name__}); restarted"))
        return out

    def close(self) -> None:
        import ray

        for a in self.actors:
            try:
                ray.get(a.close.remote(), timeout=10)
            except Exception:  # noqa: BLE001 - closing is best effort
                pass
            ray.kill(a)
