# Unimation PUMA 560, 6-axis arm.
# Standard DH of P. Corke's Robotics Toolbox model mdl_puma560, from P. Corke and
# B. Armstrong-Helouvry, "A search for consensus among model parameters reported for the
# PUMA 560 robot", IEEE ICRA 1994: a2 = 0.4318 m, a3 = 0.0203 m, d3 = 0.15005 m,
# d4 = 0.4318 m, alpha = [90, 0, -90, 90, -90, 0] deg, theta offsets 0 (the toolbox's qz pose
# puts the flange at (452.1, -150.05, 431.8) mm). Craig's modified-DH description of the same
# arm follows from wirecal.kinematics.mdh_from_dh.
name: puma560
source: "Corke & Armstrong-Helouvry (1994), A search for consensus among model parameters reported for the PUMA 560 robot; Corke, Robotics Toolbox mdl_puma560 (standard DH)"
notes: >-
  Standard DH (T_i = Rz(theta) Tz(d) Tx(a) Rx(alpha)); base frame at the shoulder
  (intersection of axes 1 and 2), no pedestal height. Joints 2 and 3 have parallel axes.
assumed: >-
  Axis limits are the Robotics Toolbox's qlim values for mdl_puma560, not taken from a
  Unimation data sheet.
convention: dh
length_unit: mm
angle_unit: deg
joints:
  - {name: waist, a: 0, d: 0, alpha: 90, theta: 0}
  - {name: shoulder, a: 431.8, d: 0, alpha: 0, theta: 0}
  - {name: elbow, a: 20.3, d: 150.05, alpha: -90, theta: 0}
  - {name: wrist1, a: 0, d: 431.8, alpha: 90, theta: 0}
  - {name: wrist2, a: 0, d: 0, alpha: -90, theta: 0}
  - {name: wrist3, a: 0, d: 0, alpha: 0, theta: 0}
axes:
  - {name: q1, limits: [-160, 160]}
  - {name: q2, limits: [-45, 225]}
  - {name: q3, limits: [-225, 45]}
  - {name: q4, limits: [-110, 170]}
  - {name: q5, limits: [-100, 100]}
  - {name: q6, limits: [-266, 266]}
tool: [0, 0, 0]
