# Written by make_strong_missions.py (issue 15 savings cases; docs/savings.md): edit that script, not this file.
schema_version: '1'
name: strong_abe_eddy_100
description: abe 1000 m transit east through a Lamb-Oseen eddy drifting north across
  the path, peak 2.588 m/s = 100 % of its top speed, deadline 1159.2 s, energy objective
  (issue 15 savings case).
vehicle:
  id: abe
current:
  kind: drifting_vortex
  x_m: 500.0
  y_m: -250.0
  core_radius_m: 166.66666666666666
  peak_speed_m_s: 2.588
  drift_east_m_s: 0.0
  drift_north_m_s: 0.2588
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
