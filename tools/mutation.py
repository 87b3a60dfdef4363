"""Mutation testing of the laws, Routh, the limits and the supervisor (slow: not in CI).

``pip install -e '.[mutation]'`` then ``python tools/mutation.py [--max-children N]``: runs
mutmut as configured in pyproject.toml ([tool.mutmut]), then prints the score and the
surviving mutants by kind, the table docs/testing.md keeps:

- ``message``: the mutant changes only the text of a message (a string literal, or a
  string replaced by None): behaviour is unchanged;
- ``counter``: the mutant changes the sample counter ``steps``, which the laws use only as
  "started or not" (``steps = 1``, ``+= 2`` and ``-= 1`` are all true after a sample);
- ``behaviour``: anything else, to kill with a test or to explain in docs/testing.md.
"""

from __future__ import annotations

import collections
import re
import subprocess
import sys

MUTMUT = [sys.executable, "-m", "mutmut"]
STRING = re.compile(r"""(f?"(?:[^"\\]|\\.)*"|f?'(?:[^'\\]|\\.)*')""")


def _changed(name: str) -> tuple[str, str]:
    diff = subprocess.run([*MUTMUT, "show", name], capture_output=True, text=True).stdout
    lines = diff.splitlines()
    before = " ".join(l[1:].strip() for l in lines if l.startswith("-") and not l.startswith("--"))
    after = " ".join(l[1:].strip() for l in lines if l.startswith("+") and not l.startswith("++"))
    return before, after


def kind(before: str, after: str) -> str:
    """``message``, ``counter`` or ``behaviour`` (module docstring)."""

    def code(text: str) -> str:
        return STRING.sub("S", text).replace("None", "S")

    if code(before) == code(after):
        return "message"
    return "counter" if "steps" in before else "behaviour"


def main() -> None:
    subprocess.run([*MUTMUT, "run", *sys.argv[1:]], check=False)
    results = subprocess.run(
        [*MUTMUT, "results", "--all", "true"], capture_output=True, text=True
    ).stdout
    status = collections.Counter()
    survivors = collections.defaultdict(list)
    for line in results.splitlines():
        if ":" not in line:
            continue
        name, state = (part.strip() for part in line.rsplit(":", 1))
        status[state] += 1
        if state == "survived":
            before, after = _changed(name)
            survivors[kind(before, after)].append((name, before, after))
    total = sum(status.values())
    killed = status["killed"] + status["timeout"]
    print(f"mutants {total}, killed {killed} ({killed / max(total, 1):.1%}), {dict(status)}")
    for k, rows in survivors.items():
        print(f"\n{k}: {len(rows)}")
        for name, before, after in rows:
            print(f"  {name}: {before[:70]}  =>  {after[:70]}")


if __name__ == "__main__":
    main()
