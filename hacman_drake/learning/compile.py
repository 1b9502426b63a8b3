"""torch.compile for the learner's networks (`train.compile`): fused kernels for the PointNet++ work.

Most of an update's time is elementwise work on large tensors around small matmuls: the SA
modules' neighbour gathers, ReLUs and maxima, the FP layers' interpolation and concatenations,
autocast's casts, and their backward. Eager PyTorch runs each as its own pass over memory;
inductor fuses them into a few C++ (or Triton) kernels: about 1.5x per `cpu` update at 400+400
points on 2 threads (`scripts/bench_learner.py --configs cpu --ab-compile`; learning/README.md).
"""

from __future__ import annotations

import shutil
import warnings

import torch
from torch import nn


def compile_networks(*nets: nn.Module) -> bool:
    """Compile each net's direct submodules (backbone, heads) in place; False (eager) if it cannot.

    In place (`Module.compile`), so state dicts, optimisers and soft target updates see the same
    parameters and keys. The nets call these submodules, not their own forward, from the learner
    (the critic's `features` and `q`), which is why the children are compiled rather than the nets.
    Call it after any deepcopy (the target networks). Dynamo keeps one entry per (module, grad
    mode, input shapes) of each code object and falls back to eager, silently, past its limit
    (default 8), so the limit is raised to cover four nets.
    """
    parts = [m for net in nets for child in net.children()
             for m in (child if isinstance(child, nn.ModuleList) else [child])]
    if not parts:
        return False
    if any(p.is_cuda for net in nets for p in net.parameters()):
        from torch.utils._triton import has_triton

        if not has_triton():
            warnings.warn("train.compile: this torch has no Triton for CUDA kernels; the networks stay eager")
            return False
    elif not any(shutil.which(cxx) for cxx in ("g++", "c++", "clang++")):
        warnings.warn("train.compile: no C++ compiler on PATH for inductor's CPU kernels; the networks stay eager")
        return False
    torch._dynamo.config.recompile_limit = max(torch._dynamo.config.recompile_limit, 16 * len(parts))
    # a graph that fails to compile runs eager (with a warning) instead of ending the training run
    torch._dynamo.config.suppress_errors = True
    for m in parts:
        m.compile(dynamic=False)
    return True


def compile_agent(agent) -> bool:
    """compile_networks over a TD3 learner's four networks (online and target actor and critic)."""
    return compile_networks(agent.actor, agent.critic, agent.actor_target, agent.critic_target)
