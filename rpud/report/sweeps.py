"""Which function of each stage produces its speed-vs-accuracy rows (see rpud/tradeoff.py)."""
from __future__ import annotations

from ..tradeoff import register

# Filled in as the stages land; each function takes quick: bool and returns rows
# {"label", "wall_s", "error", "metric", "default"} from real timed runs.

register("rotary", "rotary.tradeoff", "sweep", "stability")
register("transducer", "transducer.tradeoff", "sweep", "stability", ship="table_entry")
register("chips", "chips.tradeoff", "sweep", "stability", ship="table_entry")
register("impact", "impact.tradeoff", "sweep", "stability")
