"""Recording episodes as GIF or MP4 via ``render_mode="rgb_array"``."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.errors import missing_extra


def record(
    env_id: str,
    agent: Any,
    path: str | Path,
    *,
    episodes: int = 1,
    seed: int = 0,
    env_kwargs: Mapping[str, Any] | None = None,
    fps: int | None = None,
    stride: int = 1,
) -> dict[str, Any]:
    """Run ``episodes`` episodes of ``agent`` (the first ones of :func:`evaluate` with ``seed``) and save a video.

    Args:
        env_id: env to record.
        agent: the agent.
        path: ``.gif`` (imageio's Pillow writer) or ``.mp4`` (needs ``imageio-ffmpeg``).
        episodes: episodes to record, back to back.
        seed: run seed, as in :func:`benchmarks.evaluation.evaluate`.
        env_kwargs: passed to ``gymnasium.make``; ``render_mode`` is forced to ``rgb_array``.
        fps: frames per second (default: the env's ``render_fps`` / ``stride``, else 10).
        stride: keep every ``stride``-th step's frame (smaller files, same playback speed).

    Returns:
        ``{"path", "frames", "records"}``.
    """
    import imageio.v2 as imageio

    from benchmarks.evaluation import evaluate

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        from benchmarks.errors import UsageError

        raise UsageError(f"--video must end in .gif or .mp4, got {str(path)!r}; e.g. --video episode.gif")
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError as exc:
            raise missing_extra("imageio-ffmpeg", "video") from exc
    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride!r}")
    frames: list[np.ndarray] = []
    meta: dict[str, Any] = {"step": -1}

    def grab(env: Any) -> None:
        if "fps" not in meta:
            meta["fps"] = env.metadata.get("render_fps", 10)
        meta["step"] += 1
        if meta["step"] % stride:
            return
        frame = env.render()
        if frame is not None:
            frames.append(np.asarray(frame, dtype=np.uint8))

    kwargs = {**dict(env_kwargs or {}), "render_mode": "rgb_array"}
    records = evaluate(env_id, agent, episodes, seed, env_kwargs=kwargs, on_step=grab)
    if not frames:
        raise RuntimeError(f"{env_id} returned no rgb_array frames; does it support render_mode='rgb_array'?")
    rate = fps or max(1, round(float(meta.get("fps") or 10) / stride))
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".gif":
        imageio.mimsave(path, frames, duration=1000.0 / rate, loop=0)
    else:
        imageio.mimsave(path, frames, fps=rate, macro_block_size=1)
    return {"path": path, "frames": len(frames), "records": records}
