"""Mission files: what a user writes for ``hyperik plan mission.yaml``, checked and turned into plain data."""

from hyperik.mission.load import MissionError, load_mission, load_mission_dict
from hyperik.mission.model import Mission, Node, OptimizeSettings, TimingSettings

__all__ = ["Mission", "MissionError", "Node", "OptimizeSettings", "TimingSettings", "load_mission",
           "load_mission_dict"]
