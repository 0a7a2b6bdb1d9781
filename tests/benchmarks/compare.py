"""Compare the verdicts of two benchmark results files (two machines, or one machine quiet and loaded).

    PYTHONPATH=tests python -m benchmarks.compare A.md B.md [--markdown]

A case is keyed by its name up to the first `` (`` (the rest carries measured numbers) and the
reference's name up to ``:``; a case judged in one file only is listed apart. Prints each file's
yardstick line, the number of judged cases in common, and every case whose verdict differs
(``met`` in one, ``MISSED`` in the other) with both rows' ratio / normalised column; the exit status
is 0 when no verdict differs, 1 otherwise. ``--markdown`` prints the same as a section for RESULTS.md.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

JUDGED = ("met", "MISSED")


def rows(path: Path) -> dict[tuple[str, str], dict]:
    """``{(case, reference): {"verdict", "ratio", "normalised", "target"}}`` of the cases table."""
    out: dict[tuple[str, str], dict] = {}
    in_cases = False
    for line in path.read_text().splitlines():
        if line.startswith("## "):
            in_cases = line.strip() == "## Cases"
            continue
        if not in_cases or not line.startswith("| ") or line.startswith("| case ") or line.startswith("|---"):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split(" | ")]
        if len(cells) == 7:
            name, _ours, ref, ratio, normalised, target, verdict = cells
        elif len(cells) == 6:                      # results written before the yardstick (no normalised column)
            (name, _ours, ref, ratio, target, verdict), normalised = cells, "-"
        else:
            continue
        key = (name.split(" (", 1)[0], ref.split(":", 1)[0])
        out[key] = {"verdict": verdict, "ratio": ratio, "normalised": normalised, "target": target}
    return out


def yardstick_line(path: Path) -> str:
    for line in path.read_text().splitlines():
        if line.startswith("- this run:"):
            return line[2:]
    return "(no yardstick line)"


def machine_line(path: Path) -> str:
    machine, conditions = "(no machine line)", ""
    for line in path.read_text().splitlines():
        if line.startswith("- machine:"):
            machine = line[len("- machine: "):]
        elif line.startswith("- conditions:"):
            conditions = "; " + line[len("- conditions: "):]
    return machine + conditions


def compare(a: Path, b: Path) -> tuple[list[str], int]:
    ra, rb = rows(a), rows(b)
    ja = {k for k, v in ra.items() if v["verdict"] in JUDGED}
    jb = {k for k, v in rb.items() if v["verdict"] in JUDGED}
    common = sorted(ja & jb)
    differ = [k for k in common if ra[k]["verdict"] != rb[k]["verdict"]]
    lines = [f"- A: `{a.name}`: {machine_line(a)}; {yardstick_line(a)}",
             f"- B: `{b.name}`: {machine_line(b)}; {yardstick_line(b)}",
             f"- judged cases in both: {len(common)}; same verdict: {len(common) - len(differ)}; "
             f"different: {len(differ)}"]
    only = sorted(ja ^ jb)
    if only:
        lines.append(f"- judged in one file only ({len(only)}): " + "; ".join(k[0] for k in only[:12])
                     + ("; ..." if len(only) > 12 else ""))
    for k in differ:
        lines.append(f"  - **{k[0]}** ({k[1]}), target {ra[k]['target']}: A {ra[k]['verdict']} "
                     f"(ratio {ra[k]['ratio']}, normalised {ra[k]['normalised']}), B {rb[k]['verdict']} "
                     f"(ratio {rb[k]['ratio']}, normalised {rb[k]['normalised']})")
    return lines, len(differ)


def main(argv=None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    md = "--markdown" in args
    args = [x for x in args if x != "--markdown"]
    if len(args) != 2:
        print(__doc__)
        return 2
    lines, n = compare(Path(args[0]), Path(args[1]))
    if md:
        print("## Verdicts on two runs\n")
    print("\n".join(lines))
    return 0 if n == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
