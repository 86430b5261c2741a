# Written by make_strong_missions.py (issue 15 savings cases; docs/savings.md): edit that script, not this file.
schema_version: '1'
name: strong_muv_tide_100
description: muv 200 m transit east through a reversing M2 tide along the path, departure
  free within [0, 4 h], peak 0.35 m/s = 100 % of its top speed, deadline 1714.3 s,
  energy objective (issue 15 savings case).
vehicle:
  id: muv
current:
  kind: tidal
  amplitude_m_s: 0.35
  direction_deg: 0.0
  phase_rad: 4.188790205
start:
  x_m: 0.0
  y_m: 0.0
  heading_deg: 0.0
timing:
  mode: deadline
  deadline_s: 1714.3
  duration_s: 1028.6
  departure_window_s:
  - 0.0
  - 14400.0
objective:
  kind: energy
geometry:
  type: transit
  goal:
    x_m: 200.0
    y_m: 0.0
    rest: true
