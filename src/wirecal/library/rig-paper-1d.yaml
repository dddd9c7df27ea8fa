# Single-wire 1D system (S2) of Luo et al. 2017: reference point O = (2000, 0, 0) mm in the
# robot base frame, swivel axis along x, pulley radius r = 15 mm (sensitivity analysis, S8).
# The wire travels from O toward the robot (-x); the rig frame is O with base orientation.
# noise: linearity 0.5 mm of the paper's SICK BCG13-E1BM0599 (5 m stroke).
name: paper-1d
length_unit: mm
angle_unit: deg
placement: [2000.0, 0.0, 0.0, 0.0, 0.0, 0.0]
side: +z
range: [0.0, 5000.0]
wires:
- name: w1
  anchor: [0.0, 0.0, 0.0]
  axis: [-1.0, 0.0, 0.0]
  pulley_radius: 15.0
  offset: 0.0
  scale: 1.0
noise:
  sigma: 0.0
  linearity: 0.5
  resolution: 0.0
