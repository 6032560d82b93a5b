"""A sweep's runs on a Dask cluster: each case (its checked scenario as bytes) goes to a
worker as ``agritrain.run_case``, and the outcomes come back to be merged into the same
sweep.csv and figures as a sweep on one machine."""

from __future__ import annotations

import time
from typing import Any, Optional

from . import _progress


def sweep(plan: Any, client: Any, out: Optional[str], progress: bool):
    from distributed import as_completed

    import agritrain

    began = time.monotonic()
    cases = plan.cases()
    futures = client.map(agritrain.run_case, cases, pure=False)
    index = {f.key: i for i, f in enumerate(futures)}
    outcomes = [None] * len(futures)
    bar = _progress.Bar(len(futures), "runs", plan.name, progress)
    try:
        for done, future in enumerate(as_completed(futures), start=1):
            outcomes[index[future.key]] = future.result()
            bar.update(done)
    except KeyboardInterrupt:
        client.cancel(futures)
        raise
    finally:
        bar.close()
    return agritrain.sweep_merge(plan, outcomes, out, time.monotonic() - began)
