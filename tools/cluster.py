"""The Dask cluster the tools fan their runs out on: a scheduler's address, or a LocalCluster of
one-threaded worker processes on this machine (the runs are subprocesses; a thread each is enough)."""
import logging


class Cluster:
    """A client on --scheduler ADDRESS, or on a LocalCluster of @workers processes; close() ends
    what this made. OSError/TimeoutError when the scheduler does not answer in 30 s."""

    def __init__(self, scheduler: str = None, workers: int = 1):
        from dask.distributed import Client, LocalCluster

        self.local = None
        if scheduler:
            self.client = Client(scheduler, timeout=30)
        else:
            self.local = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                      dashboard_address=None, silence_logs=logging.ERROR)
            self.client = Client(self.local)

    def n_workers(self) -> int:
        return max(1, len(self.client.scheduler_info()["workers"]))

    def close(self):
        self.client.close()
        if self.local:
            self.local.close()
