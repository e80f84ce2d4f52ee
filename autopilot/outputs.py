"""The auxiliary servo outputs DO_SET_SERVO drives (pure).

The HIL actuator channels the flight uses (mavwire/hil.py: right elevon, left elevon, throttle) are
servos 1, 2 and 4, as SERVO_OUTPUT_RAW numbers them; like ArduPilot, DO_SET_SERVO refuses an output
that has a flight function and records any other output's PWM, which SERVO_OUTPUT_RAW then reports.
"""

from __future__ import annotations

#: SERVO_OUTPUT_RAW's servo numbers of the flight outputs (right elevon, left elevon, throttle)
FLIGHT_SERVOS = frozenset({1, 2, 4})
SERVO_COUNT = 16  # SERVO_OUTPUT_RAW carries servos 1..16
PWM_RANGE_US = (0, 3000)  # 0: output off


def servo_problem(servo: float, pwm: float) -> str:
    """Why DO_SET_SERVO(servo, pwm) cannot be done ('' if it can)."""
    if not (servo == servo and servo.is_integer() and 1 <= servo <= SERVO_COUNT):
        return f"servo {servo!r} is not an output 1..{SERVO_COUNT}"
    if int(servo) in FLIGHT_SERVOS:
        return f"servo {int(servo)} drives the flight (elevons, throttle)"
    if not (pwm == pwm and pwm.is_integer() and PWM_RANGE_US[0] <= pwm <= PWM_RANGE_US[1]):
        return f"PWM {pwm!r} is not {PWM_RANGE_US[0]}..{PWM_RANGE_US[1]} us"
    return ""


class AuxOutputs:
    """The PWM (us) last set on each auxiliary servo by DO_SET_SERVO."""

    def __init__(self) -> None:
        self.pwm: dict[int, int] = {}

    def set(self, servo: float, pwm: float) -> str:
        """Set ``servo`` to ``pwm``; returns '' or the reason it was refused."""
        problem = servo_problem(float(servo), float(pwm))
        if not problem:
            self.pwm[int(servo)] = int(pwm)
        return problem
