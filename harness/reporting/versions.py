"""The environment a report was made in: Python, the platform, the CPU and the packages' versions
(results/versions.txt). Results depend on the CPU: torch's kernels sum in a processor-dependent order."""

from __future__ import annotations

import platform
from importlib import metadata
from pathlib import Path

PACKAGES = (
    "cartpole-harness",
    "torch",
    "stable_baselines3",
    "sb3_contrib",
    "gymnasium",
    "numpy",
    "pandas",
    "scipy",
    "optuna",
    "matplotlib",
    "box2d",
)


def cpu_text(cpuinfo: Path = Path("/proc/cpuinfo")) -> str:
    """The processor's model and vendor (Linux's ``cpuinfo``; elsewhere ``platform.processor()``).

    Results depend on it: torch's CPU kernels sum in an order that depends on the processor, so
    the same code, packages and seeds give other episodes on an AMD EPYC than on Intel machines.
    """
    try:
        fields = dict(line.split(":", 1) for line in cpuinfo.read_text().splitlines() if ":" in line)
    except OSError:
        return platform.processor() or "unknown"
    fields = {key.strip(): value.strip() for key, value in fields.items()}
    model, vendor = fields.get("model name", platform.processor() or "unknown"), fields.get("vendor_id")
    return f"{model} ({vendor})" if vendor else model


def versions_text() -> str:
    """Python, the platform, the CPU and the installed versions of the packages the results depend on."""
    lines = [f"python {platform.python_version()}", f"platform {platform.platform()}", f"cpu {cpu_text()}"]
    for name in PACKAGES:
        try:
            lines.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            lines.append(f"{name} not installed")
    return "\n".join(lines) + "\n"
