"""The vehicle's read-only file system as MAVFTP shows it (a ``FileTree`` of autopilot/mavlink/ftp.py).

::

    /@PARAM/param.pck   every parameter, packed (autopilot/mavlink/param_file.py); the query
                        ``?withdefaults=1`` (MAVProxy's) adds the defaults, ``start``/``count`` a range
    /logs/NAME          the onboard logs (autopilot/onboard_logs.py), the same the LOG_* protocol serves
"""

from __future__ import annotations

from autopilot.mavlink import param_file
from autopilot.mavlink.ftp import Entry, MemoryFile
from autopilot.onboard_logs import OnboardLogs
from autopilot.params import Params

PARAM_DIR, PARAM_FILE, LOG_DIR = "@PARAM", "param.pck", "logs"


class VehicleFiles:
    """The tree over the live ``params`` and ``logs``."""

    def __init__(self, params: Params, logs: OnboardLogs) -> None:
        self.params = params
        self.logs = logs

    def list_dir(self, path: str) -> list[Entry] | None:
        if path == "":
            return [Entry(PARAM_DIR), Entry(LOG_DIR)]
        if path == PARAM_DIR:
            return [Entry(PARAM_FILE, len(param_file.encode(self.params)))]
        if path == LOG_DIR:
            return [Entry(e.name, e.size) for e in self.logs.entries()]
        return None

    def open(self, path: str, query: str):
        if path == f"{PARAM_DIR}/{PARAM_FILE}":
            try:
                start, count, defaults = param_file.parse_query(query)
            except param_file.QueryError:
                return None
            return MemoryFile(param_file.encode(self.params, start, count, defaults))
        folder, _, name = path.partition("/")
        if folder == LOG_DIR and name:
            for index, entry in enumerate(self.logs.entries()):
                if entry.name == name:
                    return self.logs.open(index)
        return None
