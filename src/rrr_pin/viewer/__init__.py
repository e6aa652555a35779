"""Meshcat web view: the viewer, its scene helpers, playback, the loopback server."""

from .playback import Playback
from .sliders import PoseControl, Readout
from .server import MeshcatServer, ViewerServerError
from .viewer import Viewer

__all__ = ["MeshcatServer", "Playback", "PoseControl", "Readout", "Viewer", "ViewerServerError"]
