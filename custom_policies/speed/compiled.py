"""torch.compile for the algorithms' update steps: compiled where torch can, eager with one warning where not.

An update step is a pure function (the loss and the metrics from a batch; autograd computes the
backward of the compiled forward) and the optimizer's ``step``. Both compile with Inductor on the
first call. Inductor's on-disk cache (``TORCHINDUCTOR_CACHE_DIR``, by default under the system's
temporary folder) keeps the generated kernels, so a later run of an experiment on the same machine
pays about half the first's compile time.

Where compiling cannot run (no working C++ compiler for Inductor's CPU kernels, an unsupported
platform), the first call raises while compiling; :class:`CompiledStep` then warns once, in one
line, and runs the eager function from then on. A compile failure happens before the compiled
graph runs, so the eager rerun of that call sees the same inputs and state.
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Callable
from typing import Generic, ParamSpec, TypeVar

import torch as th

P = ParamSpec("P")
R = TypeVar("R")

_failed: list[str] = []  # the first failure in this process: every later step runs eagerly at once


def compile_available() -> bool:
    """False once a compile has failed in this process (the rest of the run stays eager)."""
    return not _failed


def _quiet_dynamo() -> None:
    # Dynamo logs one warning per graph for the profiler's record_function inside Optimizer.step
    # ("Profiler record function ... will be ignored"): expected, and no use to a reader of a run.
    for name in ("torch._dynamo.variables.ctx_manager", "torch._dynamo.variables.torch"):
        logging.getLogger(name).setLevel(logging.ERROR)


class CompiledStep(Generic[P, R]):
    """``fn`` compiled with torch.compile on its first call; eager (one warning) where that fails.

    :param fn: the eager function. It must be safe to call again with the same inputs after a
        failed compile (a pure loss function; an optimizer step, whose mutations run only in the
        compiled graph).
    :param name: what the warning calls it, e.g. ``"PaperDQN gradient step"``.
    :param enabled: False runs ``fn`` eagerly, without trying (``algo.compile: false``).
    :param mode: torch.compile's mode, e.g. ``"reduce-overhead"`` (CUDA graphs) on a GPU.
    :param switch: the config setting that turns compiling off, which the warning names.
    """

    def __init__(
        self,
        fn: Callable[P, R],
        name: str,
        enabled: bool = True,
        mode: str | None = None,
        switch: str = "algo.compile: false",
    ) -> None:
        self.fn = fn
        self.name = name
        self.mode = mode
        self.switch = switch
        self._compiled: Callable[P, R] | None = None
        self.enabled = enabled

    @property
    def compiled(self) -> bool:
        """Whether calls run the compiled function (after a first call that compiled)."""
        return self._compiled is not None

    def __call__(self, *args: P.args, **kwargs: P.kwargs) -> R:
        if self._compiled is not None:
            return self._compiled(*args, **kwargs)
        if not self.enabled or not compile_available():  # off, or a compile already failed here
            return self.fn(*args, **kwargs)
        _quiet_dynamo()
        compiled = th.compile(self.fn, mode=self.mode)
        try:
            result = compiled(*args, **kwargs)
        except Exception as error:  # any compile failure: Inductor, the C++ toolchain, Dynamo
            first = str(error).strip().splitlines()
            reason = f"{type(error).__name__}: {first[0] if first else ''}"[:200]
            _failed.append(reason)
            warnings.warn(
                f"torch.compile failed for the {self.name} ({reason}); running eagerly "
                f"(set {self.switch} to skip compiling)",
                RuntimeWarning,
                stacklevel=2,
            )
            return self.fn(*args, **kwargs)
        self._compiled = compiled
        return result
