"""Cold and warm time of the README's first command, ``granflow run vibrated --bc new``.

Cold: a fresh copy of the package with no ``__pycache__`` (numba compiles every kernel);
warm: the same command again (kernels loaded from numba's cache). Wall seconds of the whole
command, interpreter start included; the load average is printed beside (2 shared cores).

    .venv/bin/python benchmarks/first_run.py
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"


def timed(cmd: list[str], cwd: Path, env: dict) -> tuple[float, str]:
    t = time.perf_counter()
    p = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, check=True)
    return time.perf_counter() - t, p.stderr


def main() -> None:
    with tempfile.TemporaryDirectory(prefix="granflow-cold-") as td:
        td = Path(td)
        shutil.copytree(SRC, td / "src", ignore=shutil.ignore_patterns("__pycache__"))
        env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
        env["PYTHONPATH"] = str(td / "src")
        cmd = [sys.executable, "-m", "granflow.cli", "run", "vibrated", "--bc", "new", "--quiet",
               "--out", "vib-new.nc"]
        load0 = os.getloadavg()[0]
        cold, err = timed(cmd, td, env)
        warm, err2 = timed(cmd, td, env)
        load1 = os.getloadavg()[0]
        print(f"cold first run: {cold:.1f} s (compile notice printed: {'compiling' in err})")
        print(f"warm run:       {warm:.1f} s (compile notice printed: {'compiling' in err2})")
        print(f"load average (1 min) before/after: {load0:.2f} / {load1:.2f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
