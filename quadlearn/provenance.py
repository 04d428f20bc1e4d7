"""Where a result came from: the repository, the git commit of the code, the command that ran, and numpy's SIMD path
(its float64 math, sin or exp, differs in the last bits between paths, and a ten-second trial's contacts can
amplify that to a percent of its distance: a result replays bit for bit only on its own path)."""

from __future__ import annotations

import subprocess
import sys
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent  # the repository: notebooks/, figures/, README.md


@cache
def code_version() -> str:
    """Return the git commit of this checkout, suffixed "-dirty" if code differs from it (results under figures/ and
    runs/, which runs write as they go, do not count), or "unknown". Read once per process, at its first call: a long
    run keeps the code it loaded, whatever is committed while it runs."""
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                                check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".", ":!figures", ":!runs"],
                               cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return commit + ("-dirty" if dirty else "")


SIMD_LEVELS = ("AVX512_SKX", "AVX2")  # numpy's x86 dispatch levels whose float64 math differs, widest first
SIMD_BEFORE_RECORDED = "AVX512_SKX"  # the path of every run that recorded none: the machines of the sessions before
# issue 33, where the committed stores replayed bit for bit (one without AVX-512 does not)


def simd_path() -> str:
    """Return the widest of SIMD_LEVELS numpy dispatches to in this process ("baseline" for none; not x86: the
    machine's name), as NPY_DISABLE_CPU_FEATURES leaves it."""
    import platform

    from numpy._core._multiarray_umath import __cpu_features__

    if platform.machine() not in ("x86_64", "AMD64"):
        return platform.machine()
    return next((level for level in SIMD_LEVELS if __cpu_features__.get(level)), "baseline")


def command_line() -> str:
    """Return how this process was started, relative to the repository: `python -m module args` or `python script
    args`; for anything else (a notebook kernel, whose arguments hold local paths) only the program's name."""
    main = sys.modules.get("__main__")
    spec = getattr(main, "__spec__", None)
    if spec is not None and spec.name.startswith("quadlearn"):
        return " ".join(["python", "-m", spec.name.removesuffix(".__main__"), *sys.argv[1:]])
    script = Path(sys.argv[0]).resolve()
    if script.is_relative_to(ROOT):
        return " ".join(["python", script.relative_to(ROOT).as_posix(), *sys.argv[1:]])
    return script.name
