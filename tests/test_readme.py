"""The README's two set-up commands are the ones CI and users run; keep them honest."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def commands() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    return re.findall(r"```bash\n(.+?)\n```", text)[:2]


def test_readme_starts_with_the_main_job_and_the_tests() -> None:
    main, tests = commands()
    assert "pip install torch==2.13.0" in main and main.endswith(
        "missionkit run missions/uris_follow.yaml"
    )
    assert "pip install torch==2.13.0" in tests and ".[test]" in tests


def test_ci_runs_the_readme_test_command() -> None:
    test_command = commands()[1].split("&&")[-1].strip()
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert test_command in [line.strip() for line in ci]
    assert "pip install -q torch==2.13.0" in ci or any("torch==2.13.0" in c for c in ci)
    assert any(line.startswith("ruff check") for line in ci)
    assert any(line.startswith("mypy missionkit") for line in ci)


def test_the_readmes_missions_validate(tmp_path: Path) -> None:
    """Its whole missions load; a fragment of ``tasks`` loads in the first whole mission."""
    import yaml

    from missionkit.mission.loader import load_mission

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = [yaml.safe_load(b) for b in re.findall(r"```yaml\n(.+?)\n```", text, re.S)]
    whole = [b for b in blocks if "vehicle" in b]
    fragments = [b for b in blocks if set(b) == {"tasks"}]
    assert whole and fragments and len(whole) + len(fragments) == len(blocks)
    for k, block in enumerate([*whole, *({**whole[0], **f} for f in fragments)]):
        path = tmp_path / f"m{k}.yaml"
        path.write_text(yaml.safe_dump(block), encoding="utf-8")
        load_mission(path)


def test_the_readmes_python_runs(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Its Python examples run as written, but shorter."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.+?)\n```", text, re.S)
    assert blocks
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("SB3_LOGDIR", str(tmp_path))  # SB3's logger folder, not in /tmp
    shorter = {"total_timesteps=4000": "total_timesteps=40", "range(16)": "range(2)"}
    for code in blocks:
        short = code
        for long, brief in shorter.items():
            short = short.replace(long, brief)
        assert short != code
        exec(compile(short, "README.md", "exec"), {})  # the project's own text, not input
    printed = capsys.readouterr().out
    assert "\ninterrupted {'iterations_to_converge':" in "\n" + printed  # DofEnv's episode
    assert "follow_circle" in printed  # the sweep's report
