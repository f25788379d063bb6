"""``python -m bench.bench_cluster``: make reproduce's wall time locally and on a loopback Ray cluster.

Starts a Ray head (no CPUs: the driver's) and two 1-CPU worker nodes on 127.0.0.1 with Ray's
``ray.cluster_utils.Cluster`` (``ray start`` refuses extra nodes on loopback),
then times, each in fresh folders: ``--quick`` locally and with ``--ray``, and one non-quick
experiment x 5 seeds both ways (alternating local and Ray, ``--rounds`` times). Stops the cluster
in every case. Needs the [cluster] extra; run it on a quiet machine.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.common import medians


def reproduce(base: Path, *args: str) -> float:
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy"}
    command = [sys.executable, "-m", "harness.reproduce", "--no-progress", *args]
    command += ["--runs-dir", str(base / "runs"), "--results-dir", str(base / "results")]
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True, env=env)
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--experiment", default="dqn-initial", help="the non-quick experiment (default dqn-initial)"
    )
    parser.add_argument("--rounds", type=int, default=1, help="alternating rounds of the non-quick pair")
    args = parser.parse_args()
    os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"  # the driver connects to 127.0.0.1
    from ray.cluster_utils import Cluster

    head = {"num_cpus": 0, "node_ip_address": "127.0.0.1", "include_dashboard": False}
    cluster = Cluster(initialize_head=True, head_node_args=head, enable_token_auth=False)
    try:
        for _ in range(2):
            cluster.add_node(num_cpus=1, node_ip_address="127.0.0.1")
        address = cluster.address
        walls: dict[str, list[float]] = {}
        with tempfile.TemporaryDirectory() as tmp:
            cases = [("quick, local", ["--quick"]), ("quick, ray", ["--quick", "--ray", address])]
            full = ["--only", args.experiment, "--seeds", "5"]
            for _ in range(args.rounds):
                cases += [
                    (f"{args.experiment} x 5, local", full),
                    (f"{args.experiment} x 5, ray", [*full, "--ray", address]),
                ]
            for index, (name, extra) in enumerate(cases):
                walls.setdefault(name, []).append(
                    reproduce(Path(tmp) / str(index), "--pixel-seeds", "0", *extra)
                )
                print(f"{name}: {walls[name][-1]:.1f} s", flush=True)
        middle = medians(walls)
        local, on_ray = middle[f"{args.experiment} x 5, local"], middle[f"{args.experiment} x 5, ray"]
        print(f"{args.experiment} x 5: ray / local = {on_ray / local:.3f} (goal <= 1.10)")
    finally:
        cluster.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
