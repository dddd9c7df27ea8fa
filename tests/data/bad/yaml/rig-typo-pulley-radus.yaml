# typo 'pulley_radus' in a wire
name: rig-test
length_unit: mm
angle_unit: deg
placement: [1600.0, 0.0, -1300.0, 0.0, 0.0, 0.0]
side: +z
range: [0.0, 5000.0]
wires:
- name: w1
  anchor: [-1000.0, 0.0, 0.0]
  axis: [-1.0, 0.0, 0.0]
  pulley_radius: 15.0
- name: w2
  anchor: [500.0, -866.0, 0.0]
  axis: [0.5, -0.8660254037844387, 0.0]
  pulley_radus: 15.0
- name: w3
  anchor: [500.0, 866.0, 0.0]
  axis: [0.5, 0.8660254037844387, 0.0]
  pulley_radius: 15.0
noise: {sigma: 0.0, linearity: 0.5, resolution: 0.0}
