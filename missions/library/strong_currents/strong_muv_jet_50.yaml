# Written by make_strong_missions.py (issue 15 savings cases; docs/savings.md): edit that script, not this file.
schema_version: '1'
name: strong_muv_jet_50
description: muv 200 m transit east through a Gaussian jet flowing north across the
  path at mid-way, peak 0.175 m/s = 50 % of its top speed, deadline 1714.3 s, energy
  objective (issue 15 savings case).
vehicle:
  id: muv
current:
  kind: jet
  peak_m_s: 0.175
  width_m: 25.0
  x_m: 100.0
  y_m: 0.0
  direction_deg: 90.0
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
