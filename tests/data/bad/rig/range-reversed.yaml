# Three-wire 3D system (S1) of Luo et al. 2017, Fig. 1: anchors at 120 deg on a circle of
# radius a around the rig origin, wire 1 at (-a, 0, 0), each wire travelling outward along O->Ai
# over a swivelling pulley of radius r = 15 mm (the paper's value).
# Assumed by wirecal (not in the paper): the value of a, the placement (rig on the floor in
# front of the SE4300, 1.6 m along x and 1.3 m below the base origin, so the calibration
# workspace lies above it: side +z).
# noise: linearity 0.5 mm of the paper's SICK BCG13-E1BM0599 (5 m stroke).
name: paper-3wire
length_unit: mm
angle_unit: deg
placement: [1600.0, 0.0, -1300.0, 0.0, 0.0, 0.0]
side: +z
range: [5000.0, 0.0]
wires:
- name: w1
  anchor: [-1000.0, 0.0, 0.0]
  axis: [-1.0, 0.0, 0.0]
  pulley_radius: 15.0
  offset: 0.0
  scale: 1.0
- name: w2
  anchor: [500.0, -866.0254037844386, 0.0]
  axis: [0.5000000000000001, -0.8660254037844387, 0.0]
  pulley_radius: 15.0
  offset: 0.0
  scale: 1.0
- name: w3
  anchor: [500.0, 866.0254037844386, 0.0]
  axis: [0.5000000000000001, 0.8660254037844387, 0.0]
  pulley_radius: 15.0
  offset: 0.0
  scale: 1.0
noise:
  sigma: 0.0
  linearity: 0.5
  resolution: 0.0
