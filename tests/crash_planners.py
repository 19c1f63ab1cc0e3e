"""Planners that exist only to test the benchmark machinery, registered through
``compare.planners.PLANNERS_ENV`` (``IMPSO_COMPARE_PLANNERS=crash_planners`` with this folder
on ``PYTHONPATH``): ``TestRaise`` (``solve`` raises), ``TestSegfault`` (``solve`` kills its
process with SIGSEGV) and ``TestExit`` (``os._exit(70)``)."""

from __future__ import annotations

import os
import signal

from ompl import base as ob


class _CrashPlanner(ob.Planner):
    def __init__(self, si: ob.SpaceInformation) -> None:
        super().__init__(si, type(self).__name__)

    def solve(self, ptc: ob.PlannerTerminationCondition) -> ob.PlannerStatus:
        if self.getName() == "TestSegfault":
            os.kill(os.getpid(), signal.SIGSEGV)
        if self.getName() == "TestExit":
            os._exit(70)
        raise RuntimeError(f"{self.getName()} fails on purpose")

    def clear(self) -> None:
        ob.Planner.clear(self)


PLANNERS = {
    name: type(name, (_CrashPlanner,), {}) for name in ("TestRaise", "TestSegfault", "TestExit")
}
