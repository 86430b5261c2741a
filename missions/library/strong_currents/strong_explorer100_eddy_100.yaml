# Written by make_strong_missions.py (issue 15 savings cases; docs/savings.md): edit that script, not this file.
schema_version: '1'
name: strong_explorer100_eddy_100
description: explorer100 2000 m transit east through a Lamb-Oseen eddy drifting north
  across the path, peak 2.22 m/s = 100 % of its top speed, deadline 2702.7 s, energy
  objective (issue 15 savings case).
vehicle:
  id: explorer100
current:
  kind: drifting_vortex
  x_m: 1000.0
  y_m: -500.0
  core_radius_m: 333.3333333333333
  peak_speed_m_s: 2.22
  drift_east_m_s: 0.0
  drift_north_m_s: 0.222
start:
  x_m: 0.0
  y_m: 0.0
  heading_deg: 0.0
timing:
  mode: deadline
  deadline_s: 2702.7
  duration_s: 1621.6
objective:
  kind: energy
geometry:
  type: transit
  goal:
    x_m: 2000.0
    y_m: 0.0
    rest: false
