"""cropwing plant simulator: 6-DOF fixed-wing aircraft, atmosphere, wind, sensors, MAVLink HIL server.

Modules (pure cores first, I/O shells last):

- ``airframe``  -- airframe TOML sets (mh850 surrogate, zagi, aerosonde), validation, scaling; the
  surrogate's derivation (Zagi derivatives plus wingtip fins; not published MH850 data) is in
  ``sim/airframes/README.md``
- ``atmosphere`` -- ISA troposphere
- ``dynamics``  -- compiled 6-DOF kernels: forces, RK4 at 0.01 s, surface limits, Dryden filters
- ``trim``, ``linearize`` -- trim for (V, gamma, R); decoupled lon/lat linear models, ZOH, modes
- ``plant``     -- the in-process plant (``Plant``, ``PlantConfig``, ``Truth``): wind, the paper's
  additive disturbance, parameter spread, sensors (``sensors``, ``observe``), geodesy (``geo``)
- ``mavframe``, ``framing`` -- MAVLink 2 framing of the HIL messages, resynchronising scanner
- ``hil``       -- the lockstep core and its TCP/serial server; ``truthlog`` -- CSV/NPZ ground truth
- ``cli``       -- ``cropwing sim``, ``cropwing sim trim``, ``cropwing sim linearize``

Nothing here imports ``autopilot`` or ``gcs``.
"""
