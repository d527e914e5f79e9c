"""The preset cars the design tests share (parameters of the study presets)."""

from suspctl import presets

#: study001: the full car.
P001 = presets.get("study001").params
#: study002: the quarter car.
QC = presets.get("study002").params
#: study003: the pitch half car.
P003 = presets.get("study003").params
#: study004: the roll half car.
P004 = presets.get("study004").params
