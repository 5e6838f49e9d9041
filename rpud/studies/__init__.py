"""Studies over the chips transport scene (DESIGN.md s7): ``motions``, ``sweep``, ``taguchi``.

Modules: :mod:`.factors` (the one factor -> config key table), :mod:`.design` (L27 array,
column assignment), :mod:`.analysis` (range, ANOVA, S/N, prediction), :mod:`.cases` (case ids,
cache, runners), :mod:`.executors` (local process pool, dask), :mod:`.motions`, :mod:`.sweep`,
:mod:`.taguchi` (the studies), :mod:`.cli` (``rpud study ...``). See docs/studies.md.
"""
from .cases import Case, PipelineRunner, SyntheticRunner, run_cases

__all__ = ["Case", "PipelineRunner", "SyntheticRunner", "run_cases"]
