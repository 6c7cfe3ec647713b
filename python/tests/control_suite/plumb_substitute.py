"""pytest plugin: python-control's functions replaced by plumb's before python-control's own
test modules are imported (``pytest -p plumb_substitute --pyargs control.tests...``).

Every name a test module can reach is patched: the package attribute (``ct.lqr``) and the
defining module's (``from control.statefbk import lqr``), so that python-control's cases run
against plumb's care, lqr, lqe, hinfsyn, h2syn, balred, forced_response and norm.
"""

import control
import control.mateqn
import control.modelsimp
import control.robust
import control.statefbk
import control.stochsys
import control.sysnorm
import control.timeresp

import plumb

SUBSTITUTES = {
    "care": (plumb.care, [control, control.mateqn, control.statefbk]),
    "lqr": (plumb.lqr, [control, control.statefbk]),
    "lqe": (plumb.lqe, [control, control.stochsys]),
    "hinfsyn": (plumb.hinfsyn, [control, control.robust]),
    "h2syn": (plumb.h2syn, [control, control.robust]),
    "balred": (plumb.balred, [control, control.modelsimp]),
    "forced_response": (plumb.forced_response, [control, control.timeresp]),
    "norm": (plumb.norm, [control, control.sysnorm]),
}


def pytest_configure(config):
    for name, (fn, modules) in SUBSTITUTES.items():
        for m in modules:
            if hasattr(m, name):
                setattr(m, name, fn)


def pytest_report_header(config):
    return "plumb substituted for python-control's: " + ", ".join(sorted(SUBSTITUTES))
