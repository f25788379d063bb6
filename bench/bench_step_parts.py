"""The costs behind the DQN step's remaining time, each measured alone on this machine.

- the 32 x 512 x 256 matrix product of the paper network (GFLOP/s, one thread);
- torch's square root over 150,466 floats (the paper network's size): normal values, exact zeros,
  4% zeros (what RMSprop meets with dead ReLU units), denormals, and the clamp-to-2**-126 root
  ChunkedRMSprop takes instead;
- a product over denormals, flushed and not;
- ddqn-initial's greedy ``predict`` alone, and right after a gradient step (the step's working set
  evicts the weights from cache);
- ``import torch._dynamo`` in a fresh process: what torch's optimizers pay at their first
  ``add_param_group`` (SB3's do; the harness's flat optimizers skip it), median of 3;
- the root's cost against the share of exact zeros in one contiguous run (dead units' rows), plain
  and at the floor: where FlatAdam switches (``FlatAdam.floor_share``);
- the gradient-norm clip of the zoo DQN's policy (dqn-zoo: [256, 256], its online and target
  networks), torch's ``clip_grad_norm_(policy.parameters(), 10)`` as SB3 calls it against
  ``custom_policies.speed.flat.clip_grad_norm`` on a list made once;
- qrdqn-zoo's loss at batch 64 and 10 quantiles: sb3-contrib's ``quantile_huber_loss`` and
  autograd's ``backward`` against ``custom_policies.qrdqn.losses.quantile_huber_loss_and_grad``.
Run: .venv/bin/python -m bench.bench_step_parts
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

import numpy as np
import torch as th

from bench.common import per_call


def main() -> None:
    raw = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=raw)
    parser.add_argument("--calls", type=int, default=2000, help="calls per measurement (default 2000)")
    args = parser.parse_args()
    th.set_num_threads(1)
    a, b = th.randn(32, 512), th.randn(512, 256)
    us = per_call(lambda: a @ b, args.calls)
    print(f"32x512x256 product: {us:.1f} us, {2 * 32 * 512 * 256 / us / 1e3:.0f} GFLOP/s")
    n, tiny = 150_466, th.finfo(th.float32).tiny
    out = th.empty(n)
    mixed = th.rand(n)
    mixed[th.rand(n) < 0.04] = 0
    cases = {"normal": th.rand(n), "zeros": th.zeros(n), "4% zeros": mixed, "denormal": th.full((n,), 1e-39)}
    for name, values in cases.items():
        plain = per_call(lambda v=values: th.sqrt(v, out=out), args.calls // 4)
        clamped = per_call(lambda v=values: th.clamp_min(v, tiny, out=out).sqrt_(), args.calls // 4)
        print(f"sqrt, {name:<9}: {plain:7.1f} us; root of max(v, 2**-126): {clamped:7.1f} us")
    for flush in (False, True):
        th.set_flush_denormal(flush)
        us = per_call(lambda: cases["denormal"].mul(0.95), args.calls // 4)
        print(f"product over denormals, flushed {flush}: {us:.1f} us (normal values: ", end="")
        print(f"{per_call(lambda: cases['normal'].mul(0.95), args.calls // 4):.1f} us)")
    th.set_flush_denormal(False)

    from stable_baselines3.common.logger import Logger

    from harness.config.experiment import load_experiment
    from harness.envs.make import make_vec_env
    from harness.training.build import build_model

    config = load_experiment("ddqn-initial", ["algo.learning_starts=200"])
    model = build_model(config, make_vec_env(config, 0), 0)
    model.set_logger(Logger(folder=None, output_formats=[]))
    model.learn(1500)
    model.exploration_rate = 0.0
    obs = np.zeros((1, 4), np.float32)
    alone = per_call(lambda: model.policy.predict(obs), args.calls)
    spent = 0.0
    for _ in range(args.calls // 2):
        model.train(1, 32)
        start = time.perf_counter()
        model.policy.predict(obs)
        spent += time.perf_counter() - start
    after = spent / (args.calls // 2) * 1e6
    print(f"predict: {alone:.1f} us alone, {after:.1f} us right after a gradient step")
    probe = (
        "import time, torch; t = time.perf_counter(); import torch._dynamo; print(time.perf_counter() - t)"
    )
    imports = [float(subprocess.check_output([sys.executable, "-c", probe], text=True)) for _ in range(3)]
    print(f"import torch._dynamo in a fresh process: {statistics.median(imports):.2f} s (median of 3)")
    root_costs(args.calls)
    zoo_parts(args.calls)


def root_costs(calls: int) -> None:
    """sqrt over 150,466 values of which a share, in one run, are exact zeros: plain and floored."""
    n, tiny = 150_466, th.finfo(th.float32).tiny
    out = th.empty(n)
    print("sqrt by share of zeros (one run of them):", end="")
    for share in (0.0, 0.005, 0.01, 0.02, 0.04, 0.08):
        values = th.rand(n) + 0.1
        values[: int(share * n)] = 0
        plain = per_call(lambda v=values: th.sqrt(v, out=out), calls // 4)
        floored = per_call(lambda v=values: th.clamp_min(v, tiny, out=out).sqrt_(), calls // 4)
        print(f" {share:.1%}: {plain:.1f} / {floored:.1f} us;", end="")
    print(" (plain / floored)")


def zoo_parts(calls: int) -> None:
    """The zoo rows' gradient clip and quantile loss, torch's and sb3-contrib's way and the harness's."""
    from sb3_contrib.common.utils import quantile_huber_loss

    from custom_policies.qrdqn.losses import quantile_huber_loss_and_grad
    from custom_policies.speed.flat import clip_grad_norm
    from harness.config.experiment import load_experiment
    from harness.envs.make import make_vec_env
    from harness.training.build import build_model

    config = load_experiment("dqn-zoo")
    policy = build_model(config, make_vec_env(config, 0), 0).policy
    parameters = list(policy.q_net.parameters())
    for param in parameters:
        param.grad = th.randn_like(param) * 1e-3  # under the norm of 10: no clipping, as mostly
    listed = list(policy.parameters())
    torchs = per_call(lambda: th.nn.utils.clip_grad_norm_(policy.parameters(), 10.0), calls)
    ours = per_call(lambda: clip_grad_norm(listed, 10.0), calls)
    print(f"clip_grad_norm_, dqn-zoo's policy: torch's {torchs:.1f} us, the harness's {ours:.1f} us")
    generator = th.Generator().manual_seed(0)
    current, target = th.randn(64, 10, generator=generator), th.randn(64, 10, generator=generator)

    def sb3_contribs() -> None:
        leaf = current.detach().requires_grad_()
        loss = quantile_huber_loss(leaf, target, sum_over_quantiles=True)
        loss.item()
        loss.backward()

    contribs = per_call(sb3_contribs, calls)
    ours = per_call(lambda: quantile_huber_loss_and_grad(current, target)[0].item(), calls)
    print(f"quantile Huber loss and gradient, 64 x 10: sb3-contrib + autograd {contribs:.1f} us, ", end="")
    print(f"the harness's {ours:.1f} us")


if __name__ == "__main__":
    main()
