# ABE with heave (docs/depth.md §2): the heave terms added to the planar model's hull
# (models/data/abe.yaml, whose parameters abe_3d reads unchanged). [W91] gives the two
# vertical thrusters, the descent and ascent weights and the mission profile (descend, move
# off at 20 m altitude, survey, ascend), but no vertical drag, added mass, trim or weight
# mass: those are our estimates, with the reasoning below (docs/depth.md §2.2).
# Frames: body z up (heave w_r positive up); depth positive down; plan z = -depth.
description: ABE heave (vertical) terms
parameters:
  heave_mass_kg:
    value: 1500.0
    unit: kg
    source: docs/models.md §2.5, docs/depth.md §2.2 (not given by [W91])
    estimate: >-
      Displacement 800 kg ([W91], docs/models.md §2.1) plus heave added mass about 700 kg.
      Each body has a circular cross section, so its added mass in heave is that in sway
      (about 0.86 of the displaced water for the 4:1 pods, about 1 for the 7:1 cylinder, as
      in the sway estimate of abe.yaml: 600 kg); the two pods side by side in heave, with a
      0.47 m gap, entrain more water between them than in sway (one behind the other), about
      +15 %: 700 kg.
  heave_drag_kg_per_m:
    value: 1190.0
    unit: kg/m
    source: docs/models.md §2.5, docs/depth.md §2.2 (not given by [W91])
    estimate: >-
      Z_ww = 0.5 rho C_d A for flow along body z: the plan view is the two pods side by side
      (2 x 2.13 m x 0.533 m = 2.27 m^2, C_d 0.8 each in cross flow, not shielded: they are
      side by side), the instrument cylinder below them half hidden (0.65 m^2 x 0.5 = 0.33
      m^2, C_d 0.8), frame, struts and the vertical thruster ducts (0.2 m^2, C_d 1.2):
      C_d A = 1.82 + 0.26 + 0.24 = 2.32 m^2; 0.5 x 1025 x 2.32 = 1189 kg/m, 1.4 times the
      sway value (the pods add up in heave and shield each other in sway).
  net_buoyancy_N:
    value: 0.0
    unit: N
    source: "docs/models.md §2.5, docs/depth.md §2.3 (a trim parameter; [W91] gives no trim)"
    estimate: >-
      Net buoyancy (buoyancy minus weight, positive up) after the descent weight is dropped:
      trimmed neutral by default. Set it per mission (vehicle.overrides); a positive value
      is the usual fail-safe trim (the vehicle rises when the thrusters stop) and costs
      vertical thrust to hold depth.
  descent_weight_N:
    value: 300.0
    unit: N
    source: "docs/models.md §2.5, docs/depth.md §2.4 ([W91] names the descent weights, not their mass)"
    estimate: >-
      Weight in water of the descent weights: the passive descent speed is
      sqrt(W / Z_ww) = sqrt(300 / 1190) = 0.50 m/s (30 m/min), a usual descent rate for a
      vehicle of this size on weights; larger weights descend faster but the drag law makes
      the time fall only as 1/sqrt(W).
  ascent_weight_N:
    value: 300.0
    unit: N
    source: "docs/models.md §2.5, docs/depth.md §2.4 ([W91] has the vehicle ascend at the end; the weight is not given)"
    estimate: >-
      Weight in water of the ascent weight dropped at the end of the mission (the vehicle
      then floats up at sqrt(W / Z_ww) = 0.50 m/s with the thrusters idle); the same as the
      descent weight for want of a number.
  vertical_forward_x_m:
    value: 0.5
    unit: m
    source: docs/models.md §2.5, docs/depth.md §2.1 (not given)
    estimate: >-
      Longitudinal position of the forward vertical thruster (body x, forward). Used only for
      the pitch moment the pair makes (an output); pitch is not a state (docs/depth.md §2.1).
  vertical_aft_x_m:
    value: -0.5
    unit: m
    source: docs/models.md §2.5, docs/depth.md §2.1 (not given)
    estimate: mirror image of the forward vertical thruster.
