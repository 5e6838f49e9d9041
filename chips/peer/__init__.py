"""The transport scene on a peer DEM engine (issue 15): LIGGGHTS-PUBLIC 3.8 export and read-back.

`scene_from_params(params)` -> `PeerScene` (plain numbers, chips.peer.scene) -> `export_liggghts`
(deck, data file, auger STL; chips.peer.liggghts) -> LIGGGHTS -> `read_back` (K_re(t), mean
height, tracked chips). Only chips/peer/bridge.py imports the rest of chips.
"""
from .bridge import scene_from_params
from .liggghts import export as export_liggghts
from .liggghts import read_back
from .scene import PeerMaterial, PeerPair, PeerScene

__all__ = ["PeerScene", "PeerMaterial", "PeerPair", "scene_from_params", "export_liggghts",
           "read_back"]
