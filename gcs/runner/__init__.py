"""The flight runner `cropwing fly`, `compare` and `campaign` share.

- :mod:`gcs.runner.settings`: the flight options and their checks (:class:`Settings`);
- :mod:`gcs.runner.session`: the mission to fly, the files beside it, the summary of a flight;
- :mod:`gcs.runner.hil`: a flight with `cropwing sim` and `cropwing autopilot` as child processes
  over MAVLink;
- :mod:`gcs.runner.in_process`: the same flight in one process (:mod:`gcs.sil`).
"""
