"""The upper-bound vehicle of mavsdk_upload_bounds.py: told MAVSDK's exact state at once, it completes
long uploads through the model even at 50 % loss each way, so the limit of the vehicle's own
protocol there is what it can know of MAVSDK's state, not the model (pure: simulated time)."""

from gcs.radio import RadioSettings
from tests.autopilot.mavlink.mavsdk_upload_bounds import informed_upload


def test_a_vehicle_told_mavsdks_state_at_once_completes_most_uploads_at_half_loss():
    settings = RadioSettings(0.5, 0.05, (0.05, 0.3))
    results = [informed_upload(107, settings, seed, delay=0.0) for seed in range(5)]
    assert sum(result == "ok" for result, _ in results) >= 4, results
    assert all(seconds < 300.0 for result, seconds in results if result == "ok")
