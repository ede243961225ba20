"""Plain-text tables for the terminal: the summary `drivebench eval` prints."""

from __future__ import annotations


def format_summary(env_id: str, agent: str, seed: int, summary: dict[str, float]) -> str:
    """A two-column table of one evaluation's summary."""
    lines = [f"{agent} on {env_id} (seed {seed}, {int(summary['episodes'])} episodes)"]
    width = max(len(k) for k in summary)
    for key, value in summary.items():
        if key == "episodes":
            continue
        text = f"{value:.1%}" if key.endswith("_rate") else f"{value:.3f}"
        lines.append(f"  {key:<{width}}  {text:>10}")
    return "\n".join(lines)
