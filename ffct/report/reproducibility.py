"""How the report was made: command, machine, versions, time per section."""

from __future__ import annotations

import platform
import time

from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import table

__all__ = ["build"]


def build(ctx: ReportContext) -> SectionOutput:
    """The command, executor, machine, versions and seconds per section."""
    from ffct import __version__
    from ffct.bench import machine_info

    info = machine_info()
    seconds = dict(ctx.results.get("seconds", {}))  # type: ignore[arg-type]
    elapsed = time.perf_counter() - float(ctx.results.get("started", time.perf_counter()))
    rows = [(k, f"{v:.2f}") for k, v in seconds.items()]
    versions = ", ".join(f"{k} {v}" for k, v in info["versions"].items())  # type: ignore[union-attr]
    command = ctx.command or (f"ffct reproduce --out {ctx.out}" + (" --fast" if ctx.fast else "")
                              + (" --full" if ctx.full else "") + f" --seed {ctx.seed}")
    text = [
        f"`{command}` (ffct {__version__}), executor: {ctx.executor!r}; seed {ctx.seed} "
        "(every random draw: Monte-Carlo samples, sensing noise, camera grid origins); "
        f"{ctx.points} points per sweep, "
        f"{ctx.grid_step:g} deg configuration grid, {ctx.samples} Monte-Carlo samples. "
        f"Machine: {info['cpu']}, {info['cores']} cores, {platform.system()}; {versions}.",
        "",
        f"Built in {elapsed:.1f} s (before this section). Seconds per section:",
        "",
        table(["section", "s"], rows),
    ]
    return SectionOutput("\n".join(text))
