# Written by make_strong_missions.py (issue 15 savings cases; docs/savings.md): edit that script, not this file.
schema_version: '1'
name: strong_explorer100_jet_50
description: explorer100 2000 m transit east through a Gaussian jet flowing north
  across the path at mid-way, peak 1.11 m/s = 50 % of its top speed, deadline 2702.7
  s, energy objective (issue 15 savings case).
vehicle:
  id: explorer100
current:
  kind: jet
  peak_m_s: 1.11
  width_m: 250.0
  x_m: 1000.0
  y_m: 0.0
  direction_deg: 90.0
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
