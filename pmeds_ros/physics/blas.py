"""One BLAS thread for the physics whose results must be bit-identical across processes.

A threaded BLAS splits a product between its threads and adds the parts in an order that
depends on how many there are, so the last bits of a block's states or of a ride metric
would depend on the process that computed them (a node runs with one thread, a user's
Python with one per core). The block step (`simulation/block_step.build_rig`) and the ride
metrics (`ride/streaming.RideAccumulator`) call `single_threaded_blas` when they are built,
so the graph, the monolithic runner and `analyze` agree bit for bit wherever they run.
"""

from __future__ import annotations

from threadpoolctl import threadpool_limits


def single_threaded_blas() -> None:
    """One BLAS thread in this process: numpy's BLAS and scipy's own (the exact step's
    matrix exponential, the PSDs), which is loaded here first so that the limit reaches it."""
    import scipy.linalg  # noqa: F401  (loads scipy's BLAS)

    threadpool_limits(limits=1, user_api="blas")
