"""Why grasps fail: one cause per failed trial, from what the trial recorded.

Causes, checked in this order (the first that applies names the trial):

| cause | the record shows |
|---|---|
| no_grasp_found | the proposer returned nothing (`no_proposal`) |
| too_wide | the depth said the object is wider than the opening; the hand tried fully open |
| target_toppled | the target turned > `TOPPLE_DEG` before the lift (pushed over on the approach or while closing) |
| collision_on_approach | the guarded approach stopped > `SHORT_M` short on anything (target rim, neighbour, table) |
| empty_close | the fingers closed on nothing of the target (`missed`) |
| wrong_object | another object rose with the target or instead of it (`other_object_lifted`) |
| slip_on_lift | held after closing, then fell or slid out on the lift or hold (`dropped`, `one_finger_contact`) |
| other | anything else (listed with the trial's own reason) |

For trials with several attempts the first attempt is classified: its failure is the root cause (a target the
first attempt knocked over is often toppled by the time the last one comes).
"""

from __future__ import annotations

from collections import Counter, defaultdict

TOPPLE_DEG = 30.0
SHORT_M = 0.01
CAUSES = ("no_grasp_found", "too_wide", "target_toppled", "collision_on_approach", "empty_close", "wrong_object",
          "slip_on_lift", "other")


def failure_cause(record: dict) -> str | None:
    """The cause of a failed trial (see the module docstring); None for successes and skipped targets."""
    if record["outcome"] in ("success", "skipped"):
        return None
    if record["outcome"] == "no_proposal":
        return "no_grasp_found"
    attempt = record["attempts"][0] if record.get("attempts") else record
    reason = attempt.get("reason") or record["reason"]
    grasp = attempt.get("grasp") or record.get("proposal") or {}
    if grasp.get("too_wide"):
        return "too_wide"
    if (attempt.get("after_close") or {}).get("target_tilt_deg", 0.0) > TOPPLE_DEG:
        return "target_toppled"
    approach = attempt.get("approach") or {}
    if approach.get("contact") and approach.get("short_m", SHORT_M + 1) > SHORT_M:
        return "collision_on_approach"
    if reason in ("missed", "aborted_on_contact"):
        return "empty_close" if reason == "missed" else "collision_on_approach"
    if reason == "other_object_lifted":
        return "wrong_object"
    if reason in ("dropped", "one_finger_contact"):
        return "slip_on_lift"
    return "other"


def failure_table(records: list[dict]) -> dict[str, dict[str, dict[str, int]]]:
    """{method: {material: {cause: count, 'failures': n, 'trials': n}}} over the judged (not skipped) trials."""
    table: dict[str, dict[str, Counter]] = defaultdict(lambda: defaultdict(Counter))
    for record in records:
        if record["outcome"] == "skipped":
            continue
        cell = table[record["method"]][record["material"]]
        cell["trials"] += 1
        cause = failure_cause(record)
        if cause is not None:
            cell["failures"] += 1
            cell[cause] += 1
    return {method: {material: dict(cell) for material, cell in sorted(rows.items())}
            for method, rows in table.items()}


def format_failure_table(table: dict[str, dict[str, dict[str, int]]]) -> str:
    """Markdown: one row per method x material, the failures by cause (share of the judged trials)."""
    lines = ["| method | material | trials | failures | " + " | ".join(c.replace("_", " ") for c in CAUSES) + " |",
             "|" + "---|" * (4 + len(CAUSES))]
    for method, rows in table.items():
        for material, cell in rows.items():
            n = cell["trials"]
            counts = [f"{cell.get(c, 0)} ({100 * cell.get(c, 0) / n:.0f} %)" if cell.get(c) else "0" for c in CAUSES]
            lines.append(f"| {method} | {material} | {n} | {cell.get('failures', 0)} | " + " | ".join(counts) + " |")
    return "\n".join(lines)
