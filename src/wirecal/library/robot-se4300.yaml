# Wahaha SE4300 4-axis palletizer (Luo et al. 2017, Table 3 "nominal D-H parameters").
# Standard DH, 5 joints: j4 is the passive joint of the parallelogram that keeps the end
# link horizontal (theta4 = -48 deg - q2 - q3); j5 is the flange rotation (axis q4).
name: se4300
source: "Luo, Sun, Mei, Chen, Xu (2017), Aeronautical Manufacturing Technology, Table 3 (nominal)"
assumed: >-
  Axis limits are not given in the paper: q1 follows the paper's waist range
  (-160..160 deg); q2, q3 and q4 are plausible values for a 4-axis palletizer, chosen by
  wirecal, not manufacturer data.
convention: dh
length_unit: mm
angle_unit: deg
joints:
  - {name: waist, a: 390, d: 0, alpha: -90, theta: 0}
  - {name: shoulder, a: 1220, d: 0, alpha: 0, theta: -90}
  - {name: elbow, a: 1300, d: 0, alpha: 0, theta: 138}
  - {name: passive, a: 225, d: 0, alpha: 90, theta: -48}
  - {name: flange, a: 0, d: -160, alpha: 0, theta: 0}
axes:
  - {name: q1, limits: [-160, 160]}
  - {name: q2, limits: [-45, 85]}
  - {name: q3, limits: [-120, 20]}
  - {name: q4, limits: [-300, 300]}
coupling:
  - {q1: 1}
  - {q2: 1}
  - {q3: 1}
  - {q2: -1, q3: -1}
  - {q4: 1}
tool: [0, 0, 0]
