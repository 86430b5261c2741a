# Written by make_strong_missions.py (issue 15 savings cases; docs/savings.md): edit that script, not this file.
schema_version: '1'
name: strong_muv_gyre_100
description: muv 200 m transit east through a double gyre across the path, peak 0.35
  m/s = 100 % of its top speed, deadline 1714.3 s, energy objective (issue 15 savings
  case).
vehicle:
  id: muv
current:
  kind: double_gyre
  amplitude_m_s: 0.11140846
  length_m: 125.0
  epsilon: 0.1
  x0_m: -25.0
  y0_m: -37.5
start:
  x_m: 0.0
  y_m: 0.0
  heading_deg: 0.0
timing:
  mode: deadline
  deadline_s: 1714.3
  duration_s: 1028.6
objective:
  kind: energy
geometry:
  type: transit
  goal:
    x_m: 200.0
    y_m: 0.0
    rest: true
