# Written by make_strong_missions.py (issue 15 savings cases; docs/savings.md): edit that script, not this file.
schema_version: '1'
name: strong_explorer100_tide_50
description: explorer100 2000 m transit east through a reversing M2 tide along the
  path, departure free within [0, 4 h], peak 1.11 m/s = 50 % of its top speed, deadline
  2702.7 s, energy objective (issue 15 savings case).
vehicle:
  id: explorer100
current:
  kind: tidal
  amplitude_m_s: 1.11
  direction_deg: 0.0
  phase_rad: 4.188790205
start:
  x_m: 0.0
  y_m: 0.0
  heading_deg: 0.0
timing:
  mode: deadline
  deadline_s: 2702.7
  duration_s: 1621.6
  departure_window_s:
  - 0.0
  - 14400.0
objective:
  kind: energy
geometry:
  type: transit
  goal:
    x_m: 2000.0
    y_m: 0.0
    rest: false
