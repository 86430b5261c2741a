# Written by make_strong_missions.py (issue 15 savings cases; docs/savings.md): edit that script, not this file.
schema_version: '1'
name: strong_abe_gyre_50
description: abe 1000 m transit east through a double gyre across the path, peak 1.294
  m/s = 50 % of its top speed, deadline 1159.2 s, energy objective (issue 15 savings
  case).
vehicle:
  id: abe
current:
  kind: double_gyre
  amplitude_m_s: 0.411892993
  length_m: 625.0
  epsilon: 0.1
  x0_m: -125.0
  y0_m: -187.5
start:
  x_m: 0.0
  y_m: 0.0
  heading_deg: 0.0
timing:
  mode: deadline
  deadline_s: 1159.2
  duration_s: 695.5
objective:
  kind: energy
geometry:
  type: transit
  goal:
    x_m: 1000.0
    y_m: 0.0
    rest: true
