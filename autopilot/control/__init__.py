"""Control: TRMPC (offline design and online QP), heading PID, PID and LQR baselines, elevon mixing."""
