"""What ``imitate load`` asks: realistic requests per key, and each handler's own compute time.

- ``library/classify``: real handwritten letters (``chartraj_half``: a b c d s), classified
  against templates learnt from other samples of the same letters;
- ``schema/ik``: targets the arm reaches (FK of seeded random joints inside their limits), solved
  cold (no seed);
- ``schema/path``: short continuous paths (FK along a straight line in joint space, 16 points).

The handler's compute time is measured in this process on the very requests, with the services'
own handler classes (the library learnt from the same samples), so that a service's latency can
be read as transport + runtime + compute.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import msgspec
import numpy as np

from services.library.config import LibraryConfig
from services.library.handlers import LibraryHandlers
from services.library.library import Library
from services.schema.config import SchemaConfig
from services.schema.handlers import SchemaHandlers
from services.schema.kinematics import fk
from services.schema.loader import load_description
from shared import keys
from shared.codec import decode, encode
from shared.datasets import data_path, open_text
from shared.messages import ClassifyRequest, IkRequest, LearnRequest, PathRequest

LETTERS = ("a", "b", "c", "d", "s")
#: Samples of each letter learnt, and as many others classified.
PER_LETTER = 8
IK_TARGETS = 32
PATHS = 8
PATH_POINTS = 16
#: Joints are drawn from this share of their range around its centre: reachable, not at a limit.
JOINT_SPAN = 0.8


class _Sample(msgspec.Struct):
    label: str
    points: list[list[float]]


@dataclass(frozen=True)
class Workload:
    """One key's requests (sent in turn) and its handler as the service runs it."""

    key: str
    requests: list[bytes]
    #: The decoded request in, the reply out: what the service's worker computes.
    handle: Callable[[Any], Any]
    request_type: type[Any]


def letter_samples(
    letters: Sequence[str] = LETTERS, per_letter: int = PER_LETTER
) -> tuple[list[_Sample], list[_Sample]]:
    """(to learn, to classify): alternate samples of each letter in file order, per_letter each."""
    found: dict[str, list[_Sample]] = {label: [] for label in letters}
    decoder = msgspec.json.Decoder(_Sample)
    with open_text(data_path("chartraj_half")) as handle:
        for line in handle:
            sample = decoder.decode(line)
            if sample.label in found and len(found[sample.label]) < 2 * per_letter:
                found[sample.label].append(sample)
    learn = [s for label in letters for s in found[label][0::2]]
    classify = [s for label in letters for s in found[label][1::2]]
    return learn, classify


def learn_requests(samples: Sequence[_Sample]) -> list[bytes]:
    """``library/learn`` payloads that build the library the classify requests run against."""
    return [encode(LearnRequest(points=s.points, label=s.label)) for s in samples]


def workloads(wanted: Sequence[str], *, seed: int = 0) -> dict[str, Workload]:
    """The workload of each key in ``wanted`` (library/classify, schema/ik, schema/path)."""
    out: dict[str, Workload] = {}
    if keys.LIBRARY_CLASSIFY in wanted:
        out[keys.LIBRARY_CLASSIFY] = _classify()
    if {keys.SCHEMA_IK, keys.SCHEMA_PATH} & set(wanted):
        description = load_description(None)
        schema = SchemaHandlers(description, SchemaConfig())
        lower, upper = description.lower_rad, description.upper_rad
        centre, half = (lower + upper) / 2, (upper - lower) / 2 * JOINT_SPAN

        def joints(rng: np.random.Generator) -> Any:
            return centre + rng.uniform(-1.0, 1.0, size=len(centre)) * half

        def position(q: Any) -> list[float]:
            return [float(v) for v in fk(description, q).as_list()[:3]]

        if keys.SCHEMA_IK in wanted:
            # Each key draws from its own generator: its requests do not depend on the others.
            rng = np.random.default_rng(seed)
            targets = [encode(IkRequest(target=position(joints(rng)))) for _ in range(IK_TARGETS)]
            out[keys.SCHEMA_IK] = Workload(keys.SCHEMA_IK, targets, schema.ik, IkRequest)
        if keys.SCHEMA_PATH in wanted:
            paths, rng = [], np.random.default_rng(seed + 1)
            for _ in range(PATHS):
                start, end = joints(rng), joints(rng)
                steps = np.linspace(0.0, 1.0, PATH_POINTS)
                paths.append(
                    encode(PathRequest(path=[position(start + s * (end - start)) for s in steps]))
                )
            out[keys.SCHEMA_PATH] = Workload(keys.SCHEMA_PATH, paths, schema.path, PathRequest)
    return out


def _classify() -> Workload:
    learn, classify = letter_samples()
    library = Library(LibraryConfig())
    for sample in learn:
        library.learn(sample.points, sample.label)
    handlers = LibraryHandlers(library, emit=lambda _event: None)
    requests = [encode(ClassifyRequest(points=s.points)) for s in classify]
    return Workload(keys.LIBRARY_CLASSIFY, requests, handlers.classify, ClassifyRequest)


def handler_ms(workload: Workload, *, calls: int) -> list[float]:
    """The handler's own time per call on this process's thread, ms (decoding not counted)."""
    decoded = [decode(r, workload.request_type) for r in workload.requests]
    out = []
    for i in range(calls):
        request = decoded[i % len(decoded)]
        start = time.perf_counter()
        workload.handle(request)
        out.append((time.perf_counter() - start) * 1000.0)
    return out
