# Written by make_strong_missions.py (issue 15 savings cases; docs/savings.md): edit that script, not this file.
schema_version: '1'
name: strong_abe_jet_50
description: abe 1000 m transit east through a Gaussian jet flowing north across the
  path at mid-way, peak 1.294 m/s = 50 % of its top speed, deadline 1159.2 s, energy
  objective (issue 15 savings case).
vehicle:
  id: abe
current:
  kind: jet
  peak_m_s: 1.294
  width_m: 125.0
  x_m: 500.0
  y_m: 0.0
  direction_deg: 90.0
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
