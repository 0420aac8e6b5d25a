"""High-level entry points of continuum runs (used by the CLI, reproduce and sweeps)."""

from __future__ import annotations

from pathlib import Path

from ..atomic import probe_writable, write_netcdf
from ..config import RunConfig, load_config
from .observers import ProgressBar
from .runner import prepare, run


def default_output(cfg: RunConfig) -> Path:
    return Path(f"{cfg.scenario}-{cfg.bc}.nc")


def check_writable(path: Path) -> None:
    """Fail early (before a long run) if ``path`` cannot be written: a one-line error."""
    from ..errors import GranflowError

    try:
        probe_writable(path.parent)
    except OSError as exc:
        raise GranflowError(f"cannot write --out '{path}': {exc.strerror or exc}") from None


def run_to_file(preset_or_config: str, bc: str | None = None, overrides: list[str] | None = None,
                out: Path | None = None, resume: bool = False, progress: bool = True,
                cfg: RunConfig | None = None):
    """Resolve the config, run with a progress bar and a checkpoint beside OUT, write OUT."""
    cfg = cfg or load_config(preset_or_config, overrides, bc=bc)
    out = Path(out) if out is not None else default_output(cfg)
    if out.exists() and out.is_dir():
        from ..errors import GranflowError

        raise GranflowError(f"--out '{out}' is a folder; give a file name ending in .nc")
    check_writable(out)
    ckpt = out.with_name(out.name + ".ckpt.npz")
    prepared = prepare(cfg)  # validates before any output or progress bar appears
    bar = ProgressBar(f"{cfg.scenario} bc={cfg.bc}", enabled=progress)
    ds, _ = run(cfg, checkpoint=ckpt, resume=resume, prepared=prepared, observers=[bar])
    write_netcdf(ds, out)
    if ckpt.exists():
        ckpt.unlink()
    return out, ds
