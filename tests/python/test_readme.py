"""README.md runs as written, and the documents' links resolve.

`test_every_readme_command_runs` takes every line of the README's ```sh blocks, in order, and runs it
with bash from the repository root, failing on the first command that exits non-zero. The install
command runs as written with `CARGO_INSTALL_ROOT` pointing at a temporary folder (it reuses the
release build in the workspace's target directory), and the tour then runs the binary it installed,
first on PATH. Not run: `scripts/test-all.sh` (this test is part of it, so running it here would
recurse) and the Python package's `pip install` (test-all.sh runs that install and its tests).

`test_document_links_resolve` checks every relative link and image of README.md, CHANGELOG.md,
ARCHITECTURE.md and docs/*.md: the file exists, and a `#fragment` names a heading of that file.
"""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
README = REPO / "README.md"

# Commands that are not run, with the reason.
NOT_RUN = {
    "scripts/test-all.sh": "runs every test, this one included: it would recurse",
    "pip": "scripts/test-all.sh runs this install itself (pip install ./crates/python into .venv-py, "
           "then the package's tests); here it would rebuild the extension into the test's own venv",
}


def shell_commands(markdown: str) -> list[str]:
    """Every non-empty, non-comment line of the ```sh blocks, in document order."""
    commands, inside = [], False
    for line in markdown.splitlines():
        fence = line.strip()
        if fence.startswith("```"):
            inside = not inside and fence == "```sh"
            continue
        if inside and fence and not fence.startswith("#"):
            commands.append(fence)
    return commands


def program(command: str) -> str:
    """The command's first word (what NOT_RUN is keyed by)."""
    return command.split()[0]


def test_readme_is_short_and_has_the_two_commands():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 300, "README.md is for users: at most 300 lines"
    programs = [program(c) for c in shell_commands(text)]
    assert "scripts/demo.sh" in programs, "the README shows the main job"
    assert "scripts/test-all.sh" in programs, "the README shows the test command"
    assert programs.count("curvbake") >= 6, "the tour runs the CLI's commands"


def test_every_readme_command_runs(tmp_path: Path):
    commands = shell_commands(README.read_text(encoding="utf-8"))
    root = tmp_path / "cargo-root"
    env = dict(os.environ, CARGO_INSTALL_ROOT=str(root))
    env["PATH"] = f"{root / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    ran = 0
    for command in commands:
        if program(command) in NOT_RUN:
            continue
        if program(command) == "curvbake":
            assert (root / "bin" / "curvbake").is_file(), f"`{command}` runs before the install command"
        proc = subprocess.run(["bash", "-euo", "pipefail", "-c", command], cwd=REPO, env=env,
                              capture_output=True, text=True, timeout=900)
        assert proc.returncode == 0, (f"README command failed (exit {proc.returncode}): {command}\n"
                                      f"stdout: {proc.stdout[-2000:]}\nstderr: {proc.stderr[-4000:]}")
        ran += 1
    assert ran == len(commands) - sum(program(c) in NOT_RUN for c in commands)
    # The tour's outputs are there and not empty (a command that exits 0 and writes nothing fails).
    for name in ["spot.glb", "spot.json", "fandisk.gltf", "curvature_lighting.glsl", "spot.profile.json",
                 "spot.lit.glb", "spot.png", "spot.overcast.json", "spot.html", "spot.scale.glb",
                 "spot.map.glb", "spot.curvature.png", "summary.json", "batch/spot.glb"]:
        path = REPO / "out" / "tour" / name
        assert path.is_file() and path.stat().st_size > 0, f"the tour did not write {path}"


def slug(heading: str) -> str:
    """GitHub's anchor for a Markdown heading."""
    text = heading.strip().lower().replace("`", "")
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(path: Path) -> set[str]:
    out, inside = set(), False
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.strip().startswith("```"):
            inside = not inside
        elif not inside and line.startswith("#"):
            out.add(slug(line.lstrip("#")))
    return out


LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


@pytest.mark.parametrize("doc", ["README.md", "CHANGELOG.md", "ARCHITECTURE.md",
                                 *sorted(str(p.relative_to(REPO)) for p in (REPO / "docs").glob("*.md"))])
def test_document_links_resolve(doc: str):
    path = REPO / doc
    broken = []
    for target in LINK.findall(path.read_text(encoding="utf-8")):
        if re.match(r"^[a-z]+:", target):
            continue  # absolute URL: not checked (no network)
        file_part, _, fragment = target.partition("#")
        dest = (path.parent / file_part).resolve() if file_part else path
        if not dest.exists():
            broken.append(f"{target}: no such file")
        elif fragment and dest.suffix == ".md" and fragment not in anchors(dest):
            broken.append(f"{target}: no heading '#{fragment}' in {dest.relative_to(REPO)}")
    assert not broken, f"{doc}: broken links:\n" + "\n".join(broken)


def help_text(exe: Path, *args: str) -> str:
    proc = subprocess.run([str(exe), *args, "--help"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_guide_documents_every_command_and_flag(curvbake_exe: Path):
    """docs/guide.md names every subcommand and every flag that `curvbake <command> --help` lists."""
    guide = (REPO / "docs" / "guide.md").read_text(encoding="utf-8")
    top = help_text(curvbake_exe)
    commands = re.findall(r"^  ([a-z][a-z-]*)\s{2,}", top.split("Commands:", 1)[1].split("Options:", 1)[0], re.M)
    commands = [c for c in commands if c != "help"]
    assert len(commands) >= 5, top
    missing = []
    for command in commands:
        if f"`curvbake {command}" not in guide and f"## `curvbake {command}`" not in guide:
            missing.append(f"curvbake {command}")
        for flag in re.findall(r"^\s+(?:-\w, )?(--[a-z][a-z0-9-]*)", help_text(curvbake_exe, command), re.M):
            if flag not in ("--help", "--version") and f"`{flag}" not in guide:
                missing.append(f"curvbake {command} {flag}")
    assert not missing, "docs/guide.md does not document: " + ", ".join(missing)


def test_security_promises_name_tests_that_exist():
    """Every test docs/security.md names as backing a promise is a test function in tests/."""
    text = (REPO / "docs" / "security.md").read_text(encoding="utf-8")
    named = set(re.findall(r"`(?:tests/\w+\.rs::)?([a-z]+(?:_[a-z0-9]+){3,})`", text))
    sources = {p: p.read_text(encoding="utf-8") for p in (REPO / "tests").glob("*.rs")}
    assert len(named) >= 10, named
    missing = sorted(n for n in named if not any(f"fn {n}(" in s for s in sources.values()))
    assert not missing, f"docs/security.md names tests that do not exist: {missing}"
