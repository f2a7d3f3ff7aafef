"""planner.cluster on a real dask.distributed LocalCluster (2 worker processes)."""

import math
import operator
import os

import pytest

from planner.cluster import check_scheduler, check_workers, cluster, run_tasks
from planner.errors import InputError

#: (read before any cluster starts: Dask's nanny writes its settings into this
#: process's environment too)
_TRIM_SET_BEFORE = "MALLOC_TRIM_THRESHOLD_" in os.environ


@pytest.fixture(scope="module")
def client():
    with cluster(workers=2) as c:
        yield c


def test_every_result_arrives_once_with_its_key(client):
    got = {}

    def on_result(key, value):
        assert key not in got
        got[key] = value

    done, errors = run_tasks(client, math.sqrt, ((f"t{i}", float(i)) for i in range(50)),
                             on_result=on_result, in_flight=3)
    assert (done, errors) == (50, 0)
    assert got == {f"t{i}": math.sqrt(i) for i in range(50)}


def test_a_failing_task_fails_alone(client):
    got, failed = {}, []
    tasks = [("a", 4.0), ("bad", -1.0), ("b", 9.0)]
    done, errors = run_tasks(client, math.sqrt, tasks, on_result=got.__setitem__,
                             on_error=failed.append)
    assert (done, errors) == (2, 1)
    assert got == {"a": 2.0, "b": 3.0}
    assert failed[0].key == "bad" and failed[0].kind == "ValueError"


def test_without_on_error_the_failure_is_raised(client):
    with pytest.raises(ValueError):
        run_tasks(client, math.sqrt, [("bad", -1.0)], on_result=lambda k, v: None)


def test_duplicate_keys_are_refused(client):
    with pytest.raises(ValueError, match="duplicate"):
        run_tasks(client, operator.neg, [("a", 1), ("a", 2)], on_result=lambda k, v: None)


def test_the_local_cluster_has_the_workers_asked_for(client):
    assert len(client.scheduler_info()["workers"]) == 2


def test_the_local_workers_keep_the_default_malloc_trimming(client):
    """Dask's nanny sets MALLOC_TRIM_THRESHOLD_=65536 in its workers, which fixes glibc's
    mmap threshold: numpy's large temporaries are then mapped and unmapped at every call
    (a palette's pairs took 9 % more CPU). The planner's own cluster leaves it unset."""
    if _TRIM_SET_BEFORE:
        pytest.skip("MALLOC_TRIM_THRESHOLD_ is set in this environment")
    seen = client.run(lambda: os.environ.get("MALLOC_TRIM_THRESHOLD_"))
    assert len(seen) == 2 and set(seen.values()) == {None}


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_bad_worker_counts_are_refused(bad):
    with pytest.raises(InputError, match="--workers"):
        check_workers(bad)


@pytest.mark.parametrize("bad", ["localhost:8786", "http://x:1", "tcp://"])
def test_bad_scheduler_addresses_are_refused(bad):
    with pytest.raises(InputError, match="tcp://HOST:PORT"):
        check_scheduler(bad)
    assert check_scheduler("tcp://127.0.0.1:8786") == "tcp://127.0.0.1:8786"
