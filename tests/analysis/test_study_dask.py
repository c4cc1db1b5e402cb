"""A study on a dask.distributed LocalCluster (loopback) equals the local pool."""

from __future__ import annotations

import distributed  # the test extra installs it (make test: '.[test,dask]')

from analysis.study import StudyDB, null_trial, run_study

from .test_study import comparable


def test_dask_local_cluster_gives_the_same_rows(tmp_path, monkeypatch):
    from analysis._study.execute import THREAD_ENV

    for k, v in THREAD_ENV.items():
        monkeypatch.setenv(k, v)  # worker processes inherit the pinning
    opts = {"fail_robots": 2}
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        protocol="tcp",
        dashboard_address=None,
    ) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        r = run_study(
            tmp_path / "dask.db",
            "tiny",
            20,
            7,
            scheduler=cluster.scheduler_address,
            trial=null_trial,
            options=opts,
        )
    assert r.written == 20
    run_study(
        tmp_path / "local.db", "tiny", 20, 7, workers=1, trial=null_trial, options=opts
    )
    assert comparable(tmp_path / "dask.db") == comparable(tmp_path / "local.db")
    with StudyDB(tmp_path / "dask.db") as db:
        workers = {row["worker"] for row in db.trials()}
    assert all(w.startswith("tcp://127.0.0.1:") for w in workers)
