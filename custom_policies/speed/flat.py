"""One flat buffer per kind of an optimizer's tensors, so each element-wise update is one kernel call.

A network like the paper's has eight parameter tensors; torch's optimizers update them one by one
(Adam: some ten kernel calls per tensor) or through list kernels. Where a group's parameters,
gradients and state tensors can live as consecutive slices of one buffer per kind, each step of
the update is a single call over the whole group, with the same per-element arithmetic.

Part of the flat optimizers (gain 1.11-1.51 over torch's fastest; the table in
:mod:`custom_policies.speed`); off: ``HARNESS_SPEED_OFF=flat``.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from itertools import chain
from typing import Any

import torch as th

ALIGNMENT = 64
"""Bytes at which each tensor's slice of a flat buffer starts: torch's CPU allocator aligns every
tensor it allocates to 64, and MKL's matrix products round differently for an operand or output that
is not aligned so. A weight whose slice started right after a 2-element bias (SB3's one optimizer
over an actor's and a critic's parameters) gave other forward and backward bits than the same weight
as its own tensor; with each slice aligned, the network computes what it computes unflattened."""


def aligned_starts(tensors: Sequence[th.Tensor]) -> tuple[list[int], int]:
    """Each tensor's start (in elements) in a flat buffer of them, each at :data:`ALIGNMENT` bytes
    (0-dim step counts: one element each, side by side), and the buffer's size. The gaps hold zeros:
    an element-wise update keeps them zero (a zero gradient and zero moments move nothing)."""
    step = 1 if all(t.dim() == 0 for t in tensors) else max(1, ALIGNMENT // tensors[0].element_size())
    starts, size = [], 0
    for tensor in tensors:
        size = -(-size // step) * step
        starts.append(size)
        size += tensor.numel()
    return starts, size


class FlatViews:
    """Flat buffers whose slices are a parameter group's parameters, gradients and state entries.

    :param names: the state entries to flatten (e.g. ``("square_avg", "step")``); 0-dim entries
        (step counts) become one element each and must hold equal values (they step together).
    """

    max_rebuilds = 3
    """Rebuilds in a row after which a group stays unflattened: its tensors are replaced at every
    step (an algorithm whose ``zero_grad`` drops the gradients), so copying would cost more."""

    def __init__(self, names: Sequence[str]) -> None:
        self.names = tuple(names)
        # per group: the tensors' addresses, the flat buffers, and the gradient views
        self._cache: dict[int, tuple[list[int], dict[str, th.Tensor], list[th.Tensor]]] = {}
        self._refused: dict[int, list[int]] = {}  # the addresses for which of() said None
        self._rebuilds: dict[int, int] = {}  # rebuilds in a row per group

    def of(self, key: int, params: list[th.Tensor], state: Any) -> dict[str, th.Tensor] | None:
        """``{"param": ..., "grad": ..., name: ...}`` flat tensors for ``params``, or None where they
        cannot be one buffer (mixed dtypes or devices, a non-contiguous tensor, unequal step counts).

        At the first call, and again whenever a tensor was replaced (a loaded state dict, a
        gradient set to a new tensor), the values are copied into the buffers and each parameter's
        ``data`` and ``grad`` and each state entry become views of them; from then on the views
        are checked by address only. Gradients stay views as long as they are written in place:
        ``zero_grad(set_to_none=False)`` and autograd's accumulation, or ``out=`` products. Where only
        the gradients are new tensors (a ``zero_grad()`` that drops them), they are copied into the
        gradient buffer instead (:meth:`_copy_fresh_gradients`).

        :param key: which group (the optimizer's param-group index).
        :param state: the optimizer's ``state`` (parameter -> dict of entries, already initialised).
        """
        kinds = self._kinds(params, state)
        tensors = list(chain(*kinds.values()))
        pointers = [t.data_ptr() for t in tensors]
        cached = self._cache.get(key)
        if cached is not None and (
            cached[0] == pointers or self._copy_fresh_gradients(cached, kinds, pointers)
        ):
            self._rebuilds[key] = 0
            return cached[1]
        if self._refused.get(key) == pointers or self._rebuilds.get(key, 0) >= self.max_rebuilds:
            return None  # refused for these tensors, or they are replaced at every step
        for group in kinds.values():
            mixed = len({(t.dtype, t.device) for t in group}) != 1
            if (
                mixed
                or not all(t.is_contiguous() for t in group)
                or (group[0].dim() == 0 and len({float(t) for t in group}) != 1)
            ):
                self._refused[key] = pointers
                return None
        self._rebuilds[key] = self._rebuilds.get(key, 0) + 1
        flat: dict[str, th.Tensor] = {}
        grad_views: list[th.Tensor] = []
        for kind, group in kinds.items():
            starts, size = aligned_starts(group)
            flat[kind] = buffer = group[0].new_zeros(size)
            views = [
                buffer[start : start + t.numel()].view_as(t) for t, start in zip(group, starts, strict=True)
            ]
            for view, tensor in zip(views, group, strict=True):
                view.copy_(tensor)
            for param, view in zip(params, views, strict=True):
                if kind == "param":
                    param.data = view
                elif kind == "grad":
                    param.grad = view
                    grad_views.append(view)
                else:
                    state[param][kind] = view
        pointers = [t.data_ptr() for t in chain(*self._kinds(params, state).values())]
        self._cache[key] = (pointers, flat, grad_views)
        return flat

    @staticmethod
    def _copy_fresh_gradients(
        cached: tuple[list[int], dict[str, th.Tensor], list[th.Tensor]],
        kinds: dict[str, list[th.Tensor]],
        pointers: list[int],
    ) -> bool:
        """Where only the gradients are new tensors (parameters and state are still the views), copy
        them into the flat gradient buffer (one copy a tensor, into the view of its aligned slice
        the last rebuild made), make each parameter's gradient that view again, and say True.

        That is SB3's and sb3-contrib's loop: their ``zero_grad()`` sets every gradient to None, and
        the next backward allocates fresh ones. A copy is exact, so the update's bits stay torch's;
        rebuilding the views instead would copy every kind at every step. With the views restored,
        a loop that then writes its gradients in place again is back on the address-only path.
        """
        count = len(kinds["param"])
        old, _, grad_views = cached
        if len(old) != len(pointers) or old[:count] != pointers[:count]:
            return False
        if old[2 * count :] != pointers[2 * count :]:
            return False
        # torch gives a gradient its parameter's dtype and device, and the parameters are views of
        # the buffers: the fresh gradients match the gradient views the last rebuild made.
        for param, grad, view in zip(kinds["param"], kinds["grad"], grad_views, strict=True):
            view.copy_(grad)
            param.grad = view
        return True

    def _kinds(self, params: list[th.Tensor], state: Any) -> dict[str, list[th.Tensor]]:
        """Each kind's tensors, in the parameters' order (gradients are set: the caller checked)."""
        grads: list[th.Tensor] = [p.grad for p in params]  # type: ignore[misc]
        kinds = {"param": params, "grad": grads}
        kinds.update({name: [state[p][name] for p in params] for name in self.names})
        return kinds


def without_dynamo(name: str) -> Callable[..., Any]:
    """``torch.optim.Optimizer.<name>`` without the lazy ``torch._disable_dynamo`` wrapper torch puts
    on it (``add_param_group``, ``zero_grad``, ``state_dict``, ``load_state_dict``).

    That wrapper imports ``torch._dynamo`` at its first call, 1.4 s of a process's start on this
    project's CPUs (more under load), for an algorithm that never compiles, and then runs every call
    inside a Dynamo-disabled frame. Outside compilation the method underneath does the same work.
    While Dynamo is tracing (it is imported then) the wrapped method is called, as torch intends.
    """
    wrapped = getattr(th.optim.Optimizer, name)
    plain = getattr(wrapped, "__wrapped__", wrapped)

    def method(self: th.optim.Optimizer, *args: Any, **kwargs: Any) -> Any:
        if "torch._dynamo" in sys.modules and th.compiler.is_compiling():
            return wrapped(self, *args, **kwargs)
        return plain(self, *args, **kwargs)

    method.__name__, method.__doc__ = name, plain.__doc__
    return method


class FlatStep:
    """Mixin for a torch optimizer with an ``update()`` of its own: ``step`` runs the closure, then
    ``update()``, where ``_plain()`` says the group options allow it, and torch's step otherwise.
    The optimizer's bookkeeping methods skip torch's lazy Dynamo import (:func:`without_dynamo`)."""

    add_param_group = without_dynamo("add_param_group")
    zero_grad = without_dynamo("zero_grad")
    state_dict = without_dynamo("state_dict")
    load_state_dict = without_dynamo("load_state_dict")

    def _plain(self) -> bool:
        raise NotImplementedError

    def update(self) -> None:
        raise NotImplementedError

    # torch types Optimizer.step with overloads (closure None -> None, a closure -> float) that one
    # signature cannot restate; this is torch's own optimizers' step signature.
    @th.no_grad()
    def step(self, closure: Callable[[], float] | None = None) -> float | None:
        if not self._plain():
            return self._torch_step(closure)
        loss = None
        if closure is not None:
            with th.enable_grad():
                loss = closure()
        self.update()
        return loss

    def _torch_step(self, closure: Callable[[], float] | None = None) -> float | None:
        """The torch optimizer's own ``step`` (the class after this mixin), without its profiler
        wrapper: the hooks already ran around this class's ``step``, or are not wanted (update)."""
        for cls in type(self).__mro__:
            if "step" in cls.__dict__ and not issubclass(cls, FlatStep):
                step = cls.__dict__["step"]
                if getattr(step, "hooked", False):  # torch's profile_hook_step around the real step
                    step = step.__wrapped__
                result: float | None = step(self, closure)
                return result
        raise TypeError(f"{type(self).__name__} has no torch optimizer after FlatStep")


def lean_step(optimizer: th.optim.Optimizer) -> Callable[[], Any]:
    """``optimizer.step`` as a training loop calls it once per gradient step, at less cost.

    torch wraps every optimizer's ``step`` in a profiler range and its step hooks: some 0.1 ms a call
    on this project's CPUs, as much as the paper network's whole RMSprop update. For an optimizer
    with an ``update()`` method (:class:`~custom_policies.speed.rmsprop.ChunkedRMSprop`,
    :class:`~custom_policies.speed.adam.FlatAdam`) the returned function calls it directly while no
    step hook is registered (on this optimizer or globally), and ``step`` otherwise, so a hook
    still runs; any other optimizer gets its own ``step``.
    """
    update = getattr(optimizer, "update", None)
    if update is None:
        return optimizer.step
    from torch.optim.optimizer import _global_optimizer_post_hooks, _global_optimizer_pre_hooks

    def step() -> None:
        hooked = optimizer._optimizer_step_pre_hooks or optimizer._optimizer_step_post_hooks
        patched = "step" in vars(optimizer)  # e.g. an LR scheduler's wrapper on the instance
        if hooked or patched or _global_optimizer_pre_hooks or _global_optimizer_post_hooks:
            optimizer.step()
        else:
            update()

    return step


@th.no_grad()
def clip_grad_norm(parameters: Sequence[th.Tensor], max_norm: float) -> th.Tensor:
    """``torch.nn.utils.clip_grad_norm_(parameters, max_norm)`` (the 2-norm, list kernels) as a
    training loop calls it at every gradient step, at less cost; the same kernels, so the same bits.

    SB3's loops pass ``policy.parameters()``, a generator that walks the module tree at each call,
    and torch then groups the gradients by device and dtype: for the zoo's 4-256-256-2 network some
    0.2 ms a gradient step on this project's CPUs, a tenth of the step. Here the caller passes a list
    it made once, and gradients on one device with one dtype (the harness's networks) go straight to
    torch's calls: ``_foreach_norm``, the norm of their stack, the clamped coefficient and
    ``_foreach_mul_``. Anything else is torch's own function.

    :param parameters: the parameters, as a list (their gradients are read at each call).
    :param max_norm: the largest total 2-norm of the gradients.
    :return: the total norm before clipping, as torch's returns it.
    """
    grads = [p.grad for p in parameters if p.grad is not None]
    first = grads[0] if grads else None
    if (
        first is None
        or first.device.type not in ("cpu", "cuda")
        or any(
            type(g) is not th.Tensor
            or g.layout != th.strided
            or (g.device, g.dtype) != (first.device, first.dtype)
            for g in grads
        )
    ):
        return th.nn.utils.clip_grad_norm_(parameters, max_norm)
    total_norm = th.linalg.vector_norm(th.stack(th._foreach_norm(grads, 2.0)), 2.0)
    clip_coef = float(max_norm) / (total_norm + 1e-6)
    th._foreach_mul_(grads, th.clamp(clip_coef, max=1.0))
    return total_norm


def zero_safe_root(dtype: th.dtype, eps: float, scale: float = 1.0) -> float | None:
    """The floor for sqrt(max(v, floor)) * scale + eps to equal sqrt(v) * scale + eps in ``dtype``,
    or None where ``eps`` is too small for that: the dtype's smallest normal number, ``tiny``.

    :param scale: what the root is multiplied by before eps is added (Adam divides it by
        sqrt(1 - beta2**step), so it takes the reciprocal); 1 for RMSprop.

    torch's CPU square root is up to 24 times slower on zeros than on other values
    (bench/bench_step_parts.py), and dead ReLU units keep square averages of exactly 0. Taking the
    root of max(v, tiny) instead (2**-126 in float32) changes sqrt(v) only where v < tiny, to at
    most sqrt(tiny) (2**-63), and once eps is added that is gone: where sqrt(tiny) < eps *
    finfo.eps / 4, at most half of eps's unit in the last place (float32: eps above about 2**-38),
    sqrt(v) + eps rounds to the same float. Tested bit for bit, flushed or not. With a scale the
    bound is sqrt(tiny) * scale, with a margin for the rounding of the scaled root.
    """
    info = th.finfo(dtype)
    return info.tiny if eps * info.eps / 4 > info.tiny**0.5 * scale * (1 + 2 * info.eps) else None
