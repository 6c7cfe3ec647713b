"""Experiment files from Python: the same runner as ``plumb experiment`` (configs/README.md
documents every field)."""

from __future__ import annotations

import json
import os
import warnings
from typing import Any, Dict, Optional

from . import _plumb
from .errors import PlumbWarning

__all__ = ["experiment", "ExperimentSummary"]


class ExperimentSummary(dict):
    """summary.json of an experiment as a dict, with ``out_dir``, ``seconds``, ``warnings``
    and ``screen_summary`` as attributes."""


def experiment(path: "os.PathLike[str] | str", out: "Optional[os.PathLike[str] | str]" = None) -> ExperimentSummary:
    """Runs the experiment file ``path`` (validated first; nothing is written if it is
    invalid) into ``out`` (default ``target/experiments/<name>/`` under the current folder)
    and returns its summary (the contents of summary.json). Every output file of ``plumb
    experiment`` is written (figures, report.md, histories, controllers). The file's
    warnings are issued as `PlumbWarning`. Errors: `ConfigError` (the file), `InfeasibleError`,
    `ExperimentError`."""
    d = _plumb.experiment(os.fspath(path), None if out is None else os.fspath(out))
    for w in d["warnings"]:
        warnings.warn(w, PlumbWarning, stacklevel=2)
    s = ExperimentSummary(json.loads(d["summary_json"]))
    s.out_dir = d["out_dir"]
    s.seconds = d["seconds"]
    s.warnings = list(d["warnings"])
    s.screen_summary = d["screen_summary"]
    return s
