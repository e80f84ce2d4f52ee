"""The wire the three processes share: the parts of MAVLink's own schema that pymavlink leaves untyped.

`autopilot`, `sim` and `gcs` speak only MAVLink to each other; this package is that language, not a
fourth component. It holds what both ends of a link must agree on and that pymavlink's generated
dialect does not give as Python types: the mission item record (:mod:`mavwire.mission`), link
connection strings (:mod:`mavwire.links`) and the HIL actuator channel scaling (:mod:`mavwire.hil`).
Message classes, enums and ids come from pymavlink itself (:mod:`mavwire.dialect`).
"""
