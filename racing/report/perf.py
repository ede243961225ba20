"""Before and after a racing speed change, from alternated ``drivebench perf racing`` runs."""

from __future__ import annotations

from benchmarks.report import ReportError, Sources, section, table

PERF_AB = "docs/results/perf/racing-ab"
"""Alternated ``drivebench perf racing`` runs of the code before and after a speed change (``about.json`` names both)."""


@section("racing-perf-ab")
def racing_perf_ab(src: Sources) -> str:
    """Before and after a racing speed change: each row's and each ratio's median over alternated perf runs."""
    about = src.json(f"{PERF_AB}/about.json")
    if not isinstance(about, dict) or not {"before", "after", "runs", "how"} <= set(about):
        raise ReportError(f"{PERF_AB}/about.json must name before, after, runs and how")
    sides = {
        side: [src.json(f"{PERF_AB}/{side}-{k}.json") for k in range(1, int(about["runs"]) + 1)]
        for side in ("before", "after")
    }

    def medians(side: str, key: str, field: str) -> dict[str, tuple[str, float]]:
        values: dict[str, list[float]] = {}
        labels: dict[str, str] = {}
        for doc in sides[side]:
            for item in doc[key]:  # type: ignore[index]
                values.setdefault(item["name"], []).append(float(item[field]))
                labels[item["name"]] = item["label"]
        return {name: (labels[name], sorted(v)[len(v) // 2]) for name, v in values.items()}

    body = []
    for key, field, fmt in (("rows", "steps_per_s", "{:,.0f}"), ("ratios", "median", "{:.2f}x")):
        before, after = medians("before", key, field), medians("after", key, field)
        for name, (label, b) in before.items():
            if name in after:
                a = after[name][1]
                body.append([label, fmt.format(b), fmt.format(a), f"{a / b:.2f}"])
    runs_n = int(about["runs"])
    lines = [
        *table(["row", f"before (`{about['before']}`)", f"after (`{about['after']}`)", "after / before"], body),
        "",
        f"Median over {runs_n} runs of each side, alternated on one machine ({about['how']}). "
        f"Sources: `{PERF_AB}/before-1..{runs_n}.json`, `after-1..{runs_n}.json`.",
    ]
    ppo = about.get("ppo_quick")
    if ppo:  # a short PPO training on each side: learning time and transitions/s, per run
        k = range(1, int(ppo["runs"]) + 1)
        t = {side: [src.json(f"{PERF_AB}/ppo-quick-{side}-{i}.json") for i in k] for side in ("before", "after")}
        rows = [
            [
                f"run {i}",
                *(
                    f"{float(t[side][i - 1]['learn_s']):.1f} s, {float(t[side][i - 1]['transitions_per_s']):,.0f}/s"
                    for side in ("before", "after")
                ),
            ]  # type: ignore[index]  # noqa: E501
            for i in k
        ]
        lines += [
            "",
            "PPO's learning phase (`learn_s`, transitions/s) on each side:",
            "",
            *table(["", f"before (`{about['before']}`)", f"after (`{ppo.get('after', about['after'])}`)"], rows),
            "",
            f"{ppo['how']}. Sources: `{PERF_AB}/ppo-quick-<side>-<k>.json`.",
        ]
    return "\n".join(lines)
