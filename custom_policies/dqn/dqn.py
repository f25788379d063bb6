"""The paper's DQN family as one SB3 DQN subclass: three target modes, MSE, per-episode target updates."""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
import torch as th
from stable_baselines3 import DQN
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.utils import polyak_update
from torch import nn

from custom_policies import speed
from custom_policies.dqn.buffers import lean_buffer_class
from custom_policies.dqn.dense_step import DenseGradient
from custom_policies.dqn.losses import (
    LOSSES,
    TARGET_MODES,
    Loss,
    TargetMode,
    autograd_loss,
    keras_accuracy,
    next_state_values,
    td_targets,
)
from custom_policies.dqn.policies import PaperQNetwork, PaperQPolicy, dense_layers
from custom_policies.metrics import ReportsStepMetrics, RunningMeans
from custom_policies.speed.compiled import CompiledStep
from custom_policies.speed.flat import clip_grad_norm, lean_step
from custom_policies.speed.flushing import FlushingDQN
from custom_policies.speed.optimizers import compilable_step, flat_counterpart
from custom_policies.speed.precision import Precision, resolve_precision


class PaperDQN(ReportsStepMetrics, FlushingDQN):
    """SB3's DQN with the settings the paper needs and SB3 lacks.

    :param target_mode: ``online``: Y = r + g max_a Q(s', a), no target network (the paper's DQN);
        ``target``: SB3's Y = r + g max_a Q'(s', a); ``double``: Y = r + g Q'(s', argmax_a Q(s', a)).
    :param loss: ``keras_mse`` (the paper: Keras's MSE between the prediction and the target vector,
        i.e. mean (Q(s,a) - y)^2 / n_actions, as ``model.fit(state, target_vector)`` computes it),
        ``mse`` (mean (Q(s,a) - y)^2) or ``huber`` (SB3's smooth L1).
    :param max_grad_norm: gradient-norm clip, or None for no clipping (the paper).
    :param exploration_decay: if set, epsilon = max(final, initial * decay ** n_gradient_steps),
        the paper's multiplicative decay; if None, SB3's linear schedule.
    :param target_update_interval: env steps between target updates as in SB3, or ``"episode"``
        for one update theta' <- (1 - tau) theta' + tau theta at each episode's end.
    :param precision: ``fp32``, ``bf16`` (the features extractor runs under bf16 autocast in every
        forward pass; the dense layers, loss and optimizer stay fp32) or ``auto`` (bf16 where the
        CPU or GPU runs it natively, else fp32).
    :param channels_last: convert a convolutional Q-network to torch's channels_last layout.
    :param compile: run each gradient step's loss (forward, targets, loss, accuracy; autograd then
        runs its compiled backward) and the optimizer's update through ``torch.compile``
        (:class:`~custom_policies.speed.compiled.CompiledStep`: Inductor's disk cache, CUDA graphs on a
        GPU, eager with one warning where compiling fails). Off by default: on this project's
        2-core CPUs a process pays about 4 s to compile with the cache warm (over 20 s cold) and
        saves about 0.4 ms a gradient step on the paper's network, so it pays only beyond some
        10,000 gradient steps, and compiled kernels change the floating-point order (the eager
        path gives SB3-identical arithmetic). docs/speed.md has the measurements.
    :param flush_denormal: (:class:`~custom_policies.speed.lean.FlushesDenormals`'s, default true) train
        with denormal floats flushed to zero, as the paper's TensorFlow does. RMSprop's
        square averages of never-updated weights decay into denormals, which make its step several
        times slower; the paper's runs give the same episodes either way.
    Other parameters are SB3's. Each gradient step also computes the paper's "accuracy"
    (:func:`keras_accuracy`); loss and accuracy reach the episode logger through
    :class:`~custom_policies.metrics.ReportsStepMetrics`.
    """

    step_metric_names: ClassVar[tuple[str, ...]] = ("loss", "accuracy")

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        **DQN.policy_aliases,
        "PaperQPolicy": PaperQPolicy,
    }

    def __init__(
        self,
        policy: str | type[PaperQPolicy],
        env: Any,
        *,
        target_mode: TargetMode = "target",
        loss: Loss = "huber",
        max_grad_norm: float | None = 10,
        exploration_decay: float | None = None,
        target_update_interval: int | Literal["episode"] = 10000,
        precision: Precision = "fp32",
        channels_last: bool = True,
        compile: bool = False,
        **kwargs: Any,
    ) -> None:
        if target_mode not in TARGET_MODES:
            raise ValueError(f"target_mode must be one of {TARGET_MODES}, got {target_mode!r}")
        if loss not in LOSSES:
            raise ValueError(f"loss must be one of {LOSSES}, got {loss!r}")
        self.target_mode = target_mode
        self.loss = loss
        self.exploration_decay = exploration_decay
        self.precision = precision
        self.channels_last = channels_last
        self.compile = compile
        self.target_update_per_episode = target_update_interval == "episode"
        self._episode_ended = False
        steps = 1 if self.target_update_per_episode else int(target_update_interval)
        super().__init__(
            policy,
            env,
            # None (no clipping) is handled in train(); SB3 only stores the value, though typed float.
            max_grad_norm=max_grad_norm,
            target_update_interval=steps,
            **kwargs,
        )

    def _setup_model(self) -> None:
        # Resolved here, so that a model loaded on other hardware picks its own precision.
        self.policy_kwargs["features_dtype"] = resolve_precision(self.precision, self.device)
        optimizer_class = self.policy_kwargs.get("optimizer_class", th.optim.Adam)  # SB3's default
        self.policy_kwargs["optimizer_class"] = flat_counterpart(optimizer_class)
        self.replay_buffer_class = lean_buffer_class(self)  # SB3's ReplayBuffer's samples, minus a copy
        super()._setup_model()
        self.step_metrics = RunningMeans()
        self.exploration_rate = self._scheduled_exploration_rate()
        if self.target_mode == "online":
            # No target network: alias it to the online one, so no copy is kept or saved (for the
            # paper's CNN that is 536 MB of memory and of model.zip).
            self.policy.q_net_target = self.policy.q_net
            self._create_aliases()
        self._steps: tuple[CompiledStep[..., tuple[th.Tensor, th.Tensor]], CompiledStep[[], Any]] | None = (
            None
        )
        self._dense: DenseGradient | Literal[False] | None = False  # False: not decided yet
        self._convolutional = any(isinstance(m, nn.Conv2d) for m in self.policy.modules())
        if self._convolutional and self.channels_last:
            # Module.to accepts memory_format at runtime (torch docs), but its typed overloads omit it.
            self.policy.to(memory_format=th.channels_last)  # type: ignore[call-overload]

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """SB3's epsilon-greedy predict, in inference mode (no autograd bookkeeping at all)."""
        with th.inference_mode():
            return super().predict(observation, state, episode_start, deterministic)

    def set_parameters(
        self,
        load_path_or_dict: str | dict[str, th.Tensor],
        exact_match: bool = True,
        device: th.device | str = "auto",
    ) -> None:
        """SB3's loader; without a target network, the online weights fill the aliased target's keys
        (older files kept a stale target copy there, which must not overwrite the online network)."""
        if self.target_mode == "online":
            params: dict[str, Any]  # {"policy": state dict, "policy.optimizer": ...}; SB3 types it loosely
            if isinstance(load_path_or_dict, dict):
                params = dict(load_path_or_dict)
            else:
                _, params, _ = load_from_zip_file(load_path_or_dict, device=device)
            policy = dict(params["policy"])
            online = {k.removeprefix("q_net."): v for k, v in policy.items() if k.startswith("q_net.")}
            policy.update({f"q_net_target.{k}": v for k, v in online.items()})
            merged: dict[str, Any] = {**params, "policy": policy}
            load_path_or_dict = merged
        super().set_parameters(load_path_or_dict, exact_match, device)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "step_metrics", "_steps", "_dense"]

    def _scheduled_exploration_rate(self) -> float:
        if self.exploration_decay is None:
            return float(self.exploration_schedule(self._current_progress_remaining))
        decayed = self.exploration_initial_eps * self.exploration_decay**self._n_updates
        return max(self.exploration_final_eps, decayed)

    def update_target(self) -> None:
        """theta' <- (1 - tau) theta' + tau theta (batch-norm statistics copied), as SB3 does."""
        polyak_update(self.q_net.parameters(), self.q_net_target.parameters(), self.tau)
        polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)

    def _store_transition(
        self,
        replay_buffer: ReplayBuffer,
        buffer_action: np.ndarray,
        new_obs: np.ndarray | dict[str, np.ndarray],
        reward: np.ndarray,
        dones: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)
        self._episode_ended = bool(np.any(dones))

    def _on_step(self) -> None:
        """After each env step: the target update (per step count or per episode) and epsilon."""
        self._n_calls += 1
        if self.target_update_per_episode:
            due = self._episode_ended
        else:
            due = self._n_calls % max(self.target_update_interval // self.n_envs, 1) == 0
        if due and self.target_mode != "online":
            self.update_target()
        self.exploration_rate = self._scheduled_exploration_rate()
        self.logger.record("rollout/exploration_rate", self.exploration_rate)

    def _online_q_values(self, obs: th.Tensor, next_obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Q(s, .) with gradient and the online Q(s', .) without, for a convolutional network.

        The features of s' are computed without gradient (a convolution's backward over a doubled
        batch would cost more than this second forward); both batches then go through each dense
        layer in one matrix product, which reads the weights once: for the paper's CNN, 536 MB less
        memory traffic per step. (A dense network makes two passes instead: one pass over both
        batches would double the backward's matrix products, for zero gradients.)
        """
        q_net = self.q_net
        if not isinstance(q_net, PaperQNetwork):  # SB3's own QNetwork: one batched forward
            both = q_net(th.cat((obs, next_obs)))
        else:
            features = q_net.extract_features(obs, q_net.features_extractor)
            with th.no_grad():
                next_features = q_net.extract_features(next_obs, q_net.features_extractor)
            both = q_net.head(th.cat((features, next_features)))
        return both[: len(obs)], both[len(obs) :].detach()

    def _next_state_values(self, next_obs: th.Tensor, next_online: th.Tensor | None = None) -> th.Tensor:
        """max_a Q'(s', a), max_a Q(s', a) or Q'(s', argmax_a Q(s', a)) per target mode, without gradient.

        :param next_online: the online Q(s', .) where the caller already has it.
        """
        with th.no_grad():
            if next_online is None and self.target_mode != "target":
                next_online = self.q_net(next_obs)
            return next_state_values(self.target_mode, next_online, lambda: self.q_net_target(next_obs))

    def _q_values_and_targets(self, obs: th.Tensor, next_obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Q(s, .) with gradient and the next-state values without."""
        if self.target_mode == "target" or not self._convolutional:
            return self.q_net(obs), self._next_state_values(next_obs)
        q_values, next_online = self._online_q_values(obs, next_obs)
        return q_values, self._next_state_values(next_obs, next_online)

    def _loss_and_accuracy(
        self,
        obs: th.Tensor,
        next_obs: th.Tensor,
        actions: th.Tensor,
        rewards: th.Tensor,
        dones: th.Tensor,
        discounts: th.Tensor | float,
    ) -> tuple[th.Tensor, th.Tensor]:
        """One batch's loss (with gradient) and the paper's accuracy: the part of a step that compiles."""
        q_values, next_values = self._q_values_and_targets(obs, next_obs)
        actions = actions.long()
        targets = td_targets(rewards, dones, discounts, next_values)
        loss = autograd_loss(self.loss, q_values, actions, targets)
        with th.no_grad():
            accuracy = keras_accuracy(q_values, actions, targets)
        return loss, accuracy

    def _step_functions(
        self,
    ) -> tuple[CompiledStep[..., tuple[th.Tensor, th.Tensor]], CompiledStep[[], Any]]:
        """The loss and the optimizer update, compiled (``compile``) or eager; built at the first step."""
        if self._steps is None:
            name, optimizer = type(self).__name__, self.policy.optimizer
            update = compilable_step(optimizer) if self.compile else lean_step(optimizer)
            mode = "reduce-overhead" if self.device.type == "cuda" else None  # CUDA graphs
            self._steps = (
                CompiledStep(self._loss_and_accuracy, f"{name} loss", self.compile, mode),
                CompiledStep(update, f"{name} optimizer update", self.compile, mode),
            )
        return self._steps

    def _dense_gradient(self) -> DenseGradient | None:
        """The written-out backward pass where it applies (a dense ReLU network or head after a
        features extractor, eager; a gradient-norm clip then runs on its gradients as on autograd's)."""
        if self._dense is False:
            self._dense = None
            head = self._convolutional
            written = not self.compile and speed.enabled("written")
            layers = dense_layers(self.q_net, head) if written else None
            target = dense_layers(self.q_net_target, head) if layers is not None else None
            if layers is not None and target is not None:
                trunks = (self.q_net, self.q_net_target) if head else None
                self._dense = DenseGradient(layers, target, trunks)  # type: ignore[arg-type]  # PaperQNetworks
        return self._dense

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        loss_step, optimizer_step = self._step_functions()
        dense = self._dense_gradient()
        parameters = list(self.policy.parameters())  # once: clip_grad_norm reads their gradients
        losses, accuracies = [], []
        for _ in range(gradient_steps):
            assert self.replay_buffer is not None, "train() runs after _setup_model"
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            discounts = data.discounts if data.discounts is not None else self.gamma
            batch = (data.observations, data.next_observations, data.actions, data.rewards, data.dones)
            if dense is not None:  # gradients written in place, autograd's bit for bit
                loss, accuracy = dense.step(self.target_mode, self.loss, *batch, discounts)
            else:
                loss, accuracy = loss_step(*batch, discounts)
                # Gradients stay allocated (zeroed in place): no fresh gradient buffers at each step.
                self.policy.optimizer.zero_grad(set_to_none=False)
                loss.backward()
            if self.max_grad_norm is not None:
                clip_grad_norm(parameters, self.max_grad_norm)
            optimizer_step()
            losses.append(loss.item())
            accuracies.append(accuracy.item())
            self.step_metrics.add(loss=losses[-1], accuracy=accuracies[-1])
        self._n_updates += gradient_steps
        self.exploration_rate = self._scheduled_exploration_rate()
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        for name, values in (("train/loss", losses), ("train/accuracy", accuracies)):
            self.logger.record(name, values[0] if len(values) == 1 else float(np.mean(values)))
