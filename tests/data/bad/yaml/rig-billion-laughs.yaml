# 'billion laughs' in the notes
name: rig-test
length_unit: mm
angle_unit: deg
placement: [1600.0, 0.0, -1300.0, 0.0, 0.0, 0.0]
side: +z
notes:
  l0: &l0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]
  l1: &l1 [*l0, *l0, *l0, *l0, *l0, *l0, *l0, *l0, *l0, *l0]
  l2: &l2 [*l1, *l1, *l1, *l1, *l1, *l1, *l1, *l1, *l1, *l1]
  l3: &l3 [*l2, *l2, *l2, *l2, *l2, *l2, *l2, *l2, *l2, *l2]
  l4: &l4 [*l3, *l3, *l3, *l3, *l3, *l3, *l3, *l3, *l3, *l3]
  l5: &l5 [*l4, *l4, *l4, *l4, *l4, *l4, *l4, *l4, *l4, *l4]
  l6: &l6 [*l5, *l5, *l5, *l5, *l5, *l5, *l5, *l5, *l5, *l5]
  l7: &l7 [*l6, *l6, *l6, *l6, *l6, *l6, *l6, *l6, *l6, *l6]
  l8: &l8 [*l7, *l7, *l7, *l7, *l7, *l7, *l7, *l7, *l7, *l7]
  l9: &l9 [*l8, *l8, *l8, *l8, *l8, *l8, *l8, *l8, *l8, *l8]
range: [0.0, 5000.0]
wires:
- name: w1
  anchor: [-1000.0, 0.0, 0.0]
  axis: [-1.0, 0.0, 0.0]
  pulley_radius: 15.0
- name: w2
  anchor: [500.0, -866.0, 0.0]
  axis: [0.5, -0.8660254037844387, 0.0]
  pulley_radius: 15.0
- name: w3
  anchor: [500.0, 866.0, 0.0]
  axis: [0.5, 0.8660254037844387, 0.0]
  pulley_radius: 15.0
noise: {sigma: 0.0, linearity: 0.5, resolution: 0.0}
