"""Scripting GCS on pymavlink: ``connect(url)`` gives a :class:`Vehicle`."""

from gcs.client.mission_transfer import TransferFailed
from gcs.client.modes import UnknownMode
from gcs.client.urls import BadUrl
from gcs.client.vehicle import CommandRejected, MissionProgress, Vehicle, VehicleError, connect

__all__ = [
    "BadUrl",
    "CommandRejected",
    "MissionProgress",
    "TransferFailed",
    "UnknownMode",
    "Vehicle",
    "VehicleError",
    "connect",
]
