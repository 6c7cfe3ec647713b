"""python-control's own test cases for care, lqr, lqe, hinfsyn, h2syn, balred,
forced_response (and norm) run with plumb's functions substituted (the pytest plugin
control_suite/plumb_substitute.py patches python-control before its test modules load).

Every selected case must pass except the ones listed in DIFFERENCES, each with the reason:
what python-control does there that plumb does not (discrete-time Riccati equations,
integral action), or where plumb answers differently on purpose.
"""

import os
import pathlib
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from conftest import needs_slycot

HERE = pathlib.Path(__file__).resolve().parent

MODULES = [
    "control.tests.mateqn_test",
    "control.tests.statefbk_test",
    "control.tests.stochsys_test",
    "control.tests.robust_test",
    "control.tests.modelsimp_test",
    "control.tests.timeresp_test",
    "control.tests.sysnorm_test",
]
SELECT = "care or raise or lqr or LQR or lqe or Hinf or H2 or Mixsyn or Balred or forced or test_norm"

# case (test id, as junit reports it) -> why plumb's answer differs
DIFFERENCES = {
    "TestStatefbk.test_lqr_discrete":
        "lqr of a discrete-time system calls dlqr (a discrete Riccati equation): plumb has no DARE",
    "TestStatefbk.test_lqr_integral_continuous":
        "integral_action (integrator augmentation) is not provided by plumb's lqr",
    "TestStatefbk.test_lqr_integral_discrete":
        "integral_action and dlqr are not provided by plumb",
    "TestStatefbk.test_lqr_errors[rss-lqr]":
        "checks python-control's integral_action error messages; plumb refuses integral_action itself",
    "test_lqe_call_format[lqe]":
        "expects ControlNotImplemented for lqe(sys, Q, R, N): plumb computes the cross-covariance case",
    "test_lqe_discrete":
        "lqe of a discrete-time system calls dlqe (a discrete Riccati equation): plumb has no DARE",
    "test_norm_1st_order_stable_system":
        "includes a discrete-time system (sample_system): plumb's norms are continuous-time",
    "test_norm_1st_order_unstable_system":
        "expects the L-infinity norm 1.0 of the unstable 1/(1-s) (MATLAB's norm): plumb's H-infinity "
        "norm of an unstable system is infinite; and a discrete-time system",
    "test_norm_2nd_order_system_imag_poles":
        "expects python-control's warning text for poles on the imaginary axis; and a discrete-time system",
    "test_norm_3rd_order_mimo_system":
        "includes a discrete-time system (sample_system): plumb's norms are continuous-time",
}


@needs_slycot
def test_python_control_cases_with_plumb_substituted(tmp_path):
    report = tmp_path / "junit.xml"
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(HERE / "control_suite"), env.get("PYTHONPATH", "")])
    cmd = [
        sys.executable, "-m", "pytest", "-p", "plumb_substitute", "-p", "no:cacheprovider",
        "-q", "--no-header", "-k", SELECT, f"--junitxml={report}",
        "-W", "ignore::DeprecationWarning", "-W", "ignore::FutureWarning",
        "--pyargs", *MODULES,
    ]
    run = subprocess.run(cmd, env=env, cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert report.exists(), run.stdout[-3000:] + run.stderr[-3000:]
    passed, failed, skipped = [], {}, []
    for case in ET.parse(report).getroot().iter("testcase"):
        # the test's class (if any) and name: unique across the selected modules
        classes = [p for p in re.split(r"[.:/]", case.get("classname")) if p[:4] == "Test"]
        key = ".".join(classes[-1:] + [case.get("name")])
        if case.find("failure") is not None or case.find("error") is not None:
            el = case.find("failure") if case.find("failure") is not None else case.find("error")
            failed[key] = (el.get("message") or "")[:300]
        elif case.find("skipped") is not None:
            skipped.append(key)
        else:
            passed.append(key)
    unexpected = {k: v for k, v in failed.items() if k not in DIFFERENCES}
    print(f"\npython-control's cases with plumb substituted: {len(passed)} passed, "
          f"{len(failed)} differ ({len(failed) - len(unexpected)} listed), {len(skipped)} skipped")
    for k in sorted(failed):
        print(f"  differs: {k}: {DIFFERENCES.get(k, 'NOT LISTED: ' + failed[k])}")
    assert len(passed) >= 60, run.stdout[-3000:]
    assert not unexpected, unexpected
