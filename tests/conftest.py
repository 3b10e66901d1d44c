"""Shared fixtures: throwaway third-party plugins and running the CLI."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import textwrap
from collections.abc import Callable
from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[1].parent / "shared"


#: With EMBR_STRICT_SKIPS=1 (CI's full install) a test may skip only for these reasons: the outside
#: corpus beside the checkout, and the optional system programs the README names.
EXPECTED_SKIPS = ("../shared (the outside test corpus) is not present", "Xvfb is not installed")
_unexpected: list[str] = []


def pytest_runtest_logreport(report) -> None:
    if os.environ.get("EMBR_STRICT_SKIPS") == "1" and report.skipped and not hasattr(report, "wasxfail"):
        reason = str(report.longrepr[2]) if isinstance(report.longrepr, tuple) else str(report.longrepr)
        if not any(expected in reason for expected in EXPECTED_SKIPS):
            _unexpected.append(f"{report.nodeid}: {reason}")


def pytest_collectreport(report) -> None:
    pytest_runtest_logreport(report)


def pytest_sessionfinish(session, exitstatus) -> None:
    if _unexpected:
        print("\nEMBR_STRICT_SKIPS: tests skipped for reasons a full install should not have:", file=sys.stderr)
        for line in _unexpected:
            print("  " + line, file=sys.stderr)
        session.exitstatus = 1


@pytest.fixture(scope="session")
def shared() -> Path:
    """``../shared`` beside the checkout, or skip."""
    if not SHARED.is_dir():
        pytest.skip("../shared (the outside test corpus) is not present")
    return SHARED


class FakeSite:
    """A directory on ``sys.path`` holding fake installed distributions: a
    module plus a ``dist-info`` whose ``entry_points.txt`` names it under ``embr``."""

    def __init__(self, root: Path):
        self.root = root
        self.modules: list[str] = []

    def add(self, name: str, source: str, distribution: str | None = None, version: str = "1.0") -> str:
        distribution = distribution or name
        module = name.replace("-", "_").replace(".", "_")
        (self.root / f"{module}.py").write_text(textwrap.dedent(source))
        info = self.root / f"{distribution.replace('-', '_')}-{version}.dist-info"
        info.mkdir()
        (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {distribution}\nVersion: {version}\n")
        (info / "entry_points.txt").write_text(f"[embr]\n{name} = {module}\n")
        self.modules.append(module)
        return module

    def env(self, **extra: str) -> dict[str, str]:
        """An environment for a subprocess that sees these distributions."""
        env = embr_env()
        env["PYTHONPATH"] = os.pathsep.join([str(self.root), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
        env.update(extra)
        return env


@pytest.fixture
def fake_site(tmp_path, monkeypatch) -> FakeSite:
    root = tmp_path / "site"
    root.mkdir()
    monkeypatch.syspath_prepend(str(root))
    site = FakeSite(root)
    yield site
    for module in site.modules:
        sys.modules.pop(module, None)


def embr_env(**extra: str) -> dict[str, str]:
    """This process's environment without EMBR_* variables, plus ``extra``."""
    return {k: v for k, v in os.environ.items() if not k.startswith("EMBR_")} | extra


def run_embr(*args: str, cwd: Path | None = None, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """Run ``embr`` as a user would (a new process) and capture its output."""
    return subprocess.run(
        [sys.executable, "-m", "embr_kernel", *args],
        cwd=cwd,
        env=env or embr_env(),
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.fixture
def embr(monkeypatch) -> Callable[..., subprocess.CompletedProcess]:
    """:func:`run_embr` inside this process: the same entry point, arguments and result, without a
    new interpreter (imports, plugins and the character, seconds each time). For tests of what a
    command does; each command keeps a test through :func:`run_embr`, the path a user takes."""
    from embr_kernel.cli import main

    def run(*args: str, cwd: Path | None = None, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
        out, err = io.StringIO(), io.StringIO()
        with monkeypatch.context() as patch:
            for name in set(os.environ) - set(env or embr_env()):
                patch.delenv(name)
            for name, value in (env or {}).items():
                patch.setenv(name, value)
            if cwd is not None:
                patch.chdir(cwd)
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), pytest.raises(SystemExit) as exit_:
                main([str(a) for a in args])
        return subprocess.CompletedProcess(["embr", *args], int(exit_.value.code or 0), out.getvalue(), err.getvalue())

    return run


@pytest.fixture(autouse=True)
def _clean_embr_environment(monkeypatch):
    for variable in ("EMBR_LOAD_PLUGINS", "EMBR_DISABLE_PLUGINS", "EMBR_STRICT_PLUGINS"):
        monkeypatch.delenv(variable, raising=False)
