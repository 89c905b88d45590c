"""numpy's huge-page requests off in jitterlab's own processes (`jitterlab.memory`).

The setting changes no number (only the page size of new arrays); what is checked is that the
CLI runs with it, that processes it starts inherit it, and that a user's own choice stands.
"""

from __future__ import annotations

import os
import subprocess
import sys

import click
import pytest

import jitterlab.cli as cli
from jitterlab.memory import HUGEPAGE_VARIABLE, numpy_huge_pages, small_pages

# numpy's switch returns the previous value; a child prints the setting it started with
_CHILD = "from jitterlab.memory import numpy_huge_pages; print(numpy_huge_pages(True))"


def _child_setting() -> str:
    return subprocess.run([sys.executable, "-c", _CHILD], capture_output=True, text=True, check=True,
                          env=os.environ.copy()).stdout.strip()


def test_small_pages_turns_the_requests_off_here_and_in_children_and_restores_them(monkeypatch):
    monkeypatch.delenv(HUGEPAGE_VARIABLE, raising=False)
    before = numpy_huge_pages(True)
    try:
        with small_pages():
            assert os.environ[HUGEPAGE_VARIABLE] == "0"
            assert numpy_huge_pages(False) is False          # it was off inside
            assert _child_setting() == "False"                 # a started process reads the variable
        assert HUGEPAGE_VARIABLE not in os.environ
        assert numpy_huge_pages(True) is True                  # restored
    finally:
        numpy_huge_pages(before)


def test_a_users_own_setting_stands(monkeypatch):
    monkeypatch.setenv(HUGEPAGE_VARIABLE, "1")
    before = numpy_huge_pages(True)
    try:
        with small_pages():
            assert os.environ[HUGEPAGE_VARIABLE] == "1"
            assert numpy_huge_pages(True) is True
    finally:
        numpy_huge_pages(before)


def test_the_cli_runs_its_command_without_huge_pages(monkeypatch):
    monkeypatch.delenv(HUGEPAGE_VARIABLE, raising=False)
    seen = {}

    @click.command()
    def probe():
        seen["variable"] = os.environ.get(HUGEPAGE_VARIABLE)
        seen["numpy"] = numpy_huge_pages(False)

    monkeypatch.setattr(cli, "_command", lambda: probe)
    before = numpy_huge_pages(True)
    try:
        assert cli.main([]) == 0
        assert seen == {"variable": "0", "numpy": False}
        assert numpy_huge_pages(True) is True and HUGEPAGE_VARIABLE not in os.environ
    finally:
        numpy_huge_pages(before)


@pytest.mark.parametrize("enabled", [False, True])
def test_numpy_huge_pages_returns_the_previous_setting(enabled):
    before = numpy_huge_pages(enabled)
    try:
        assert numpy_huge_pages(not enabled) is enabled
    finally:
        numpy_huge_pages(before)
