"""``python -m cdmelt.validation.cases_wax_layer`` with the driver's timers (the time series' ``wall_*_s`` columns
and summary ``timers_s``) on the process CPU clock, ``time.process_time``, instead of the wall clock.

With ``NUMBA_NUM_THREADS=1`` (and ``--threads 1``) the DEM timer is then the CPU time the DEM took, not the share
of a core that other processes on the machine left it; for A/B comparisons beside other work. The columns keep
their names; a restart adds to the restored wall-clock timers. Run:

``NUMBA_NUM_THREADS=1 PYTHONPATH=. python benchmarks/wax_layer_cpu_clock.py OUT --threads 1 [cases_wax_layer options]``
"""

import sys
import time
import types

import cdmelt.fullmodel.driver as driver

driver.time = types.SimpleNamespace(perf_counter=time.process_time)

from cdmelt.validation.cases_wax_layer import main  # noqa: E402

if __name__ == "__main__":
    main(sys.argv[1:])
