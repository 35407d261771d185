"""Kinematics shared by threads (a threaded Dask worker, ``DaskExecutor(processes=False)``): one
:class:`RobotKinematics` per robot and one build of each CasADi Function, however many threads ask
at once."""
from __future__ import annotations

import threading
import time

from optcal.kinematics import symbolic
from optcal.model import load_robot

from ..conftest import ROBOTS


def _at_once(fn, n=4):
    start = threading.Barrier(n)
    out = []

    def run():
        start.wait()
        out.append(fn())

    threads = [threading.Thread(target=run) for _ in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return out


def test_threads_share_one_kinematics_and_one_build_of_each_function(monkeypatch):
    robot = load_robot(ROBOTS / "planar_3r.yaml").replace(name="planar_threads")  # not cached yet
    built, init = [], symbolic.RobotKinematics.__init__

    def slow_init(self, *a, **k):
        built.append(self)
        time.sleep(0.05)  # a window for the other threads
        init(self, *a, **k)

    monkeypatch.setattr(symbolic.RobotKinematics, "__init__", slow_init)
    kins = _at_once(lambda: symbolic.kinematics_for(robot, base=True))
    assert len(built) == 1 and all(k is kins[0] for k in kins)
    kin, calls, build = kins[0], [], symbolic.RobotKinematics._residual_function

    def slow_build(self, measure):
        calls.append(measure)
        time.sleep(0.05)
        return build(self, measure)

    monkeypatch.setattr(symbolic.RobotKinematics, "_residual_function", slow_build)
    funs = _at_once(lambda: (kin.fk_function, kin.residual_functions["position"]))
    assert calls == ["position"] and all(f[0] is funs[0][0] and f[1] is funs[0][1] for f in funs)
    assert funs[0][0].name() == "T_base_tool" and funs[0][1].name() == "residual_position"
