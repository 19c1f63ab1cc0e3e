"""compare.executor on a real embedded LocalCluster and in this process: outcomes in part order,
errors retried then reported, OMPL reseeded per part from (seed, key) wherever it runs. (The
crash of a worker, the external cluster and the whole benchmark: tests/test_compare.py.)"""

from __future__ import annotations

import math

import pytest

from compare.executor import Executor, Part, part_seed
from compare.executor_targets import rng_part


def _parts() -> list[Part]:
    draws = [Part(f"draw {k}", rng_part) for k in range(4)]
    return [Part("sqrt", math.sqrt, (9.0,)), Part("bad", math.sqrt, (-1.0,)), *draws]


@pytest.fixture(scope="module")
def outcomes() -> dict[int, list]:
    done: dict[int, list] = {}
    for jobs in (0, 2):
        seen: list[str] = []
        with Executor(jobs) as ex:
            done[jobs] = ex.run(_parts(), seed=5, on_done=lambda o, s=seen: s.append(o.part.key))
        assert sorted(seen) == sorted(p.key for p in _parts())  # on_done once per part
    return done


@pytest.mark.parametrize("jobs", [0, 2])
def test_outcomes_come_back_in_part_order(outcomes: dict[int, list], jobs: int) -> None:
    out = outcomes[jobs]
    assert [o.part.key for o in out] == [p.key for p in _parts()]
    assert [o.index for o in out] == list(range(len(out)))
    assert out[0].ok and out[0].value == 3.0
    assert not out[1].ok and not out[1].crashed and "math domain error" in out[1].error


def test_ompl_draws_depend_on_the_part_not_on_where_it_ran(outcomes: dict[int, list]) -> None:
    here = [o.value for o in outcomes[0][2:]]
    cluster = [o.value for o in outcomes[2][2:]]
    assert here == cluster  # same keys, same seed: same draws in this process and on workers
    assert len(set(here)) == len(here)  # different keys: different streams


def test_part_seed() -> None:
    seeds = [part_seed(1, f"part {k}") for k in range(1000)]
    assert len(set(seeds)) == 1000 and all(1 <= s < 2**31 for s in seeds)
    assert part_seed(1, "a") == part_seed(1, "a") != part_seed(2, "a")
    with pytest.raises(ValueError, match="jobs"):
        Executor(-1)
