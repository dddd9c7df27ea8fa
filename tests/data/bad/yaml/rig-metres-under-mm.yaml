# rig lengths in metres under length_unit: mm
name: rig-test
length_unit: mm
angle_unit: deg
placement: [1.6, 0.0, -1.3, 0.0, 0.0, 0.0]
side: +z
range: [0.0, 5.0]
wires:
- name: w1
  anchor: [-1.0, 0.0, 0.0]
  axis: [-1.0, 0.0, 0.0]
  pulley_radius: 0.015
- name: w2
  anchor: [0.5, -0.866, 0.0]
  axis: [0.5, -0.8660254037844387, 0.0]
  pulley_radius: 0.015
- name: w3
  anchor: [0.5, 0.866, 0.0]
  axis: [0.5, 0.8660254037844387, 0.0]
  pulley_radius: 0.015
noise: {sigma: 0.0, linearity: 0.5, resolution: 0.0}
