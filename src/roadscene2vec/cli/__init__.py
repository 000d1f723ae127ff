"""Command-line interface (`rs2v` / `roadscene2vec`): thin wrappers over the library.

Importing this package (the console scripts do, before ``cli.main`` imports typer) raises the
cyclic garbage collector's first threshold from Python's 700 to
:data:`~roadscene2vec.util.heap.JOB_GC_THRESHOLD` for the rest of the process. A command's start
imports numpy, pyarrow, pydantic, typer and this package: about 94,000 new objects, none of them
garbage. With the default the collector ran 134 times over them, and once over everything (a
full collection): 40-60 ms of the 0.35-0.6 s that ``rs2v extract --from-store`` takes on 100
highway clips, against one collection of 13-16 ms at 50,000 (2026-12-25, timed with
``gc.callbacks``). Medians of 10 runs alternated, the default threshold then this one:
``rs2v extract --from-store`` of 100 clips 0.625 then 0.565 s, ``rs2v extract`` of 100 clip
folders 0.835 then 0.695 s. Cyclic garbage is still collected, 50,000 allocations apart; the
library (``import roadscene2vec``) leaves the collector as it is outside its jobs
(:func:`~roadscene2vec.util.heap.frozen_heap`).
"""

import gc

from roadscene2vec.util.heap import JOB_GC_THRESHOLD

gc.set_threshold(max(gc.get_threshold()[0], JOB_GC_THRESHOLD), *gc.get_threshold()[1:])
