"""sixplusthree.memory: freed blocks stay in the process, so repeated calls of the collision route
stop page-faulting their arrays in (the process's minor page faults, in a fresh interpreter)."""

from __future__ import annotations

import json
import platform
import subprocess
import sys

import pytest

CODE = """
import json, resource
import numpy as np
from sixplusthree.memory import keep_freed_memory
from sixplusthree.model.configuration import reference_configuration
from sixplusthree.model.feasibility import FeasibilityChecker
from sixplusthree.model.loading import load_robot

robot = load_robot("paper_workspace")
checker = FeasibilityChecker(robot)
q = np.tile(reference_configuration(robot), (3000, 1))
q[:, 7:] += np.random.default_rng(0).normal(0.0, 0.3, (3000, q.shape[1] - 7))

def faults(calls=5):
    checker.collisions.distances(q)
    r0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(calls):
        checker.collisions.distances(q)  # allocates and frees some 20 MB of arrays
    return (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - r0) / calls

before = faults()
ok = keep_freed_memory()
after = faults()
print(json.dumps({"before": before, "after": after, "ok": ok, "again": keep_freed_memory()}))
"""


@pytest.mark.skipif(platform.system() != "Linux" or platform.libc_ver()[0] != "glibc", reason="glibc's mallopt")
def test_keep_freed_memory_stops_the_page_faults_of_repeated_allocations():
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, check=True, timeout=60)
    r = json.loads(out.stdout)
    assert r["ok"] and r["again"]
    # with glibc's defaults each call of the collision route faults thousands of 4 KB pages in
    assert r["before"] > 1000, r
    assert r["after"] < r["before"] / 20, r
