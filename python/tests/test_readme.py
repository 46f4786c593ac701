"""The README's Python and shell snippets run as pasted."""

import os
import re
import subprocess
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

REPO = Path(__file__).parents[2]
README = (REPO / "README.md").read_text()


def blocks(lang):
    return re.findall(r"```" + lang + r"\n(.*?)```", README, flags=re.S)


def test_every_python_snippet_runs(tmp_path, monkeypatch):
    snippets = blocks("python")
    assert snippets, "the README has Python snippets"
    # Relative paths in the snippets are the repository's; files they write go to tmp.
    (tmp_path / "scenarios").symlink_to(REPO / "scenarios")
    monkeypatch.chdir(tmp_path)
    for code in snippets:
        exec(compile(code, "README.md", "exec"), {"__name__": "__readme__"})
    assert (tmp_path / "plan.json").is_file()


def test_the_cli_snippets_name_real_commands_and_options(cli_exe):
    exe = cli_exe
    lines = [
        l.split("#")[0].strip()
        for b in blocks("sh")
        for l in b.splitlines()
        if l.strip().startswith("cargo run --release -- ")
    ]
    assert len(lines) >= 8
    for line in lines:
        args = line.removeprefix("cargo run --release -- ").split()
        sub = args[0]
        help_text = subprocess.run(
            [str(exe), sub, "--help"], capture_output=True, text=True, check=True
        ).stdout
        for opt in (a for a in args if a.startswith("--")):
            assert opt in help_text, f"{line}: {opt} is not an option of `{sub}`"
