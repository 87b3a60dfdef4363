"""Every figure in docs/img, and the one command that makes it.

``python tools/docs_images.py`` runs the commands (in a temporary folder) and copies
their figures into docs/img; ``tests/docs_images_test.py`` runs them again and checks
that docs/img holds what they make. ``--slow`` adds the campaign figures (a minute and
more each on two cores), the uniform law on the arm (its runs are golden outputs already) and
the robot comparison and the wipes (simulated robots served in real time: the extras
``franka-sim`` and ``ur-sim``).
"""

from __future__ import annotations

import functools
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from compliant.cli import main

DOCS = Path(__file__).resolve().parents[1] / "docs" / "img"

TARGET = "target={tau_m=0.2, k_m=50.0, k_d=0.05}"
LAG = "controller={type='lag', k_d=0.05, k_s=1.0}"
LAG_FF = "controller={type='lag-feedforward', k_d=0.05, k_s=1.0, alpha=0.002, beta=0.01}"

#: (folder, command): each command writes its figures into ``folder`` (None: the folder's
#: ``BEFORE`` runs it, against a simulator it serves).
COMMANDS: dict[str, list[str] | None] = {
    "reproduce": ["reproduce", "--out", "{out}"],
    "follow": ["run", "proximity-follow", "--out", "{out}"],
    "follow-arm": ["run", "proximity-follow-arm", "--out", "{out}"],
    "avoid": ["run", "proximity-avoid", "--out", "{out}"],
    "avoid-arm": ["run", "proximity-avoid-arm", "--out", "{out}"],
    "stiffness-jump": ["run", "fault-stiffness-jump", "--out", "{out}"],
    "contact-loss": ["run", "fault-contact-loss", "--out", "{out}"],
    "pi": ["analyze", "paper-6.1", "--plot", "{out}"],
    "pi-rigid": ["analyze", "paper-6.1", "--rigid", "--plot", "{out}"],
    "lag": ["analyze", "paper-6.2", "--set", TARGET, "--set", LAG, "--rigid", "--plot", "{out}"],
    "lag-ff": [
        "analyze",
        "paper-6.2",
        "--set",
        TARGET,
        "--set",
        LAG_FF,
        "--rigid",
        "--plot",
        "{out}",
    ],
    "uniformity": ["campaign", "paper-uniformity", "--workers", "2", "--out", "{out}"],
    "uniform-5": ["campaign", "uniformity-5-decades", "--workers", "2", "--out", "{out}"],
    "impact": ["campaign", "impact-null-space", "--workers", "2", "--out", "{out}"],
    "limit": ["campaign", "stiffness-limit-null-space", "--workers", "2", "--out", "{out}"],
    "arm-stability": ["campaign", "arm-stability", "--workers", "2", "--out", "{out}"],
    "uniform": ["run", "uniform", "--out", "{out}"],
    "uniform-arm": ["run", "uniform-arm", "--out", "{out}"],
    "robot": [
        "compare",
        "{out}/simulated Franka",
        "{out}/arm model",
        "--out",
        "{out}/franka-vs-arm.png",
        "--title",
        "franka-press on the simulated Franka (franky-sim) and on the project's arm model",
    ],
    "wipe-arm": ["run", "wipe-arm", "--out", "{out}"],
    "wipe-flat-arm": ["run", "wipe-flat-arm", "--out", "{out}"],
    "franka-wipe": None,
    "franka-wipe-flat": None,
    "ur-wipe": None,
}

#: docs/img name -> (folder, file the command writes)
IMAGES = {
    **{
        f"{n}.png": ("reproduce", f"{n}.png")
        for n in (
            "fig16a",
            "fig16b",
            "fig17a",
            "fig17b",
            "fig16a-arm",
            "fig17a-arm",
            "fig17b-arm",
            "adaptive-pid",
            "arm-tracking",
            "paper-6.2-arm-torques",
            "arm",
        )
    },
    "proximity-follow.png": ("follow", "proximity.png"),
    "proximity-follow-arm.png": ("follow-arm", "proximity.png"),
    "proximity-avoid.png": ("avoid", "proximity.png"),
    "proximity-avoid-arm.png": ("avoid-arm", "proximity.png"),
    "fault-stiffness-jump.png": ("stiffness-jump", "figure.png"),
    "fault-contact-loss.png": ("contact-loss", "figure.png"),
    "rlocus-pi.png": ("pi-rigid", "rlocus.png"),
    "sampled-limit-pi.png": ("pi", "sampled-limit.png"),
    "rlocus-lag.png": ("lag", "rlocus.png"),
    "rlocus-lag-feedforward.png": ("lag-ff", "rlocus.png"),
    "uniformity-metrics.png": ("uniformity", "metrics.png"),
    "uniformity-stability.png": ("uniformity", "stability.png"),
    "uniform-5-decades-metrics.png": ("uniform-5", "metrics.png"),
    "uniform-5-decades-stability.png": ("uniform-5", "stability.png"),
    "impact-null-space-metrics.png": ("impact", "metrics.png"),
    "stiffness-limit-null-space.png": ("limit", "stability.png"),
    "arm-stability.png": ("arm-stability", "stability.png"),
    "uniform.png": ("uniform", "figure.png"),
    "uniform-arm-10.png": ("uniform-arm", "figure-k_en=10.png"),
    "uniform-arm-10000.png": ("uniform-arm", "figure-k_en=10000.png"),
    "franka-vs-arm.png": ("robot", "franka-vs-arm.png"),
    "wipe-arm.png": ("wipe-arm", "wipe.png"),
    "franka-wipe.png": ("franka-wipe", "wipe.png"),
    "ur-wipe.png": ("ur-wipe", "wipe.png"),
    "wipe-flat-arm.png": ("wipe-flat-arm", "wipe.png"),
    "franka-wipe-flat.png": ("franka-wipe-flat", "wipe.png"),
}
SLOW = {
    "uniformity",
    "uniform-5",
    "impact",
    "limit",
    "arm-stability",
    "uniform-arm",
    "robot",
    "wipe-arm",
    "wipe-flat-arm",
    "franka-wipe",
    "franka-wipe-flat",
    "ur-wipe",
}


def served(kind: str, scenario: str, out: Path) -> None:
    """``scenario`` on a simulated robot of ``kind`` (served in its own process, on
    127.0.0.1, in real time), its files written to ``out``."""
    cli = [sys.executable, "-m", "compliant.cli"]
    server = subprocess.Popen([*cli, "robot-sim", kind, scenario], stdout=subprocess.PIPE)
    try:
        assert server.stdout is not None and server.stdout.readline()  # serving
        robot = ["robot", scenario, "--robot", kind, "--host", "127.0.0.1"]
        done = subprocess.run([*cli, *robot, "--out", str(out)], check=False)
        if done.returncode not in (0, 1):  # 1: its verdict (franka-wipe-flat's may be)
            raise subprocess.CalledProcessError(done.returncode, done.args)
    finally:
        server.terminate()
        server.wait()
        if server.stdout is not None:
            server.stdout.close()


def robot_runs(out: Path) -> None:
    """The two runs the robot comparison draws: franka-press on a simulated Franka and
    franka-press-arm on the arm model."""
    served("franka", "franka-press", out / "simulated Franka")
    cli = [sys.executable, "-m", "compliant.cli"]
    run = [*cli, "run", "franka-press-arm", "--out", str(out / "arm model")]
    subprocess.run(run, check=False)  # its verdict may exit 1 (the arm model rings)


#: Runs a folder's command needs first.
BEFORE = {
    "robot": robot_runs,
    "franka-wipe": functools.partial(served, "franka", "franka-wipe"),
    "franka-wipe-flat": functools.partial(served, "franka", "franka-wipe-flat"),
    "ur-wipe": functools.partial(served, "ur", "ur-wipe"),
}


def make(root: Path, folders: set[str]) -> dict[str, Path]:
    """Run the commands of ``folders`` under ``root``; the docs images they made, by name."""
    for folder in sorted(folders):
        if folder in BEFORE:
            BEFORE[folder](root / folder)
        command = COMMANDS[folder]
        if command is None:
            continue
        args = [a.replace("{out}", str(root / folder)) for a in command]
        try:
            main(args)
        except SystemExit as exc:  # a command's verdict may exit 1; it wrote its files
            if exc.code not in (0, 1, None):
                raise
    return {
        name: root / folder / file
        for name, (folder, file) in IMAGES.items()
        if folder in folders and (root / folder / file).exists()
    }


if __name__ == "__main__":
    folders = set(COMMANDS) if "--slow" in sys.argv else set(COMMANDS) - SLOW
    with tempfile.TemporaryDirectory() as tmp:
        for name, path in make(Path(tmp), folders).items():
            shutil.copyfile(path, DOCS / name)
            print(f"docs/img/{name}")
