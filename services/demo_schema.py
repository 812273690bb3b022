"""The demo's body-schema stage: FK -> IK -> FK round trips over Zenoh.

From random joint configurations within the limits ``schema/info`` gives, each trial asks
``schema/fk`` for the tool pose, ``schema/ik`` for joints reaching it and ``schema/fk`` again,
as any client of the stack would.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from services.demo_library import Asks
from shared import keys


def schema_stage(client: Asks, say: Callable[[str], None], *, trials: int, seed: int) -> float:
    """Run ``trials`` round trips; ``say`` each summary line.

    Returns:
        The share of trials IK reached with the tool back within 1 mm of the pose.
    """
    info = client.ask(keys.SCHEMA_INFO)
    rng = np.random.default_rng(seed)
    lower = np.array([j["lower_rad"] for j in info["joints"]])
    upper = np.array([j["upper_rad"] for j in info["joints"]])
    errors, reached, started = [], 0, time.perf_counter()
    for _ in range(trials):
        q = rng.uniform(lower, upper)
        pose = client.ask(keys.SCHEMA_FK, {"joints": q.tolist()})["pose"]
        ik = client.ask(keys.SCHEMA_IK, {"target": pose[:3]})
        back = client.ask(keys.SCHEMA_FK, {"joints": ik["joints"]})["pose"]
        errors.append(math.dist(back[:3], pose[:3]))
        reached += bool(ik["reached"]) and errors[-1] < 1e-3
    ms = 1000 * (time.perf_counter() - started) / (3 * trials)
    say(f"  {info['name']}: {info['n_joints']} joints, reach {info['reach_m']:.3f} m")
    say(
        f"  FK->IK->FK over Zenoh: {reached}/{trials} reached, median error "
        f"{1000 * float(np.median(errors)):.3f} mm, {ms:.2f} ms per query"
    )
    return reached / trials
